//! `mouthpiece plot DATA.tsv -o out.png`: a line chart of experiment results (say accuracy by
//! epoch, one line per recipe, error bars for the spread over seeds), drawn without plotting
//! software.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::Args;
use mouthpiece_eval::plot::{read_series_tsv, write_chart, Chart};

#[derive(Args)]
pub struct PlotArgs {
    /// Tab-separated data: a header line naming the columns `series`, `x`, `y` and optionally
    /// `low`, `high` (error bar ends, e.g. min and max over seeds), then one point per line.
    /// Columns may come in any order; others are ignored; blank lines and `#` lines are
    /// skipped.
    data: PathBuf,
    /// The PNG to write (800 × 500).
    #[arg(long, short = 'o', value_name = "PNG")]
    output: PathBuf,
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
}

pub fn run(args: PlotArgs) -> Result<ExitCode> {
    if args.output.exists() && !args.force {
        bail!(
            "{} exists; pass --force to overwrite it",
            args.output.display()
        );
    }
    let series = read_series_tsv(&args.data)?;
    let title = args.title.unwrap_or_else(|| {
        args.data.file_name().map_or_else(
            || args.data.display().to_string(),
            |name| name.to_string_lossy().into_owned(),
        )
    });
    let points: usize = series.iter().map(|s| s.points.len()).sum();
    let chart = Chart {
        title,
        x_label: args.x_label.unwrap_or_default(),
        y_label: args.y_label.unwrap_or_default(),
        series,
    };
    write_chart(&args.output, &chart)?;
    eprintln!(
        "{}: {} series, {points} points",
        args.output.display(),
        chart.series.len()
    );
    Ok(ExitCode::SUCCESS)
}
