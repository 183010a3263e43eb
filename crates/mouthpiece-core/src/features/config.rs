//! Feature and conditioner configuration, validation and the latency they imply.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::mfcc::{MelFilterbank, VocalTractWarp};

/// The paper's 16 kHz: the rate features are computed at, so the rate every audio path converts
/// to (files in `mouthpiece-io`, microphones in the engine) and the default of
/// [`FeatureConfig::sample_rate`].
pub const SAMPLE_RATE: u32 = 16_000;

/// A configuration value the feature pipeline cannot work with.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("invalid feature config: `{field}` {reason}")]
pub struct FeatureConfigError {
    /// The offending field as named in [`FeatureConfig`] (`conditioner.*` for
    /// [`ConditionerConfig`] fields).
    pub field: &'static str,
    /// What is wrong with it.
    pub reason: String,
}

impl FeatureConfigError {
    fn new(field: &'static str, reason: impl Into<String>) -> Self {
        Self {
            field,
            reason: reason.into(),
        }
    }
}

/// Everything that determines the feature vectors; see the [module docs](super) for the exact
/// definition of each step. A trained model is only valid for the config it was trained with, so
/// serialised configs name every field (no defaults, unknown fields rejected).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureConfig {
    /// Input sample rate in Hz (16 000).
    pub sample_rate: u32,
    /// Analysis window length in samples (400 = 25 ms). Even.
    pub window: usize,
    /// Step between frames in samples (160 = 10 ms). Even, at most `window`.
    pub hop: usize,
    /// FFT length; the window is zero-padded to it (512).
    pub fft_size: usize,
    /// Number of triangular mel filters (26).
    pub n_mels: usize,
    /// Cepstral coefficients kept, c0 included (13).
    pub n_mfcc: usize,
    /// Lower edge of the first mel filter in Hz (20).
    pub f_min: f32,
    /// Upper edge of the last mel filter in Hz (8000).
    pub f_max: f32,
    /// Pre-emphasis coefficient a in `y[n] = x[n] − a·x[n−1]` (0.97).
    pub preemphasis: f32,
    /// Sinusoidal lifter length L (22); 0 disables liftering.
    pub lifter: f32,
    /// Delta regression half-width N in base frames (2).
    pub delta_width: usize,
    /// Past-only deltas: frame t carries the regression slope of base frames t − 2N … t (the
    /// slope at t − N) instead of the one centred on t, so features need no frames after t
    /// (lookahead window/2 instead of N·hop + window/2). For the lookahead experiment, which
    /// compares d = 0 with no feature lookahead against the paper's model. Absent in model files
    /// that do not use it.
    #[serde(default, skip_serializing_if = "is_false")]
    pub past_only_deltas: bool,
    /// The input conditioner run before everything else.
    pub conditioner: ConditionerConfig,
}

fn is_false(v: &bool) -> bool {
    !*v
}

impl Default for FeatureConfig {
    fn default() -> Self {
        Self {
            sample_rate: SAMPLE_RATE,
            window: 400,
            hop: 160,
            fft_size: 512,
            n_mels: 26,
            n_mfcc: 13,
            f_min: 20.0,
            f_max: 8000.0,
            preemphasis: 0.97,
            lifter: 22.0,
            delta_width: 2,
            past_only_deltas: false,
            conditioner: ConditionerConfig::default(),
        }
    }
}

impl FeatureConfig {
    /// Length of one base vector: the cepstral coefficients and the log energy.
    pub fn base_dim(&self) -> usize {
        self.n_mfcc + 1
    }

    /// Length of one feature frame: the base vector and its deltas (28).
    pub fn dim(&self) -> usize {
        2 * self.base_dim()
    }

    /// Samples of history before sample 0 (zeros) so that window t is centred on step t.
    pub fn history(&self) -> usize {
        (self.window - self.hop) / 2
    }

    /// How far past the centre of step t the input reaches that frame t depends on: the end of
    /// window t + N, i.e. N·hop + window/2 samples (520 = 32.5 ms by default); window/2 with
    /// past-only deltas.
    pub fn lookahead_samples(&self) -> usize {
        self.delta_lookahead() * self.hop + self.window / 2
    }

