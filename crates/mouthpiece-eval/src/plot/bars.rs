//! Grouped bar charts for categorical data (say the share of frames each viseme takes, one
//! bar per animator style or system): one group of side-by-side bars per category, bars
//! standing on zero, optional error bars; and the TSV data files `mouthpiece plot --bars`
//! reads. Axes, legend, colours and file format are the line charts' ([`super::chart`]).

use std::collections::hash_map::Entry;
use std::collections::HashMap;
use std::path::Path;

use super::canvas::{text_width, truncate, Canvas, ADVANCE, GLYPH_HEIGHT, INK};
use super::chart::{
    check_values, error_bar, extent, nice_axis, parse_tsv, read_text, series_colour, DataError,
    FirstSeen, Frame, SWATCH,
};
use super::PlotError;

/// A grouped bar chart.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BarChart {
    /// Written above the plot (empty: none).
    pub title: String,
    /// Written under the category labels (empty: none).
    pub x_label: String,
    /// Written upwards beside the y axis (empty: none).
    pub y_label: String,
    /// The groups, left to right, labelled with these names.
    pub categories: Vec<String>,
    /// One bar per category each, side by side in this order and listed in the legend.
    pub series: Vec<BarSeries>,
}

/// The bars of one series.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BarSeries {
    /// Its legend entry.
    pub name: String,
    /// `bars[i]` is its bar in category i; `None`, or a list shorter than the categories,
    /// leaves a gap.
    pub bars: Vec<Option<Bar>>,
}

/// One bar of height `y`, with an optional error bar from `low` to `high` (a missing end is
/// at `y`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bar {
    /// The value: the bar stands on zero and reaches up (or down) to it.
    pub y: f64,
    /// Bottom of the error bar.
    pub low: Option<f64>,
    /// Top of the error bar.
    pub high: Option<f64>,
}

impl Bar {
    /// A bar without an error bar.
    pub fn new(y: f64) -> Bar {
        Bar {
            y,
            low: None,
            high: None,
        }
    }
}

/// Draws `chart` (CHART_WIDTH × CHART_HEIGHT, white background) into the PNG file `path`.
/// The y axis always includes zero. A chart without categories or without any bar, with more
/// bars in a series than there are categories, with a value that is not finite (or beyond
/// ±1e300), or with an error bar whose `low` is above its `high`, is refused.
pub fn write_bar_chart(path: &Path, chart: &BarChart) -> Result<(), PlotError> {
    super::write_rendered(path, render(chart))
}

/// Reads a bar chart's categories and series from a TSV file; see [`parse_bar_tsv`].
pub fn read_bar_tsv(path: &Path) -> Result<BarChart, DataError> {
    parse_bar_tsv(&read_text(path)?, &path.display().to_string())
}

/// Parses a bar chart's data from tab-separated text laid out as for line charts
/// ([`super::parse_series_tsv`]: columns `series`, `x`, `y`, optionally `low` and `high`),
/// except that `x` is a category name: any text but empty. Categories and series keep the
/// order in which they first appear; a series without a line for some category has no bar
/// there, and a second line for the same series and category is refused. The chart's title
/// and axis names are left empty. Errors name `source` and the line.
pub fn parse_bar_tsv(text: &str, source: &str) -> Result<BarChart, DataError> {
    let mut chart = BarChart::default();
    let (mut series, mut categories) = (FirstSeen::default(), FirstSeen::default());
    let mut first_line: HashMap<(usize, usize), usize> = HashMap::new();
    parse_tsv(text, source, |cells, line| {
        let name = cells.series()?;
        let category = cells.x_text()?;
        if category.is_empty() {
            return Err(format!(
                "`{}` is empty (for bars it is the category's name)",
                cells.x_name()
            ));
        }
        let (y, low, high) = cells.values()?;
        let (s, c) = (series.index(name), categories.index(category));
        if let Entry::Occupied(first) = first_line.entry((s, c)) {
            return Err(format!(
                "a second bar of series {name:?} in category {category:?} (the first is on \
                 line {})",
                first.get()
            ));
        }
        first_line.insert((s, c), line);
        if s == chart.series.len() {
            chart.series.push(BarSeries {
                name: name.to_string(),
                bars: Vec::new(),
            });
        }
        if c == chart.categories.len() {
            chart.categories.push(category.to_string());
        }
        let bars = &mut chart.series[s].bars;
        if bars.len() <= c {
            bars.resize(c + 1, None);
        }
        bars[c] = Some(Bar { y, low, high });
        Ok(())
    })?;
    Ok(chart)
}

