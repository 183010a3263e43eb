//! # mouthpiece-core
//!
//! The real-time heart of Mouthpiece: streaming 16 kHz audio in, discrete visemes out, as in
//! Aneja & Li, "Real-Time Lip Sync for Live 2D Animation". The modules follow the data flow:
//!
//! ```text
//! samples ─► features (conditioner → MFCC + log energy → deltas) ─► model (normalise → LSTM →
//! logits, temporal shift d) ─► decision (mouth class, then viseme) ─► filter (100 Hz noise
//! filter → output frame rate → no 1-frame visemes) ─► VisemeEvent
//! ```
//!
//! No ML framework, no I/O, no async; after construction the hot path does not allocate, so it can
//! run inside an audio thread, another program or WebAssembly.
//!
//! # Timing conventions
//!
//! - **Steps.** The model runs at 100 Hz. Step t covers [10t, 10t + 10) ms of the stream; its
//!   feature window (25 ms) is centred on the step (see [`features`]). Feature frame t needs the
//!   windows of steps t + 1 and t + 2 for its derivatives: 32.5 ms of lookahead.
//! - **Temporal shift.** After feature frame t the LSTM's output is the viseme of step t − d
//!   (d = [`Model::shift`], the paper's 6): d more steps of lookahead.
//! - **Noise filter.** A changed prediction is kept only if the next three predictions agree, so
//!   step s is decided once step s + 3 has been predicted ([`filter::NoiseFilter`]).
//! - **Output frames.** Frame k at `fps` covers [k/fps, (k+1)/fps) s and shows the filtered viseme
//!   of the step containing its centre, ⌊100·(k + ½)/fps⌋; then no viseme may last a single frame
//!   ([`filter::MinimumDuration`], causal). A finished stream of n samples has ⌊n·fps/16000⌋
//!   frames, the same count as the reference tracks of `shared/reference/visemes.md`.
//! - **Latency.** [`Model::latency_ms`] = 32.5 + 10·d + 30 ms (122.5 ms for d = 6; the paper
//!   rounds the same terms to 33 + 60 + 30 = 123 ms), plus the resampler's delay when the input
//!   is not at 16 kHz ([`LipSync::latency_ms`]).
//!
//! # Example
//!
//! ```
//! use mouthpiece_core::{EngineConfig, Fps, LipSync, Model};
//!
//! let model = Model::seeded(32, 6, 1); // a real model comes from `Model::from_bytes`
//! let mut engine = LipSync::new(&model, EngineConfig { fps: Fps::from(24), input_rate: 48_000 })?;
//! let chunk = vec![0.0f32; 480]; // 10 ms from a 48 kHz microphone
//! for _ in 0..100 {
//!     engine.push(&chunk, |event| println!("{:.3} s {}", event.time, event.viseme));
//! }
//! engine.finish(|event| println!("{:.3} s {}", event.time, event.viseme));
//! # Ok::<(), mouthpiece_core::EngineError>(())
//! ```

pub mod animator;
pub mod decision;
pub mod engine;
pub mod features;
pub mod filter;
pub mod fps;
pub mod model;
pub mod phones;
pub mod posteriors;
pub mod resample;
pub mod viseme;

pub use engine::{
    check_fps, check_runnable, sync_samples, EngineConfig, EngineError, LipSync, OwnedVisemeEvent,
    VisemeEvent,
};
pub use features::{
    extract_features, ConditionerConfig, FeatureConfig, FeatureConfigError, FeatureExtractor,
    FeatureMatrix, InputConditioner, SAMPLE_RATE,
};
pub use fps::Fps;
pub use model::{Model, ModelError, ModelMetadata, ModelOutputs};
pub use resample::{BlockResampler, ResampleError};
pub use viseme::{MouthClass, Viseme, VisemeSet, NUM_VISEMES};