    /// Base frames after t that feature frame t waits for: N, or 0 with past-only deltas.
    pub fn delta_lookahead(&self) -> usize {
        match self.past_only_deltas {
            true => 0,
            false => self.delta_width,
        }
    }

    /// [`lookahead_samples`](Self::lookahead_samples) in milliseconds (32.5, the paper's 33 ms).
    pub fn lookahead_ms(&self) -> f64 {
        self.lookahead_samples() as f64 * 1000.0 / f64::from(self.sample_rate)
    }

    /// Checks every field; [`FeatureExtractor::new`](super::FeatureExtractor::new) calls this.
    pub fn validate(&self) -> Result<(), FeatureConfigError> {
        self.validate_framing()?;
        self.validate_spectral()?;
        self.conditioner.validate(self.sample_rate)?;
        MelFilterbank::new(self, &VocalTractWarp::NONE).map(|_| ())
    }

    fn validate_framing(&self) -> Result<(), FeatureConfigError> {
        let err = FeatureConfigError::new;
        if self.sample_rate == 0 {
            return Err(err("sample_rate", "must be positive"));
        }
        if self.hop == 0 || self.hop % 2 != 0 {
            return Err(err(
                "hop",
                "must be positive and even (step centres on sample boundaries)",
            ));
        }
        if self.window < self.hop || self.window % 2 != 0 {
            return Err(err("window", "must be even and at least `hop`"));
        }
        if self.fft_size < self.window {
            return Err(err("fft_size", "must be at least `window`"));
        }
        if self.delta_width == 0 {
            return Err(err("delta_width", "must be at least 1"));
        }
        Ok(())
    }

    fn validate_spectral(&self) -> Result<(), FeatureConfigError> {
        let err = FeatureConfigError::new;
        if self.n_mels == 0 {
            return Err(err("n_mels", "must be at least 1"));
        }
        if self.n_mfcc == 0 || self.n_mfcc > self.n_mels {
            return Err(err("n_mfcc", "must be between 1 and `n_mels`"));
        }
        let nyquist = self.sample_rate as f32 / 2.0;
        if !(self.f_min.is_finite() && self.f_min >= 0.0) {
            return Err(err("f_min", "must be finite and non-negative"));
        }
        if !(self.f_max.is_finite() && self.f_max > self.f_min && self.f_max <= nyquist) {
            return Err(err(
                "f_max",
                "must be above `f_min` and at most sample_rate / 2",
            ));
        }
        if !(0.0..=1.0).contains(&self.preemphasis) {
            return Err(err("preemphasis", "must be in [0, 1]"));
        }
        if !(self.lifter.is_finite() && self.lifter >= 0.0) {
            return Err(err("lifter", "must be finite and non-negative"));
        }
        Ok(())
    }
}

/// The input conditioner: a gated automatic gain control followed by a soft limiter; see
/// [`InputConditioner`](super::InputConditioner) for the algorithm. Levels are in dBFS relative to
/// an RMS of 1.0 (a full-scale sine is −3 dBFS).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionerConfig {
    /// Off: samples pass unchanged (except non-finite ones, which become 0).
    pub enabled: bool,
    /// Level-measurement block in ms (10), aligned to absolute sample index 0.
    pub block_ms: f32,
    /// Level the envelope is steered to, dBFS (−18).
    pub target_dbfs: f32,
    /// Blocks at or below this level leave the envelope alone, dBFS (−55).
    pub gate_dbfs: f32,
    /// Envelope time constant while the level rises, ms (10).
    pub attack_ms: f32,
    /// Envelope time constant while the level falls, ms (1000).
    pub release_ms: f32,
    /// Blocks more than this many dB below the envelope count as pauses (15).
    pub relative_gate_db: f32,
    /// Envelope time constant for pause blocks, ms (5000): long enough to hold the gain through
    /// pauses, short enough to follow a talker who gets permanently quieter.
    pub pause_release_ms: f32,
    /// Time constant of the gain (in dB) following its target, ms (50).
    pub gain_smoothing_ms: f32,
    /// Lowest gain, dB (−20).
    pub min_gain_db: f32,
    /// Highest gain, dB (+30).
    pub max_gain_db: f32,
    /// The limiter is linear up to this magnitude and a tanh knee above it (0.5).
    pub limiter_knee: f32,
    /// The gain never lifts the tracked noise floor above this level, dBFS (−55; `None`: no
    /// such limit, as in model files written before it existed). Without it a microphone
    /// hissing at −50 dBFS had its noise boosted to speech level, and the mouth chattered
    /// through every pause.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_ceiling_dbfs: Option<f32>,
}

