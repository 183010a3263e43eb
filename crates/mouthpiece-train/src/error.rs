//! Why a training run could not start or finish.

use std::path::{Path, PathBuf};

use mouthpiece_core::ModelError;
use mouthpiece_io::corpus::CorpusError;

/// Why a training run could not start or finish. Each message includes its cause, so none is
/// given as an error source as well (a chain would print it twice).
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A file or folder could not be read, written or created.
    #[error("cannot {action} {}: {error}", path.display())]
    Io {
        /// What was being done: "read", "write", "create" …
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The `--init` model cannot be used.
    #[error("{} is not a usable model file: {error}", path.display())]
    InitModel {
        /// The model file.
        path: PathBuf,
        /// Why.
        error: ModelError,
    },
    /// The trained weights do not make an engine model (a bug, if it happens).
    #[error("cannot export the trained model: {0}")]
    Export(ModelError),
    /// The checkpoint beside the output cannot be used to resume (the message names it).
    #[error("{0}")]
    Checkpoint(String),
    /// The recipe, the options or the data leave nothing sensible to train.
    #[error("{0}")]
    Invalid(String),
    /// A corpus could not be scanned.
    #[error(transparent)]
    Corpus(#[from] CorpusError),
    /// A tensor operation failed (out of memory, or a bug).
    #[error("tensor computation failed: {0}")]
    Tensor(candle_core::Error),
    /// The threads that load the data could not be started.
    #[error("cannot start the loading threads: {0}")]
    Threads(rayon::ThreadPoolBuildError),
    /// The checkpoint's description could not be written as JSON.
    #[error("cannot encode the checkpoint: {0}")]
    Json(serde_json::Error),
}

impl From<candle_core::Error> for TrainError {
    fn from(error: candle_core::Error) -> Self {
        TrainError::Tensor(error)
    }
}

impl From<rayon::ThreadPoolBuildError> for TrainError {
    fn from(error: rayon::ThreadPoolBuildError) -> Self {
        TrainError::Threads(error)
    }
}

impl From<serde_json::Error> for TrainError {
    fn from(error: serde_json::Error) -> Self {
        TrainError::Json(error)
    }
}

impl TrainError {
    /// An I/O error `action`ing `path`.
    pub(crate) fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.to_path_buf();
        move |error| TrainError::Io {
            action,
            path,
            error,
        }
    }
}

/// The result of training steps.
pub type Result<T, E = TrainError> = std::result::Result<T, E>;
