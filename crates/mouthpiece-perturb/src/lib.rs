//! Signal perturbations: what a live microphone does to a voice that a studio corpus does not.
//!
//! Two users, one set of operations:
//! - **Training augmentation** ([`augment`]): every recording gets perturbed copies drawn at
//!   random from an [`AugmentSpec`] — speed, vocal-tract length (applied by the feature code, see
//!   `mouthpiece_core::features::VocalTractWarp`), additive white or babble noise, a synthetic
//!   room, a telephone band — so a model trained on a handful of studio speakers meets other
//!   voices and rooms.
//! - **Robustness evaluation** ([`Condition`]): the fixed degradations `mouthpiece eval
//!   --degrade` applies to the dev recordings (white and babble noise at 20 dB SNR, a
//!   reverberant room, an 8 kHz telephone band), so degraded figures are reported beside clean
//!   ones.
//!
//! Every operation is deterministic given its seed; signals are 16 kHz mono `f32`.

pub mod augment;
mod band;
pub mod condition;
mod convolve;
pub mod delay;
mod error;
pub mod level;
pub mod noise;
pub mod rng;
pub mod room;
pub mod speed;

pub use augment::{AugmentSpec, Draw, NoiseDraw};
pub use condition::Condition;
pub use error::PerturbError;
pub use noise::BabblePool;
pub use rng::Rng;

/// The sample rate of every signal here (the engine's).
pub use mouthpiece_core::SAMPLE_RATE;
