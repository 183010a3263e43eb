//! Why a training run could not start or finish.

use std::path::{Path, PathBuf};

use mouthpiece_core::features::FeatureConfigError;
use mouthpiece_core::ModelError;
use mouthpiece_io::audio::AudioError;
use mouthpiece_io::corpus::{CorpusError, ReferenceError};
use mouthpiece_perturb::PerturbError;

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
    /// A model file (`--init`, `--teacher`) cannot be used.
    #[error("{} is not a usable model file: {error}", path.display())]
    ModelFile {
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
    /// A recording's perturbed copies could not be made.
    #[error(transparent)]
    Load(#[from] LoadError),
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

/// Why a recording, or a perturbed copy of it, cannot be trained on. A recording's reason is
/// listed beside its file among the rejected ones, so the reasons that belong to one file do
/// not name it again.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The labels cannot be read or animated.
    #[error(transparent)]
    Labels(#[from] ReferenceError),
    /// The audio file cannot be read.
    #[error("cannot read: {0}")]
    Read(std::io::Error),
    /// The audio file of a recording being copied cannot be read.
    #[error("{}: cannot read: {error}", path.display())]
    ReadSource {
        /// The audio file.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The audio cannot be decoded.
    #[error(transparent)]
    Decode(#[from] AudioError),
    /// The decoder delivered another rate than the features use (a bug, if it happens).
    #[error("decoded at {found} Hz but the features need {wanted} Hz")]
    Rate {
        /// The decoded rate.
        found: u32,
        /// The features' rate.
        wanted: u32,
    },
    /// Features cannot be extracted with this configuration.
    #[error(transparent)]
    Features(#[from] FeatureConfigError),
    /// The audio is empty.
    #[error("no audio")]
    NoAudio,
    /// The labels cannot belong to the audio.
    #[error("labels ({}) cover {labels_s:.2} s but the audio lasts {audio_s:.2} s", labels.display())]
    Durations {
        /// The label file.
        labels: PathBuf,
        /// Seconds the labels cover.
        labels_s: f64,
        /// Seconds of audio.
        audio_s: f64,
    },
    /// A phone model was asked of labels without phones.
    #[error("{}: a phone model needs a TextGrid with a phones tier, not {kind} labels", labels.display())]
    NoPhones {
        /// The label file.
        labels: PathBuf,
        /// Its kind.
        kind: &'static str,
    },
    /// A phone of the labels is not one of the model's classes.
    #[error("{}: {error}", labels.display())]
    UnknownPhone {
        /// The label file.
        labels: PathBuf,
        /// The phone.
        error: mouthpiece_core::phones::UnknownPhone,
    },
    /// A dataset utterance has no item in the corpus it is said to come from (a bug).
    #[error("{0}: not in the corpus")]
    NotInCorpus(String),
    /// A perturbed copy cannot be made.
    #[error("{name}: augmentation ({draw}): {error}")]
    Copy {
        /// The utterance copied.
        name: String,
        /// The copy's draw.
        draw: String,
        /// Why.
        error: CopyError,
    },
}

/// Why one perturbed copy cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum CopyError {
    /// The recording has no sound to perturb.
    #[error("the recording is silent")]
    Silent,
    /// The draw's vocal-tract factor is outside what the filterbank warps.
    #[error("vocal-tract warp out of range")]
    Warp,
    /// The perturbation failed.
    #[error(transparent)]
    Perturb(#[from] PerturbError),
    /// Features of the copy cannot be extracted.
    #[error(transparent)]
    Features(#[from] FeatureConfigError),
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
