//! What can go wrong in a live session or the view server: [`LiveError`].

use mouthpiece_core::engine::EngineError;
use mouthpiece_io::{AudioError, CueError};

use crate::capture::CaptureError;

/// An error of this crate. Each message is a full sentence naming what failed (the file, the
/// address, the device); [`LiveError::is_usage`] tells the settings a user can fix on the
/// command line from failures of the machine or of a peer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LiveError {
    /// A setting, or a combination of settings, that cannot work.
    #[error("{0}")]
    Usage(String),
    /// No capture device can be used.
    #[error(transparent)]
    Capture(#[from] CaptureError),
    /// The input file cannot be decoded (the message names it).
    #[error(transparent)]
    Audio(#[from] AudioError),
    /// A cue file cannot be read (the message names it).
    #[error(transparent)]
    Cues(#[from] CueError),
    /// A file or folder cannot be read or written, an address cannot be listened on, or a
    /// thread or the async runtime cannot start: `what` says which.
    #[error("{what}: {source}")]
    Io {
        /// What was being done, naming the file or address.
        what: String,
        /// Why it failed.
        #[source]
        source: std::io::Error,
    },
    /// The engine cannot run on this input (its rate, the frame rate).
    #[error("cannot run the engine on {input}: {source}")]
    Engine {
        /// The input's name (a file or a device).
        input: String,
        /// Why not.
        #[source]
        source: EngineError,
    },
    /// A file's content is not what it must be (a cue file's shape outside the chart, a mouth
    /// image folder without images); the message names the file.
    #[error("{0}")]
    BadFile(String),
    /// An output's peer (VTube Studio, the benchmark's WebSocket) failed or broke the protocol.
    #[error("{0}")]
    Peer(String),
    /// A thread of the session ended unexpectedly.
    #[error("{0}")]
    Internal(String),
}

impl LiveError {
    /// True for settings the user gave that cannot work (exit code 2 on the command line).
    pub fn is_usage(&self) -> bool {
        match self {
            LiveError::Usage(_) => true,
            LiveError::Capture(e) => e.is_usage(),
            _ => false,
        }
    }

    /// A wrapper for [`std::io::Error`]s of doing `what`.
    pub(crate) fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> LiveError {
        let what = what.into();
        move |source| LiveError::Io { what, source }
    }
}

/// This crate's results.
pub type Result<T, E = LiveError> = std::result::Result<T, E>;