/// Share of a category's width its bars take together (the rest separates the groups).
const GROUP_FILL: f64 = 0.8;
/// Least space between two category labels, beyond the blank column after each glyph.
const LABEL_GAP: usize = ADVANCE / 3;
/// Category labels are not shortened below this many characters (a shorter one is skipped).
const LABEL_MIN_CHARS: usize = 3;

/// The image of `chart`, or why it cannot be drawn.
fn render(chart: &BarChart) -> Result<Canvas, String> {
    check(chart)?;
    let bars = || chart.series.iter().flat_map(|s| s.bars.iter().flatten());
    let values = bars().flat_map(|b| [Some(b.y), b.low, b.high]).flatten();
    let (y_min, y_max) = extent(values.chain([0.0]));
    // All zero: a range above zero rather than around it.
    let y_max = if y_min == 0.0 && y_max == 0.0 {
        1.0
    } else {
        y_max
    };
    let y_axis = nice_axis(y_min, y_max, 6);
    let n = chart.categories.len();
    let group_w = |plot_w: usize| plot_w as f64 / n as f64;
    let names = chart.series.iter().map(|s| s.name.as_str());
    let mut f = Frame::new(
        &chart.title,
        (&chart.x_label, &chart.y_label),
        names,
        &y_axis,
        y_axis.view_from_zero(),
        |plot_w| label_layout(&chart.categories, group_w(plot_w)).0,
    );
    let group_w = group_w(f.right - f.left);
    let (_, labels) = label_layout(&chart.categories, group_w);

    let zero = f.py(0.0).round() as usize;
    let bar_w = group_w * GROUP_FILL / chart.series.len() as f64;
    for (i, label) in labels.iter().enumerate() {
        let group_left = f.left as f64 + i as f64 * group_w;
        let centre = (group_left + group_w / 2.0).round() as usize;
        let (row, label) = label.as_ref().map_or((0, ""), |(r, l)| (*r, l.as_str()));
        f.x_tick(centre, row, label);
        let first_bar = group_left + group_w * (1.0 - GROUP_FILL) / 2.0;
        for (s, series) in chart.series.iter().enumerate() {
            let Some(Some(bar)) = series.bars.get(i) else {
                continue;
            };
            let x0 = first_bar + s as f64 * bar_w;
            let (left, right) = (x0.round() as usize, (x0 + bar_w).round() as usize);
            // Neighbours touch when narrow, else a pixel apart.
            let width = if right - left >= 6 {
                right - left - 1
            } else {
                (right - left).max(1)
            };
            // At least two pixels, so that a zero is told from a gap.
            let end = f.py(bar.y).round() as usize;
            let (top, height) = if bar.y >= 0.0 {
                let top = end.min(zero - 2);
                (top, zero - top)
            } else {
                (zero + 1, end.max(zero + 2) - zero)
            };
            f.canvas.rect(left, top, width, height, series_colour(s));
            if bar.low.is_some() || bar.high.is_some() {
                let ends = (
                    f.py(bar.high.unwrap_or(bar.y)),
                    f.py(bar.low.unwrap_or(bar.y)),
                );
                let cap = (width / 2).clamp(2, 5);
                error_bar(&mut f.canvas, left + width / 2, ends, cap, INK);
            }
        }
    }
    f.canvas.rect(f.left, zero, f.right - f.left, 1, INK);
    Ok(f.finish(|c, x, mid, i| {
        let top = (mid as usize).saturating_sub(GLYPH_HEIGHT / 2);
        c.rect(x, top, SWATCH, GLYPH_HEIGHT, series_colour(i));
    }))
}