impl Default for ConditionerConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            block_ms: 10.0,
            target_dbfs: -18.0,
            gate_dbfs: -55.0,
            attack_ms: 10.0,
            release_ms: 1000.0,
            relative_gate_db: 15.0,
            pause_release_ms: 5000.0,
            gain_smoothing_ms: 50.0,
            min_gain_db: -20.0,
            max_gain_db: 30.0,
            limiter_knee: 0.5,
            noise_ceiling_dbfs: Some(-55.0),
        }
    }
}

impl ConditionerConfig {
    /// Length of a level-measurement block in samples at `sample_rate`.
    pub fn block_samples(&self, sample_rate: u32) -> usize {
        (f64::from(self.block_ms) * f64::from(sample_rate) / 1000.0).round() as usize
    }

    /// Checks every field for use at `sample_rate`.
    pub fn validate(&self, sample_rate: u32) -> Result<(), FeatureConfigError> {
        let err = FeatureConfigError::new;
        let all_finite = [
            self.block_ms,
            self.target_dbfs,
            self.gate_dbfs,
            self.attack_ms,
            self.release_ms,
            self.relative_gate_db,
            self.pause_release_ms,
            self.gain_smoothing_ms,
            self.min_gain_db,
            self.max_gain_db,
            self.limiter_knee,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !all_finite {
            return Err(err("conditioner", "all values must be finite"));
        }
        if self.block_samples(sample_rate) == 0 {
            return Err(err("conditioner.block_ms", "must give at least one sample"));
        }
        let taus = [
            self.attack_ms,
            self.release_ms,
            self.pause_release_ms,
            self.gain_smoothing_ms,
        ];
        if taus.iter().any(|&t| t < 0.0) {
            return Err(err("conditioner", "time constants must be non-negative"));
        }
        if self.relative_gate_db < 0.0 {
            return Err(err("conditioner.relative_gate_db", "must be non-negative"));
        }
        if self.min_gain_db > self.max_gain_db {
            return Err(err(
                "conditioner.min_gain_db",
                "must not exceed `max_gain_db`",
            ));
        }
        if !(self.limiter_knee > 0.0 && self.limiter_knee < 1.0) {
            return Err(err("conditioner.limiter_knee", "must be in (0, 1)"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_has_paper_latency() {
        let c = FeatureConfig::default();
        c.validate().unwrap();
        assert_eq!(c.dim(), 28);
        assert_eq!(c.history(), 120);
        assert_eq!(c.lookahead_samples(), 520);
        assert!((c.lookahead_ms() - 32.5).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_values() {
        let bad = |f: fn(&mut FeatureConfig)| {
            let mut c = FeatureConfig::default();
            f(&mut c);
            c.validate().unwrap_err().field
        };
        assert_eq!(bad(|c| c.hop = 161), "hop");
        assert_eq!(bad(|c| c.window = 100), "window");
        assert_eq!(bad(|c| c.fft_size = 256), "fft_size");
        assert_eq!(bad(|c| c.n_mfcc = 27), "n_mfcc");
        assert_eq!(bad(|c| c.f_max = 9000.0), "f_max");
        assert_eq!(bad(|c| c.delta_width = 0), "delta_width");
        assert_eq!(bad(|c| c.n_mels = 200), "n_mels");
        assert_eq!(
            bad(|c| c.conditioner.limiter_knee = 1.0),
            "conditioner.limiter_knee"
        );
        assert_eq!(bad(|c| c.conditioner.release_ms = f32::NAN), "conditioner");
    }

    #[test]
    fn serde_round_trip() {
        let c = FeatureConfig::default();
        let json = serde_json::to_string(&c).unwrap();
        assert_eq!(serde_json::from_str::<FeatureConfig>(&json).unwrap(), c);
        let typo = json.replace("\"lifter\"", "\"liftr\"");
        assert!(serde_json::from_str::<FeatureConfig>(&typo).is_err());
    }
}
