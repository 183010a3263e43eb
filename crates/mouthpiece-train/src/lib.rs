//! # mouthpiece-train
//!
//! Trains the engine's lip-sync model (Aneja & Li, "Real-Time Lip Sync for Live 2D Animation")
//! on CPU with [candle](https://github.com/huggingface/candle): audio with forced-aligned phones
//! or hand-animated viseme tracks in, a `mouthpiece_core::Model` file out.
//!
//! ```text
//! corpus items ─► dataset (engine features + 24 fps track upsampled to 100 Hz, cached)
//!   ─► copies (perturbed versions of each recording, mouthpiece-perturb; one per epoch)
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
//! ## Speed (2-core machine shared with other builds, VCC2016 train speakers, 57 min of audio)
//!
//! One epoch of the paper recipe (hidden 200, batches of 20 whole sentences): 27.5 s with
//! candle's op-by-op autograd, 13–14 s with the fused recurrence ([`recurrence`]), a fast
//! `tanh` and allocator reuse ([`pipeline::configure_process`]); plus about 1.5 s of validation.
//! `--threads 2` is slower (17.5 s) whenever the second core is busy, as it is here, because
//! gemm's threads then wait for each other at every small per-step product: the default is 1.
//! Reproduce with `mouthpiece train … --epochs 1`, which prints the epoch time. The default
//! recipe's whole run (256 hidden units, 200 ms pieces of the original or a perturbed copy of
//! each recording, 17 epochs to early stopping, from an empty feature cache) took 9 min 08 s
//! alone on the machine, 82 s of it loading and perturbing, and 9 min 37 s beside another
//! training; with 200 units it took 6 min 13 s beside another training.

pub mod adam;
pub mod average;
pub mod batch;
pub mod cache;
pub mod checkpoint;
pub mod copies;
pub mod dataset;
pub mod error;
pub mod export;
pub mod network;
pub mod pipeline;
pub mod recipe;
pub mod recurrence;
pub use mouthpiece_perturb::rng;
pub mod trainer;

pub use dataset::{DataSummary, Dataset, NormStats, Utterance};
pub use error::TrainError;
pub use network::Network;
pub use pipeline::{configure_process, run, TrainJob, TrainReport};
pub use recipe::Recipe;
pub use trainer::{EpochRecord, Observer, StopReason, TrainState};
