//! # mouthpiece-train
//!
//! Trains the engine's lip-sync model (Aneja & Li, "Real-Time Lip Sync for Live 2D Animation")
//! on CPU with [candle](https://github.com/huggingface/candle): audio with forced-aligned phones
//! or hand-animated viseme tracks in, a `mouthpiece_core::Model` file out.
//!
//! ```text
//! corpus items ─► dataset (engine features + 24 fps track upsampled to 100 Hz, cached)
//!   ─► copies (perturbed versions of each recording, mouthpiece-perturb; one per epoch)
//!   ─► teacher (optional soft targets: teacher models' probabilities of every step)
//!   ─► batch (padded, time-major, targets shifted by d) ─► network (LSTM → dropout → linear)
//!   ─► trainer (Adam, optional weight average, validation, keep the best, early stopping,
//!      checkpoints) ─► export
//! ```
//!
//! [`pipeline::run`] is the whole of `mouthpiece train`; the modules are usable on their own
//! (the tests train on in-memory sequences).
//!
//! ## Determinism
//!
//! The same seed, data and recipe give the same model bytes: all randomness comes from
//! [`rng::Rng`] streams derived from the seed and the epoch, sums run in a fixed order, and the
//! provenance holds no timings. gemm splits matrix products across threads by output blocks,
//! never along the reduction, so the thread count does not change a single bit (measured: the
//! paper recipe's first VCC2016 epoch gives identical model bytes with `--threads 1` and `2`).
//! A different CPU family may still differ in the last bits (gemm picks its kernels at run time).
//!
//! ## Speed
//!
//! Most of an epoch is the LSTM recurrence, fused into one op ([`recurrence`]) with a fast
//! `tanh`; allocations are reused across batches ([`pipeline::configure_process`]). One thread
//! is the default: gemm's threads wait for each other at every small per-step product, which
//! costs more than a second thread gains whenever the other core is busy. The measured epoch
//! and run times are in the README (sections "Performance" and "The built-in model").

pub mod adam;
pub mod average;
pub mod batch;
pub mod cache;
pub mod calibrate;
pub mod checkpoint;
pub mod copies;
pub mod dataset;
pub mod epoch_mean;
pub mod error;
pub mod export;
pub mod network;
pub mod pipeline;
pub mod recipe;
pub mod recurrence;
pub use mouthpiece_perturb::rng;
pub mod teacher;
pub mod trainer;

pub use dataset::{DataSummary, Dataset, NormStats, Utterance};
pub use error::{CopyError, LoadError, TrainError};
pub use network::Network;
pub use pipeline::{configure_process, epoch_model_path, every_core, run, TrainJob, TrainReport};
pub use recipe::Recipe;
pub use trainer::{EpochMean, EpochRecord, Observer, StopReason, TrainState};
