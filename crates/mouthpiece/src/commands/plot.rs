//! `mouthpiece plot DATA.tsv -o out.png`: a line chart of experiment results (say accuracy by
//! epoch, one line per recipe, error bars for the spread over seeds), or with `--bars` a
//! grouped bar chart of categorical data (say the share of frames of each viseme, one bar per
//! animator style or system), drawn by `mouthpiece-plot`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::Args;
use mouthpiece_plot::{read_bar_tsv, read_series_tsv, write_bar_chart, write_chart, Chart};

#[derive(Args)]
#[command(after_help = crate::help!(
    "mouthpiece plot runs.tsv -o runs.png --title \"12-set accuracy\"   a line per series",
    "mouthpiece plot styles.tsv -o styles.png --bars                  grouped bars"
))]
pub struct PlotArgs {
    /// Tab-separated data: a header line naming the columns `series`, `x`, `y` and optionally
    /// `low`, `high` (error bar ends, e.g. min and max over seeds), then one point per line
    /// (with --bars: one bar per line, `x` being its category's name). Columns may come in
    /// any order; others are ignored; blank lines and `#` lines are skipped.
    data: PathBuf,
    /// The PNG to write (800 × 500).
    #[arg(long, short = 'o', value_name = "PNG")]
    output: PathBuf,
    /// Draw grouped bars instead of lines: `x` is a category (any text), categories are
    /// grouped left to right in the order they first appear, each series has a bar of its
    /// colour in each group it has a line for, and the y axis includes zero.
    #[arg(long)]
    bars: bool,
    /// Title above the chart (default: the data file's name).
    #[arg(long)]
    title: Option<String>,
    /// Name of the x axis (default: none).
    #[arg(long, value_name = "TEXT")]
    x_label: Option<String>,
    /// Name of the y axis (default: none).
    #[arg(long, value_name = "TEXT")]
    y_label: Option<String>,
    /// Replace an existing output file.
    #[arg(long)]
    force: bool,
    /// Do not print what was drawn.
    #[arg(short, long)]
    quiet: bool,
}

pub fn run(args: PlotArgs) -> Result<ExitCode> {
    if args.output.exists() && !args.force {
        bail!(
            "{} exists; pass --force to overwrite it",
            args.output.display()
        );
    }
    let title = args.title.clone().unwrap_or_else(|| {
        args.data.file_name().map_or_else(
            || args.data.display().to_string(),
            |name| name.to_string_lossy().into_owned(),
        )
    });
    let x_label = args.x_label.unwrap_or_default();
    let y_label = args.y_label.unwrap_or_default();
    let summary = if args.bars {
        let mut chart = read_bar_tsv(&args.data)?;
        (chart.title, chart.x_label, chart.y_label) = (title, x_label, y_label);
        write_bar_chart(&args.output, &chart)?;
        let bars: usize = chart
            .series
            .iter()
            .map(|s| s.bars.iter().flatten().count())
            .sum();
        format!(
            "{} series, {} categories, {bars} bars",
            chart.series.len(),
            chart.categories.len()
        )
    } else {
        let series = read_series_tsv(&args.data)?;
        let points: usize = series.iter().map(|s| s.points.len()).sum();
        let chart = Chart {
            title,
            x_label,
            y_label,
            series,
        };
        write_chart(&args.output, &chart)?;
        format!("{} series, {points} points", chart.series.len())
    };
    if !args.quiet {
        eprintln!("{}: {summary}", args.output.display());
    }
    Ok(ExitCode::SUCCESS)
}
