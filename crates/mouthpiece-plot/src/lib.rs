//! # mouthpiece-plot
//!
//! PNG charts, drawn with [plotters](https://docs.rs/plotters) on its bitmap backend: line
//! charts with error bars ([`write_chart`], with [`read_series_tsv`] for data files), grouped
//! bar charts of categorical data ([`write_bar_chart`], with [`read_bar_tsv`]) and heat maps
//! of confusion matrices ([`write_heat_map`]).
//!
//! Text is set in DejaVu Sans, embedded from `fonts/DejaVuSans.ttf` (its licence beside it),
//! so no system fonts or fontconfig are needed and the same data gives the same pixels on
//! every machine.

mod bars;
mod data;
mod frame;
mod heatmap;
mod line;
mod style;

use std::io::BufWriter;
use std::path::Path;

pub use bars::{write_bar_chart, Bar, BarChart, BarSeries};
pub use data::{parse_bar_tsv, parse_series_tsv, read_bar_tsv, read_series_tsv, DataError};
pub use heatmap::write_heat_map;
pub use line::{write_chart, Chart, Point, Series};
/// The PNG codec the plots are written with, for programs (and tests) that read them back.
pub use png;
pub use style::SERIES_COLOURS;

/// Width of a line or bar chart in pixels.
pub const CHART_WIDTH: usize = 800;
/// Height of a line or bar chart in pixels.
pub const CHART_HEIGHT: usize = 500;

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
    /// Plotters could not draw the chart.
    #[error("{path}: cannot draw: {message}")]
    Draw {
        /// The image file.
        path: String,
        /// Plotters' error.
        message: String,
    },
}

/// Why an image could not be rendered, before a file is named.
#[derive(Debug)]
enum Failure {
    /// The data cannot be drawn.
    Invalid(String),
    /// Plotters failed.
    Draw(String),
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for Failure
{
    fn from(error: plotters::drawing::DrawingAreaErrorKind<E>) -> Failure {
        Failure::Draw(error.to_string())
    }
}

/// A rendered RGB image, 8 bits per channel, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
struct Image {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Image {
    /// How many pixels have exactly `colour`.
    #[cfg(test)]
    fn count(&self, colour: [u8; 3]) -> usize {
        self.pixels(colour).len()
    }

    /// The (x, y) of every pixel of exactly `colour`.
    #[cfg(test)]
    fn pixels(&self, colour: [u8; 3]) -> Vec<(usize, usize)> {
        let width = self.width;
        self.rgb
            .chunks_exact(3)
            .enumerate()
            .filter(|(_, p)| *p == colour)
            .map(|(i, _)| (i % width, i / width))
            .collect()
    }
}

/// Writes a rendered image to `path`, or says, naming the file, why it could not be drawn.
fn write_rendered(path: &Path, rendered: Result<Image, Failure>) -> Result<(), PlotError> {
    let name = || path.display().to_string();
    let image = rendered.map_err(|failure| match failure {
        Failure::Invalid(message) => PlotError::Invalid {
            path: name(),
            message,
        },
        Failure::Draw(message) => PlotError::Draw {
            path: name(),
            message,
        },
    })?;
    let file = std::fs::File::create(path).map_err(|error| PlotError::Io {
        path: name(),
        error,
    })?;
    let mut encoder = png::Encoder::new(
        BufWriter::new(file),
        image.width as u32,
        image.height as u32,
    );
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let png_error = |error| PlotError::Png {
        path: name(),
        error,
    };
    let mut writer = encoder.write_header().map_err(png_error)?;
    writer.write_image_data(&image.rgb).map_err(png_error)?;
    writer.finish().map_err(png_error)
}
