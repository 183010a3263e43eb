//! PNG plots without plotting software: confusion heat maps ([`write_confusion12`],
//! [`write_confusion_class`]), line charts with error bars ([`write_chart`], with
//! [`read_series_tsv`] for data files) and grouped bar charts of categorical data
//! ([`write_bar_chart`], with [`read_bar_tsv`]). All draw on one small canvas with a built-in
//! 5×7 bitmap font, so no font files are needed.

mod bars;
mod canvas;
mod chart;
mod heatmap;

pub use bars::{parse_bar_tsv, read_bar_tsv, write_bar_chart, Bar, BarChart, BarSeries};
pub use chart::{
    parse_series_tsv, read_series_tsv, write_chart, Chart, DataError, Point, Series, CHART_HEIGHT,
    CHART_WIDTH, SERIES_COLOURS,
};
pub use heatmap::{write_confusion12, write_confusion_class};
/// The PNG codec the plots are written with, for programs (and tests) that read them back.
pub use png;

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file could not be created.
    #[error("{path}: cannot write: {error}")]
    Io {
        /// The image file.
        path: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The encoder failed (in practice: writing failed part way).
    #[error("{path}: cannot encode the PNG: {error}")]
    Png {
        /// The image file.
        path: String,
        /// The encoder's error.
        error: png::EncodingError,
    },
    /// The data cannot be drawn (nothing to plot, a value that is not finite …).
    #[error("{path}: cannot plot: {message}")]
    Invalid {
        /// The image file.
        path: String,
        /// What is wrong with the data.
        message: String,
    },
}

/// Writes a rendered plot to `path`, or says, naming the file, why its data cannot be drawn.
fn write_rendered(
    path: &std::path::Path,
    rendered: Result<canvas::Canvas, String>,
) -> Result<(), PlotError> {
    let canvas = rendered.map_err(|message| PlotError::Invalid {
        path: path.display().to_string(),
        message,
    })?;
    canvas.write_png(path)
}