/// How the category labels fit under groups `group_w` pixels wide: the number of lines
/// they take, and each category's line and label (`None`: skipped). All in one line if they
/// fit there in full, else (if there are two or more) in two lines, alternating, every label
/// given twice the room;
/// labels still too long are shortened, and if even `LABEL_MIN_CHARS` characters do not fit,
/// only every second, third … category is labelled, with the room of those between (none,
/// if even one label for all of them would not fit).
fn label_layout(categories: &[String], group_w: f64) -> (usize, Vec<Option<(usize, String)>>) {
    // The room of a label with `groups` groups to itself, never wider than them all.
    let all = categories.len() as f64;
    let room = |groups: f64| (groups.min(all) * group_w - LABEL_GAP as f64).max(0.0);
    let fits = |room: f64, label: &str| text_width(label) as f64 <= room;
    if categories.iter().all(|c| fits(room(1.0), c)) {
        let labels = categories.iter().map(|c| Some((0, c.clone()))).collect();
        return (1, labels);
    }
    let rows = categories.len().min(2);
    let longest = categories.iter().map(|c| c.chars().count()).max();
    let shortest_text = "m".repeat(longest.unwrap_or(0).min(LABEL_MIN_CHARS));
    // Labelled categories are `step` apart, so that each line has one every rows × step.
    let Some(step) =
        (1..=categories.len()).find(|&k| fits(room((k * rows) as f64), &shortest_text))
    else {
        return (1, vec![None; categories.len()]);
    };
    let chars = (room((step * rows) as f64) / ADVANCE as f64) as usize;
    let labels = categories
        .iter()
        .enumerate()
        .map(|(i, c)| (i % step == 0).then(|| ((i / step) % rows, truncate(c, chars))))
        .collect();
    (rows, labels)
}

