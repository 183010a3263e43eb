//! Errors of reading, checking and writing cue files.

use mouthpiece_core::VisemeSet;

/// A cue file could not be read, checked or written.
///
/// `name` is the file as the caller named it, `line` a 1-based line number, `msg` the problem.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
#[allow(missing_docs)] // the fields are described once, above, rather than per variant
pub enum CueError {
    /// Malformed content at a known line (1-based).
    #[error("{name}:{line}: {msg}")]
    Syntax {
        name: String,
        line: usize,
        msg: String,
    },
    /// The file could not be read.
    #[error("{name}: cannot read the file: {source}")]
    Read {
        name: String,
        #[source]
        source: std::io::Error,
    },
    /// Neither the extension nor the content identifies the format.
    #[error("{name}: cannot tell the cue format (use a .tsv, .json, .xml or .dat extension)")]
    UnknownFormat { name: String },
    /// A cue's shape is not a shape of the expected chart.
    #[error(
        "{name}: cue at {time:.2} s has shape {shape:?}, which is not a shape of the {set} chart \
         (expected one of {expected})",
        expected = set.shapes().join(", ")
    )]
    UnknownShape {
        /// The track's sound file (may be empty).
        name: String,
        shape: String,
        time: f64,
        set: VisemeSet,
    },
    /// DAT output with Preston Blair names was asked for a shape that has none.
    #[error(
        "shape {shape:?} has no Preston Blair name; only Rhubarb's shapes A-H and X do \
         (write the track in the Rhubarb chart)"
    )]
    NoPrestonBlairName { shape: String },
    /// DAT at a frame rate outside 1..=100 fps: Rhubarb's animation has centisecond
    /// resolution, so faster frames would repeat or skip.
    #[error("DAT frame rate {fps} fps is not supported (use 1 to 100 fps)")]
    BadFrameRate { fps: mouthpiece_core::Fps },
    /// Writing to the output failed.
    #[error("cannot write the cue file: {0}")]
    Write(#[from] std::io::Error),
}

impl CueError {
    pub(crate) fn syntax(name: &str, line: usize, msg: impl Into<String>) -> CueError {
        CueError::Syntax {
            name: name.into(),
            line,
            msg: msg.into(),
        }
    }
}
