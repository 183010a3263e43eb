//! Why a perturbation cannot be named or applied.

use mouthpiece_core::ResampleError;

use crate::augment::PERTURBATION_NAMES;
use crate::condition::STANDARD_CONDITIONS;

/// A perturbation list or condition that does not parse, or a signal it cannot be applied to.
#[derive(Debug, thiserror::Error)]
pub enum PerturbError {
    /// A condition's number (`white20`'s SNR, `reverb0.8`'s RT60) is missing or out of range.
    #[error("{input:?}: the {what} must be a number from {lo} to {hi}")]
    Number {
        /// The condition as given.
        input: String,
        /// What the number is ("SNR in dB").
        what: &'static str,
        /// The least accepted value.
        lo: f32,
        /// The greatest accepted value.
        hi: f32,
    },
    /// A condition of no known name.
    #[error("unknown condition {0:?}: use one of {STANDARD_CONDITIONS}")]
    UnknownCondition(String),
    /// `copies=N` with N out of range.
    #[error("{0:?}: copies must be 1 to 16")]
    Copies(String),
    /// A perturbation of no known name.
    #[error(
        "unknown perturbation {0:?}: use {names} (comma-separated), copies=N, or none",
        names = PERTURBATION_NAMES.join(", ")
    )]
    UnknownPerturbation(String),
    /// Babble asked of a pool with fewer than two recordings.
    #[error("babble needs at least two recordings to mix")]
    NoBabble,
    /// The speed change's resampling failed.
    #[error(transparent)]
    Speed(#[from] ResampleError),
}