/// Refuses what cannot be drawn, naming the series and category.
fn check(chart: &BarChart) -> Result<(), String> {
    if chart.series.is_empty() {
        return Err("no series".to_string());
    }
    if chart.categories.is_empty() {
        return Err("no categories".to_string());
    }
    let n = chart.categories.len();
    for s in &chart.series {
        if s.bars.len() > n {
            return Err(format!(
                "series {:?} has {} bars for {n} categor{}",
                s.name,
                s.bars.len(),
                if n == 1 { "y" } else { "ies" }
            ));
        }
    }
    if chart
        .series
        .iter()
        .all(|s| s.bars.iter().all(Option::is_none))
    {
        return Err("no bars in any series".to_string());
    }
    for s in &chart.series {
        for (bar, category) in s.bars.iter().zip(&chart.categories) {
            if let Some(b) = bar {
                let at = || format!("series {:?}, category {category:?}", s.name);
                check_values(at, &[("y", b.y)], b.low, b.high)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::canvas::WHITE;
    use super::super::{CHART_HEIGHT, CHART_WIDTH, SERIES_COLOURS};
    use super::*;

    const VISEMES: [&str; 12] = [
        "Neutral", "Ah", "D", "Ee", "F", "L", "M", "Oh", "R", "S", "Uh", "W-Oo",
    ];

    fn chart(categories: &[&str], series: Vec<BarSeries>) -> BarChart {
        BarChart {
            title: "Viseme usage".into(),
            x_label: "viseme".into(),
            y_label: "% of frames".into(),
            categories: categories.iter().map(|c| c.to_string()).collect(),
            series,
        }
    }

    fn series(name: &str, values: &[Option<f64>]) -> BarSeries {
        BarSeries {
            name: name.into(),
            bars: values.iter().map(|v| v.map(Bar::new)).collect(),
        }
    }

    /// The pixels of `colour`, as (x, y).
    fn pixels(c: &Canvas, colour: [u8; 3]) -> Vec<(usize, usize)> {
        let (w, h) = c.size();
        (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| c.pixel(x, y) == colour)
            .collect()
    }

    #[test]
    fn the_bars_of_each_series_are_drawn_side_by_side_in_its_colour() {
        let mut a = series("Animator A", &[Some(40.0), Some(20.0), Some(5.0)]);
        a.bars[0] = Some(Bar {
            y: 40.0,
            low: Some(35.0),
            high: Some(44.0),
        });
        let b = series("Mouthpiece", &[Some(10.0), Some(10.0), Some(10.0)]);
        let c = render(&chart(&["Neutral", "Ah", "M"], vec![a, b])).unwrap();
        assert_eq!(c.size(), (CHART_WIDTH, CHART_HEIGHT));
        assert_eq!(c.pixel(0, 0), WHITE);
        let (a, b) = (pixels(&c, SERIES_COLOURS[0]), pixels(&c, SERIES_COLOURS[1]));
        // 65 vs 30 units of height over bars of the same width (plus equal legend swatches).
        assert!(a.len() > 1000 && b.len() > 500, "{} {}", a.len(), b.len());
        assert!(a.len() > b.len() * 3 / 2, "{} {}", a.len(), b.len());
        assert!(pixels(&c, SERIES_COLOURS[2]).is_empty());
        // In each group the first series' bar comes first: the leftmost pixels are its.
        let leftmost = |p: &[(usize, usize)]| p.iter().map(|&(x, _)| x).min().unwrap();
        assert!(leftmost(&a) < leftmost(&b));
    }

    #[test]
    fn a_series_without_a_category_has_a_gap_there() {
        let full = chart(
            &["Ah", "Ee", "Oh"],
            vec![
                series("a", &[Some(3.0), Some(3.0), Some(3.0)]),
                series("b", &[Some(2.0), Some(2.0), Some(2.0)]),
            ],
        );
        let mut gaps = full.clone();
        gaps.series[1].bars[1] = None;
        gaps.series[1].bars.truncate(2);
        let (full, gaps) = (render(&full).unwrap(), render(&gaps).unwrap());
        let count = |c: &Canvas, i: usize| pixels(c, SERIES_COLOURS[i]).len();
        assert_eq!(count(&full, 0), count(&gaps, 0));
        let (all, one) = (count(&full, 1), count(&gaps, 1));
        assert!(one < all / 2 && one > all / 4, "{one} of {all}");
        // Only the first category's bar: right of the first group (a third of some 650 px
        // from x = 63), only the legend swatch.
        let right_of_first_group = pixels(&gaps, SERIES_COLOURS[1])
            .iter()
            .filter(|&&(x, _)| x > 300)
            .count();
        assert_eq!(right_of_first_group, SWATCH * GLYPH_HEIGHT);
    }

    #[test]
    fn negative_bars_hang_below_zero() {
        // No names: no legend, so every pixel of the colour is a bar.
        let c = render(&BarChart {
            categories: vec!["up".into(), "down".into()],
            series: vec![series("", &[Some(10.0), Some(-10.0)])],
            ..BarChart::default()
        })
        .unwrap();
        let p = pixels(&c, SERIES_COLOURS[0]);
        let middle = p.iter().map(|&(x, _)| x).sum::<usize>() / p.len();
        let rows = |left: bool| {
            let ys = p
                .iter()
                .filter(|&&(x, _)| (x < middle) == left)
                .map(|&(_, y)| y);
            ys.clone().min().unwrap()..=ys.max().unwrap()
        };
        let (up, down) = (rows(true), rows(false));
        assert!(up.end() < down.start(), "{up:?} {down:?}");
        let (h_up, h_down) = (up.end() - up.start(), down.end() - down.start());
        assert!(h_up.abs_diff(h_down) <= 2, "{up:?} {down:?}");

        // All below zero: the bars hang from the top, zero being the top of the axis.
        let c = render(&chart(
            &["a", "b"],
            vec![series("s", &[Some(-3.0), Some(-1.0)])],
        ));
        assert!(pixels(&c.unwrap(), SERIES_COLOURS[0]).len() > 500);
    }

    #[test]
    fn degenerate_charts_are_drawn_or_refused_without_panicking() {
        let one = render(&chart(&["only"], vec![series("one", &[Some(0.7)])])).unwrap();
        assert!(pixels(&one, SERIES_COLOURS[0]).len() > 1000);
        let zeros = chart(&["a", "b"], vec![series("z", &[Some(0.0), Some(0.0)])]);
        let zeros = render(&zeros).unwrap();
        // Two-pixel bars on the axis, beside the legend swatch.
        assert!(pixels(&zeros, SERIES_COLOURS[0]).len() > SWATCH * GLYPH_HEIGHT);
        let many: Vec<String> = (0..2000).map(|i| format!("c{i}")).collect();
        let crowded = BarChart {
            categories: many,
            series: (0..40)
                .map(|s| series(&format!("series {s}"), &[Some(s as f64); 2000]))
                .collect(),
            ..BarChart::default()
        };
        render(&crowded).unwrap();
        let bare = BarChart {
            categories: vec![String::new(); 3],
            series: vec![series("", &[Some(1e300), None, Some(-1e300)])],
            ..BarChart::default()
        };
        render(&bare).unwrap();

        let err = |c: BarChart| render(&c).err().unwrap();
        assert_eq!(err(chart(&["a"], vec![])), "no series");
        assert_eq!(err(chart(&[], vec![series("s", &[])])), "no categories");
        assert_eq!(
            err(chart(&["a", "b"], vec![series("s", &[None, None])])),
            "no bars in any series"
        );
        assert_eq!(
            err(chart(&["a"], vec![series("s", &[Some(1.0), Some(2.0)])])),
            "series \"s\" has 2 bars for 1 category"
        );
        assert_eq!(
            err(chart(
                &["a", "b"],
                vec![series("s", &[Some(1.0), Some(f64::NAN)])]
            )),
            "series \"s\", category \"b\": y is NaN"
        );
        let mut inf = series("s", &[Some(1.0)]);
        inf.bars[0].as_mut().unwrap().high = Some(f64::INFINITY);
        assert_eq!(
            err(chart(&["a"], vec![inf])),
            "series \"s\", category \"a\": high is inf"
        );
        let mut upside_down = series("s", &[Some(1.0)]);
        upside_down.bars[0] = Some(Bar {
            y: 1.0,
            low: Some(2.0),
            high: Some(0.5),
        });
        assert_eq!(
            err(chart(&["a"], vec![upside_down])),
            "series \"s\", category \"a\": low 2 is above high 0.5"
        );
    }

    #[test]
    fn long_category_labels_are_shortened_or_skipped_never_overlapping() {
        let long = "a category name far too long for any group ".repeat(4);
        for n in [1, 2, 12, 50, 300] {
            let categories: Vec<String> = (0..n).map(|i| format!("{long}{i}")).collect();
            let c = BarChart {
                categories,
                series: vec![series("s", &vec![Some(1.0); n])],
                ..BarChart::default()
            };
            render(&c).unwrap();
        }

        let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let label_sets = [
            names(&VISEMES),
            names(&["Rhubarb", "Mouthpiece", "Animator A", "Animator B"]),
            (0..300).map(|i| format!("category {i}")).collect(),
            vec![long.clone(); 7],
            names(&["a", "b", "c"]),
        ];
        for labels in &label_sets {
            for group_w in [0.5, 3.0, 10.0, 30.0, 44.75, 90.0, 600.0] {
                let (rows, layout) = label_layout(labels, group_w);
                assert_eq!(layout.len(), labels.len());
                let mut ends = vec![f64::NEG_INFINITY; rows];
                for (i, placed) in layout.iter().enumerate() {
                    let Some((row, text)) = placed else { continue };
                    assert!(*row < rows);
                    assert!(text.chars().count() >= LABEL_MIN_CHARS.min(labels[i].len()));
                    let centre = (i as f64 + 0.5) * group_w;
                    let half = text_width(text) as f64 / 2.0;
                    assert!(centre - half >= ends[*row], "{group_w}: {text:?} overlaps");
                    ends[*row] = centre + half + LABEL_GAP as f64;
                }
                if labels.len() as f64 * group_w >= 100.0 {
                    assert!(layout[0].is_some(), "{group_w}: the first label is shown");
                }
            }
        }
        // The paper's twelve visemes in a typical plot area: all in full, in two lines.
        let (rows, layout) = label_layout(&names(&VISEMES), 45.0);
        assert_eq!(rows, 2);
        let shown: Vec<&str> = layout
            .iter()
            .map(|l| l.as_ref().unwrap().1.as_str())
            .collect();
        assert_eq!(shown, VISEMES);
        // Short labels in wide groups: one line.
        assert_eq!(label_layout(&names(&["Ah", "Ee"]), 100.0).0, 1);
    }

    #[test]
    fn write_bar_chart_names_the_file_it_cannot_write() {
        let path = Path::new("/nonexistent/dir/bars.png");
        let c = chart(&["a"], vec![series("s", &[Some(1.0)])]);
        let err = write_bar_chart(path, &c).unwrap_err().to_string();
        assert!(err.starts_with("/nonexistent/dir/bars.png: "), "{err}");
        let err = write_bar_chart(path, &chart(&["a"], vec![])).unwrap_err();
        assert_eq!(
            err.to_string(),
            "/nonexistent/dir/bars.png: cannot plot: no series"
        );
    }

    fn parse(text: &str) -> Result<BarChart, String> {
        parse_bar_tsv(text, "usage.tsv").map_err(|e| e.to_string())
    }

    #[test]
    fn tsv_categories_and_series_keep_their_first_order() {
        let text = "# viseme usage, % of frames\n\
                    X\tseries\ty\tlow\thigh\n\
                    Neutral\tAnimator A\t30\t28\t33\n\
                    Ah\tAnimator A\t12\n\
                    Ah\tMouthpiece\t11\t\t\n\
                    W-Oo\tMouthpiece\t-2.5\n\
                    1\tAnimator A\t4\n";
        let c = parse(text).unwrap();
        assert_eq!(c.categories, ["Neutral", "Ah", "W-Oo", "1"]);
        assert_eq!(c.series.len(), 2);
        assert_eq!(c.series[0].name, "Animator A");
        let a = &c.series[0].bars;
        assert_eq!(
            a[0],
            Some(Bar {
                y: 30.0,
                low: Some(28.0),
                high: Some(33.0)
            })
        );
        assert_eq!(a[1..], [Some(Bar::new(12.0)), None, Some(Bar::new(4.0))]);
        let m = &c.series[1].bars;
        assert_eq!(m[..], [None, Some(Bar::new(11.0)), Some(Bar::new(-2.5))]);
        assert!(c.title.is_empty() && c.x_label.is_empty() && c.y_label.is_empty());
        render(&c).unwrap();
    }

    #[test]
    fn bad_tsv_lines_are_named_by_file_and_line() {
        let cases = [
            (
                "a\tAh\n",
                "usage.tsv:2: 2 fields where the header has `y` as field 3",
            ),
            (
                "a\t\t2\n",
                "usage.tsv:2: `x` is empty (for bars it is the category's name)",
            ),
            (
                "a\tAh\tmany\n",
                "usage.tsv:2: `y` is \"many\": not a number",
            ),
            (
                "a\tAh\tinf\n",
                "usage.tsv:2: `y` is \"inf\": not a finite number",
            ),
            ("\tAh\t2\n", "usage.tsv:2: the series name is empty"),
            ("a\tAh\t2\t3\t1\n", "usage.tsv:2: `low` 3 is above `high` 1"),
            (
                "a\tAh\t2\na\tEe\t1\na\tAh\t3\n",
                "usage.tsv:4: a second bar of series \"a\" in category \"Ah\" (the first is on \
                 line 2)",
            ),
        ];
        for (lines, expected) in cases {
            let text = format!("series\tx\ty\tlow\thigh\n{lines}");
            assert_eq!(parse(&text).unwrap_err(), expected, "{lines:?}");
        }
        assert_eq!(
            parse("series\tcategory\ty\na\tAh\t1\n").unwrap_err(),
            "usage.tsv:1: the header has no `x` column (it needs series, x and y, \
             tab-separated; it has: series, category, y)"
        );
        assert_eq!(
            parse("# nothing\n").unwrap_err(),
            "usage.tsv: no header line (the file is empty)"
        );
        assert_eq!(
            parse("series\tx\ty\n").unwrap_err(),
            "usage.tsv: no data lines after the header"
        );

        let dir = std::env::temp_dir().join(format!("mouthpiece-bars-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing.tsv");
        let err = read_bar_tsv(&missing).unwrap_err().to_string();
        assert!(
            err.starts_with(&format!("{}: cannot read: ", missing.display())),
            "{err}"
        );
        let good = dir.join("good.tsv");
        std::fs::write(&good, "series\tx\ty\na\tAh\t2\n").unwrap();
        assert_eq!(read_bar_tsv(&good).unwrap().categories, ["Ah"]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
