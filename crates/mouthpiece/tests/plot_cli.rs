//! `mouthpiece plot`: a line chart and, with `--bars`, a bar chart from a small TSV (decoded
//! again, sized and coloured as promised), what it refuses to overwrite and how it reports bad
//! data.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{arg, printed};

use mouthpiece_plot::{png, CHART_HEIGHT, CHART_WIDTH, SERIES_COLOURS};

/// Runs `mouthpiece plot ARGS…`, which must succeed and report `summary`.
fn plot_succeeds(args: &[&str], summary: &str) {
    let out = plot(args);
    assert!(out.status.success(), "{}", printed(&out));
    assert!(printed(&out).contains(summary), "{}", printed(&out));
}

fn plot(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mouthpiece"))
        .arg("plot")
        .args(args)
        .output()
        .unwrap()
}

/// Width, height and RGB bytes of a PNG file.
fn decode(file: &Path) -> (u32, u32, Vec<u8>) {
    let reader = std::io::BufReader::new(std::fs::File::open(file).unwrap());
    let mut reader = png::Decoder::new(reader).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

const DATA: &str = "\
# 12-set accuracy by epoch, min-max over three seeds
epoch\tseries\ty\tlow\thigh\tx\tnote
1\tdefault\t0.52\t0.50\t0.55\t1\tfirst
2\tdefault\t0.60\t0.58\t0.61\t2\t
3\tdefault\t0.64\t0.63\t0.65\t3\t
1\tno augmentation\t0.55\t0.54\t0.57\t1\t
2\tno augmentation\t0.61\t0.59\t0.62\t2\t
3\tno augmentation\t0.63\t0.62\t0.64\t3\t
3\tpaper\t0.62\t\t\t3\tone point, no bar
";

/// Running `args` again leaves the existing `png` alone and says `--force`; with `--force` (and
/// another title, argument `title_at`) it is replaced.
fn assert_overwrites_only_with_force(args: &[&str], title_at: usize, png: &Path) {
    let before = std::fs::read(png).unwrap();
    let again = plot(args);
    assert_eq!(again.status.code(), Some(1), "{}", printed(&again));
    assert!(printed(&again).contains("--force"), "{}", printed(&again));
    assert_eq!(std::fs::read(png).unwrap(), before);

    let mut forced = args.to_vec();
    forced[title_at] = "Another title";
    forced.push("--force");
    let replaced = plot(&forced);
    assert!(replaced.status.success(), "{}", printed(&replaced));
    assert_ne!(std::fs::read(png).unwrap(), before);
}

/// Each (file content, expected message after the file name) is refused with exit 1, no panic
/// and no PNG written.
fn assert_each_case_is_refused(cases: &[(&str, &str)], flags: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let out_png = dir.join("out.png");
    for (i, (content, expected)) in cases.iter().enumerate() {
        let data = dir.join(format!("bad{i}.tsv"));
        std::fs::write(&data, content).unwrap();
        let mut args = vec![arg(&data), "-o", arg(&out_png)];
        args.extend_from_slice(flags);
        let out = plot(&args);
        assert_eq!(out.status.code(), Some(1), "{}", printed(&out));
        let message = printed(&out);
        assert!(
            message.contains(&format!("{}{expected}", data.display())),
            "{content:?}: {message}"
        );
        assert!(!message.contains("panicked"), "{message}");
        assert!(!out_png.exists());
    }
}

/// The PNG is a chart of the standard size on white, with more than `min_pixels` pixels in
/// each of the first three series colours and none in the others.
fn assert_chart_of_three_series(png: &Path, min_pixels: usize) {
    let (width, height, rgb) = decode(png);
    assert_eq!(
        (width as usize, height as usize),
        (CHART_WIDTH, CHART_HEIGHT)
    );
    let pixels: Vec<&[u8]> = rgb.chunks_exact(3).collect();
    assert_eq!(pixels[0], [255, 255, 255], "white background");
    for (i, colour) in SERIES_COLOURS.iter().enumerate() {
        let n = pixels.iter().filter(|p| **p == colour).count();
        if i < 3 {
            assert!(n > min_pixels, "series {i}: {n} pixels of {colour:?}");
        } else {
            assert_eq!(n, 0, "colour {i} is not used by three series");
        }
    }
}

/// Plots `data` with `flags` and the title and axis names `labels`: it must report `summary`,
/// draw three series (more than `min_pixels` pixels of each colour) and refuse to overwrite the
/// PNG without `--force`. Returns the folder and the data file in it.
fn assert_plots_three_series(
    data: &str,
    flags: &[&str],
    labels: [&str; 3],
    summary: &str,
    min_pixels: usize,
) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let data_file = dir.path().join("data.tsv");
    std::fs::write(&data_file, data).unwrap();
    let out_png = dir.path().join("chart.png");
    let mut args = vec![arg(&data_file), "-o", arg(&out_png)];
    args.extend_from_slice(flags);
    let title_at = args.len() + 1;
    let [title, x_label, y_label] = labels;
    args.extend(["--title", title, "--x-label", x_label, "--y-label", y_label]);
    plot_succeeds(&args, summary);
    assert_chart_of_three_series(&out_png, min_pixels);
    assert_overwrites_only_with_force(&args, title_at, &out_png);
    (dir, data_file)
}

