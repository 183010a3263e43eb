//! Why a recording, a reference track or an option could not be used.

use mouthpiece_core::FeatureConfigError;
use mouthpiece_io::corpus::ReferenceError;
use mouthpiece_io::AudioError;

/// Why a recording, a reference track or an option could not be used. Errors of one file
/// become the rejection of the pairs it is in ([`crate::Rejection::Error`]).
#[derive(Debug, thiserror::Error)]
pub enum AugmentError {
    /// The audio could not be read.
    #[error(transparent)]
    Audio(#[from] AudioError),
    /// The recording's features could not be computed.
    #[error("{file}: cannot compute DTW features: {error}")]
    Features {
        /// The audio file.
        file: String,
        /// Why.
        error: FeatureConfigError,
    },
    /// The reference track could not be made from the labels.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// The `@FILE` reference list could not be read.
    #[error("{file}: cannot read the reference list: {error}")]
    ReferenceList {
        /// The list.
        file: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The reference spec names nothing.
    #[error("empty reference spec (expected SPK,SPK…, all or @FILE)")]
    EmptyReferenceSpec,
    /// An unknown `--step` name.
    #[error("unknown step pattern {0:?} (expected symmetric2, symmetricP05 or symmetricP1)")]
    UnknownStepPattern(String),
    /// An unknown `--features` name.
    #[error("unknown DTW features {0:?} (expected mfcc or all)")]
    UnknownFeatures(String),
}
