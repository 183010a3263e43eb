//! Audio features: input conditioner, MFCC + log energy at 100 Hz, and their deltas.
//!
//! This documentation is the specification; `tools/golden_features.py` implements it
//! independently in numpy and `tests/features_golden.rs` holds this code to it. Values are the
//! [`FeatureConfig`] defaults; every number below is a field of it.
//!
//! # Input and framing
//!
//! 16 kHz mono `f32` samples in [−1, 1]. Step t (t = 0, 1, …) covers [10t, 10t + 10) ms, hop 160
//! samples. Its analysis window, 400 samples (25 ms), is centred on the step centre (the boundary
//! before sample 160t + 80), so it spans samples [160t − 120, 160t + 280). Samples before 0 are
//! zeros: the extractor starts with 120 zeros of history. The centring keeps feature t about the
//! audio of step t, which is what the model's per-step labels refer to.
//!
//! # Per sample, over the whole stream
//!
//! 1. **Conditioner** ([`InputConditioner`], the stand-in for the paper's "online Hard Limiter"):
//!    a gated automatic gain control and a soft limiter, causal, zero latency; non-finite samples
//!    become 0. Defaults ([`ConditionerConfig`]): level per 10 ms block, absolute gate −55 dBFS,
//!    relative gate 15 dB below the envelope, attack 10 ms, release 1 s (5 s for pause blocks),
//!    envelope steered to −18 dBFS with gain −20…+30 dB smoothed over 50 ms, linear up to 0.5 and
//!    a tanh knee to 1.0 above. The gain for a block comes from earlier blocks only. Disabled by
//!    `conditioner.enabled = false` (samples then pass unchanged, non-finite ones as 0).
//! 2. **Pre-emphasis** `y[n] = x[n] − 0.97·x[n−1]` on the conditioned stream, `x[−1] = 0`. Applied
//!    across window boundaries (not per frame), so y for the first sample of a window uses the
//!    sample before it.
//!
//! # Per window (base vector, 14 values)
//!
//! 3. Hamming window `w[n] = 0.54 − 0.46·cos(2πn/(N − 1))`, N = 400 (symmetric), on y; zero-pad to
//!    512; power spectrum `P[k] = |X[k]|²`, k = 0..=256, without 1/N scaling.
//! 4. **Mel filterbank**: 26 triangular filters on the HTK mel scale m = 2595·log10(1 + f/700).
//!    28 edge frequencies equally spaced in mel from 20 Hz to 8000 Hz; filter j rises linearly
//!    in Hz from edge j to a peak of 1 at edge j + 1 and falls to 0 at edge j + 2. Weights are
//!    evaluated at each bin's frequency k·16000/512 (not snapped to bins); no area normalisation.
//!    `E_j = Σ_k w_j[k]·P[k]`.
//! 5. ln(max(E_j, 1e-10)) (natural log; silence gives −23.03).
//! 6. **DCT-II, orthonormal** (scipy `dct(type=2, norm='ortho')`) over the 26 log energies; keep
//!    c0..c12.
//! 7. **Lifter** c_n ·= 1 + (L/2)·sin(πn/L), L = 22 (c0 unchanged).
//! 8. **Log mean energy** ln(max(mean of x² over the window's 400 conditioned samples, 1e-10)),
//!    on x before pre-emphasis and windowing, so it measures the level the conditioner delivers.
//!
//! Base vector b_t = [c0..c12, logE].
//!
//! # Deltas and the feature frame (28 values)
//!
//! HTK regression with N = 2 ("averaged finite differences between MFCCs computed two windows
//! before and after", paper, "Feature Representation"), on all 14 base values:
//! d_t = (1·(b_(t+1) − b_(t−1)) + 2·(b_(t+2) − b_(t−2))) / (2·(1² + 2²)). For t − k < 0, b_0
//! stands in (edge replication). There is no right edge in a stream: frame t = [b_t, d_t] is
//! emitted as soon as base frame t + 2 exists. With `past_only_deltas` (for the lowest
//! latencies) frame t = [b_t, d_(t−2)] is emitted with base frame t. [`extract_features`] gives a finite buffer its
//! last frames by pushing zeros after it, so it is exactly a prefix-padded stream.
//!
//! Training may move the filterbank by a vocal-tract-length warp ([`VocalTractWarp`],
//! [`extract_warped_features`]); the engine never does.
//!
//! # Latency
//!
//! Frame t depends on input up to the end of window t + 2: 2·10 ms + 12.5 ms = 32.5 ms past the
//! centre of step t ([`FeatureConfig::lookahead_ms`]; the paper's 33 ms, "Model Latency"). The
//! conditioner adds none.
//!
//! # Numerics and streaming
//!
//! Window, FFT, filterbank, logs, DCT and deltas run in `f64` and frames are rounded to `f32` at
//! the end, so results match a float64 reference to about 1e-6. The same arithmetic happens in
//! the same order however the input is chunked, so streaming is bit-identical to one push. After
//! [`FeatureExtractor::new`], pushing does not allocate.

mod conditioner;
mod config;
mod delta;
mod extractor;
mod mfcc;
pub mod synth;

pub use conditioner::{soft_limit, InputConditioner};
pub use config::{ConditionerConfig, FeatureConfig, FeatureConfigError, SAMPLE_RATE};
pub use extractor::{extract_features, extract_warped_features, FeatureExtractor, FeatureMatrix};
pub use mfcc::VocalTractWarp;