#[test]
fn writes_a_png_with_every_series_colour_and_refuses_to_overwrite_it() {
    // Two lines with error bars, and one point (plus each legend swatch).
    let labels = ["Accuracy by epoch", "epoch", "12-set accuracy"];
    assert_plots_three_series(DATA, &[], labels, "3 series, 7 points", 50);
}

#[test]
fn bad_data_is_reported_with_file_and_line_and_writes_nothing() {
    let cases = [
        (
            "series\tx\ty\na\t1\t0.5\na\t2\tabc\n",
            ":3: `y` is \"abc\": not a number",
        ),
        (
            "series\tx\ty\na\t1\n",
            ":2: 2 fields where the header has `y` as field 3",
        ),
        (
            "series\tepoch\ty\na\t1\t0.5\n",
            ":1: the header has no `x` column",
        ),
        ("series\tx\ty\n", ": no data lines after the header"),
        (
            "series\tx\ty\tlow\thigh\na\t1\t0.5\t0.6\t0.4\n",
            ":2: `low` 0.6 is above `high` 0.4",
        ),
    ];
    assert_each_case_is_refused(&cases, &[]);

    let dir = tempfile::tempdir().unwrap();
    let out_png = dir.path().join("out.png");
    let missing = dir.path().join("missing.tsv");
    let out = plot(&[arg(&missing), "-o", arg(&out_png)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(printed(&out).contains(&format!("{}: cannot read", missing.display())));

    let data = dir.path().join("good.tsv");
    std::fs::write(&data, "series\tx\ty\na\t1\t2\n").unwrap();
    let nowhere = dir.path().join("no/such/dir/out.png");
    let out = plot(&[arg(&data), "-o", arg(&nowhere)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(printed(&out).contains(&format!("{}: cannot write", nowhere.display())));

    let usage = plot(&[arg(&data)]);
    assert_eq!(usage.status.code(), Some(2), "{}", printed(&usage));
}

const USAGE: &str = "\
# viseme usage per style, % of frames; Rhubarb has no L
series\tx\ty\tlow\thigh
Animator A\tNeutral\t35.5\t33.0\t38.0
Animator A\tAh\t9.7\t9.0\t10.5
Animator A\tL\t5.1\t4.8\t5.5
Animator A\tW-Oo\t4.9\t4.5\t5.2
Rhubarb\tNeutral\t51.0
Rhubarb\tAh\t6.6
Rhubarb\tW-Oo\t0.4
Mouthpiece\tNeutral\t37.1\t31.9\t40.8
Mouthpiece\tAh\t5.2\t\t5.8
Mouthpiece\tL\t8.2
Mouthpiece\tW-Oo\t3.9
";

#[test]
fn bars_writes_a_png_of_every_series_and_refuses_to_overwrite_it() {
    // Bars several pixels wide and tall, plus the legend swatch.
    let labels = ["Viseme usage per style", "viseme", "% of frames"];
    let summary = "3 series, 4 categories, 11 bars";
    let (dir, data) = assert_plots_three_series(USAGE, &["--bars"], labels, summary, 1000);
    // Not the line chart of the same file (which refuses it: `x` is not a number there).
    let lines = plot(&[arg(&data), "-o", arg(&dir.path().join("lines.png"))]);
    assert_eq!(lines.status.code(), Some(1), "{}", printed(&lines));
    assert!(printed(&lines).contains(":3: `x` is \"Neutral\": not a number"));
}

#[test]
fn bars_report_bad_data_with_file_and_line_and_write_nothing() {
    let cases = [
        (
            "series\tx\ty\na\tAh\t12\na\tEe\tlots\n",
            ":3: `y` is \"lots\": not a number",
        ),
        (
            "series\tx\ty\na\t\t12\n",
            ":2: `x` is empty (for bars it is the category's name)",
        ),
        (
            "series\tx\ty\na\tAh\t12\na\tAh\t13\n",
            ":3: a second bar of series \"a\" in category \"Ah\" (the first is on line 2)",
        ),
        (
            "series\tx\ty\tlow\thigh\na\tAh\t5\t6\t4\n",
            ":2: `low` 6 is above `high` 4",
        ),
        ("series\tx\ty\n", ": no data lines after the header"),
    ];
    assert_each_case_is_refused(&cases, &["--bars"]);
}
