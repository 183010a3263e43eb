//! One base vector from one analysis window: pre-emphasis, Hamming window, power spectrum, mel
//! filterbank, log, DCT-II, lifter, plus the log mean energy. Internally `f64` throughout, so the
//! result is within rounding of a float64 reference.

use std::f64::consts::PI;
use std::fmt;
use std::sync::Arc;

use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};

use super::config::{FeatureConfig, FeatureConfigError};

/// Floor applied before every logarithm, so silence gives ln(1e-10) rather than −inf.
pub(crate) const LOG_FLOOR: f64 = 1e-10;

/// HTK mel scale: m = 2595·log10(1 + f/700).
pub(crate) fn hz_to_mel(hz: f64) -> f64 {
    2595.0 * (1.0 + hz / 700.0).log10()
}

/// Inverse of [`hz_to_mel`].
pub(crate) fn mel_to_hz(mel: f64) -> f64 {
    700.0 * (10f64.powf(mel / 2595.0) - 1.0)
}

/// Triangular filters stored sparsely: filter j has weights for bins `first[j]..first[j] + len`.
#[derive(Clone, Debug)]
pub(crate) struct MelFilterbank {
    first: Vec<usize>,
    weights: Vec<Vec<f64>>,
}

impl MelFilterbank {
    /// Filter edges equally spaced in mel from f_min to f_max; each triangle is linear in Hz
    /// between its edges, peak 1 at its centre, evaluated at every bin frequency k·sr/fft_size
    /// (moved by `warp`, which is the identity for the engine).
    pub(crate) fn new(
        config: &FeatureConfig,
        warp: &VocalTractWarp,
    ) -> Result<Self, FeatureConfigError> {
        let edges = Self::edges_hz(config);
        let bin_hz = f64::from(config.sample_rate) / config.fft_size as f64;
        let n_bins = config.fft_size / 2 + 1;
        let nyquist = f64::from(config.sample_rate) / 2.0;
        let mut first = Vec::with_capacity(config.n_mels);
        let mut weights = Vec::with_capacity(config.n_mels);
        for (j, e) in edges.windows(3).enumerate() {
            let w: Vec<f64> = (0..n_bins)
                .map(|k| warp.apply(k as f64 * bin_hz, nyquist))
                .map(|f| triangle(f, e[0], e[1], e[2]))
                .collect();
            let Some(lo) = w.iter().position(|&v| v > 0.0) else {
                return Err(FeatureConfigError {
                    field: "n_mels",
                    reason: format!("filter {j} covers no FFT bin: use fewer or a larger fft_size"),
                });
            };
            let hi = w.iter().rposition(|&v| v > 0.0).unwrap_or(lo);
            first.push(lo);
            weights.push(w[lo..=hi].to_vec());
        }
        Ok(Self { first, weights })
    }

    fn edges_hz(config: &FeatureConfig) -> Vec<f64> {
        let lo = hz_to_mel(f64::from(config.f_min));
        let hi = hz_to_mel(f64::from(config.f_max));
        let step = (hi - lo) / (config.n_mels + 1) as f64;
        (0..config.n_mels + 2)
            .map(|i| mel_to_hz(lo + i as f64 * step))
            .collect()
    }

    /// Writes ln(max(filter energy, LOG_FLOOR)) for each filter.
    fn log_energies(&self, power: &[f64], out: &mut [f64]) {
        for ((o, &lo), w) in out.iter_mut().zip(&self.first).zip(&self.weights) {
            let e: f64 = w.iter().zip(&power[lo..]).map(|(a, b)| a * b).sum();
            *o = e.max(LOG_FLOOR).ln();
        }
    }
}

/// Vocal-tract-length perturbation (Jaitly & Hinton 2013): the filterbank reads the spectrum at
/// frequencies scaled by α, piecewise linearly so that the Nyquist frequency stays in place. A
/// training-time augmentation that makes one speaker sound like speakers with longer or shorter
/// vocal tracts; the engine always uses α = 1, which leaves the filterbank bit-identical.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VocalTractWarp {
    alpha: f64,
}

impl VocalTractWarp {
    /// No warp: the engine's filterbank.
    pub const NONE: VocalTractWarp = VocalTractWarp { alpha: 1.0 };
    /// Above this share of the Nyquist frequency (divided by α when α > 1) the warp bends back
    /// towards the identity, so no band is read from beyond the spectrum.
    const KNEE: f64 = 0.8;

    /// A warp by `alpha`, which must lie in [0.7, 1.4] (the usual range is 0.9–1.1).
    pub fn new(alpha: f64) -> Option<VocalTractWarp> {
        (0.7..=1.4)
            .contains(&alpha)
            .then_some(VocalTractWarp { alpha })
    }

    /// The factor α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    fn apply(&self, f: f64, nyquist: f64) -> f64 {
        let a = self.alpha;
        if a == 1.0 {
            return f;
        }
        let knee = Self::KNEE * nyquist * a.min(1.0) / a;
        if f <= knee {
            f * a
        } else {
            // The straight line from (knee, a·knee) to (nyquist, nyquist).
            a * knee + (nyquist - a * knee) * (f - knee) / (nyquist - knee)
        }
    }
}

fn triangle(f: f64, lo: f64, centre: f64, hi: f64) -> f64 {
    let rising = (f - lo) / (centre - lo);
    let falling = (hi - f) / (hi - centre);
    rising.min(falling).max(0.0)
}

/// Computes base vectors; owns every buffer it needs, so [`compute`](Self::compute) does not
/// allocate.
#[derive(Clone)]
pub(crate) struct MfccFrontEnd {
    window: Vec<f64>,
    preemphasis: f64,
    fft: Arc<dyn RealToComplex<f64>>,
    fft_in: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    power: Vec<f64>,
    mel: MelFilterbank,
    log_mel: Vec<f64>,
    /// n_mfcc × n_mels, row-major, lifter folded out (applied after).
    dct: Vec<f64>,
    lifter: Vec<f64>,
}

impl fmt::Debug for MfccFrontEnd {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MfccFrontEnd")
            .field("window", &self.window.len())
            .field("fft_size", &self.fft_in.len())
            .field("n_mels", &self.log_mel.len())
            .field("n_mfcc", &self.lifter.len())
            .finish_non_exhaustive()
    }
}

impl MfccFrontEnd {
    /// `config` must already be valid.
    pub(crate) fn new(
        config: &FeatureConfig,
        warp: &VocalTractWarp,
    ) -> Result<Self, FeatureConfigError> {
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(config.fft_size);
        Ok(Self {
            window: hamming(config.window),
            preemphasis: f64::from(config.preemphasis),
            fft_in: fft.make_input_vec(),
            spectrum: fft.make_output_vec(),
            scratch: fft.make_scratch_vec(),
            fft,
            power: vec![0.0; config.fft_size / 2 + 1],
            mel: MelFilterbank::new(config, warp)?,
            log_mel: vec![0.0; config.n_mels],
            dct: dct_ii_ortho(config.n_mfcc, config.n_mels),
            lifter: sinusoidal_lifter(config.n_mfcc, f64::from(config.lifter)),
        })
    }

    /// `samples` holds the conditioned window preceded by the one sample before it (the
    /// pre-emphasis memory), `window + 1` values; writes [c0..c(n_mfcc−1), logE] to `base`.
    pub(crate) fn compute(&mut self, samples: &[f32], base: &mut [f64]) {
        let n_mfcc = self.lifter.len();
        base[n_mfcc] = log_mean_energy(&samples[1..]);
        self.power_spectrum(samples);
        self.mel.log_energies(&self.power, &mut self.log_mel);
        for (n, c) in base[..n_mfcc].iter_mut().enumerate() {
            let row = &self.dct[n * self.log_mel.len()..(n + 1) * self.log_mel.len()];
            let v: f64 = row.iter().zip(&self.log_mel).map(|(a, b)| a * b).sum();
            *c = v * self.lifter[n];
        }
    }

    fn power_spectrum(&mut self, samples: &[f32]) {
        let a = self.preemphasis;
        let (head, tail) = self.fft_in.split_at_mut(self.window.len());
        for ((dst, w), pair) in head.iter_mut().zip(&self.window).zip(samples.windows(2)) {
            *dst = (f64::from(pair[1]) - a * f64::from(pair[0])) * w;
        }
        tail.fill(0.0);
        self.fft
            .process_with_scratch(&mut self.fft_in, &mut self.spectrum, &mut self.scratch)
            .expect("buffer lengths come from the plan");
        for (p, c) in self.power.iter_mut().zip(&self.spectrum) {
            *p = c.re * c.re + c.im * c.im;
        }
    }
}

/// ln(max(mean of x², LOG_FLOOR)) over the conditioned window, before pre-emphasis.
fn log_mean_energy(window: &[f32]) -> f64 {
    let sum: f64 = window.iter().map(|&x| f64::from(x) * f64::from(x)).sum();
    (sum / window.len() as f64).max(LOG_FLOOR).ln()
}

/// Symmetric Hamming window 0.54 − 0.46·cos(2πn/(N−1)).
fn hamming(n: usize) -> Vec<f64> {
    let denom = (n - 1) as f64;
    (0..n)
        .map(|i| 0.54 - 0.46 * (2.0 * PI * i as f64 / denom).cos())
        .collect()
}

/// Orthonormal DCT-II rows 0..n_out over n_in inputs (scipy `dct(type=2, norm='ortho')`).
fn dct_ii_ortho(n_out: usize, n_in: usize) -> Vec<f64> {
    let m = n_in as f64;
    let mut rows = Vec::with_capacity(n_out * n_in);
    for k in 0..n_out {
        let scale = if k == 0 {
            (1.0 / m).sqrt()
        } else {
            (2.0 / m).sqrt()
        };
        rows.extend(
            (0..n_in).map(|n| scale * (PI * k as f64 * (2 * n + 1) as f64 / (2.0 * m)).cos()),
        );
    }
    rows
}

/// 1 + (L/2)·sin(πn/L); all ones for L = 0.
fn sinusoidal_lifter(n: usize, l: f64) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if l > 0.0 {
                1.0 + l / 2.0 * (PI * i as f64 / l).sin()
            } else {
                1.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn front() -> (FeatureConfig, MfccFrontEnd) {
        let c = FeatureConfig::default();
        let f = MfccFrontEnd::new(&c, &VocalTractWarp::NONE).unwrap();
        (c, f)
    }

    #[test]
    fn mel_scale_round_trips_and_matches_htk() {
        assert!((hz_to_mel(700.0) - 2595.0 * 2f64.log10()).abs() < 1e-9);
        for hz in [0.0, 20.0, 1000.0, 8000.0] {
            assert!((mel_to_hz(hz_to_mel(hz)) - hz).abs() < 1e-6);
        }
    }

    #[test]
    fn silence_gives_log_floor() {
        let (c, mut f) = front();
        let mut base = vec![0.0; c.base_dim()];
        f.compute(&vec![0.0; c.window + 1], &mut base);
        let floor = LOG_FLOOR.ln();
        assert!((base[0] - floor * (c.n_mels as f64).sqrt()).abs() < 1e-9);
        assert!(base[1..c.n_mfcc].iter().all(|v| v.abs() < 1e-9));
        assert!((base[c.n_mfcc] - floor).abs() < 1e-12);
    }

    /// The mel band with the most energy for a pure tone at the centre of band `band`.
    fn loudest_band_for_tone_of_band(warp: VocalTractWarp, band: usize) -> usize {
        let c = FeatureConfig::default();
        let mut f = MfccFrontEnd::new(&c, &warp).unwrap();
        let hz = MelFilterbank::edges_hz(&c)[band + 1];
        let sr = f64::from(c.sample_rate);
        let tone: Vec<f32> = (0..=c.window)
            .map(|n| (0.5 * (2.0 * PI * hz * n as f64 / sr).sin()) as f32)
            .collect();
        f.power_spectrum(&tone);
        f.mel.log_energies(&f.power, &mut f.log_mel);
        (0..c.n_mels)
            .max_by(|&a, &b| f.log_mel[a].total_cmp(&f.log_mel[b]))
            .unwrap()
    }

    #[test]
    fn pure_tone_peaks_in_its_mel_band() {
        assert_eq!(loudest_band_for_tone_of_band(VocalTractWarp::NONE, 10), 10);
    }

    #[test]
    fn dct_is_orthonormal() {
        let n = 26;
        let full = dct_ii_ortho(n, n);
        for a in 0..n {
            for b in 0..n {
                let dot: f64 = (0..n).map(|i| full[a * n + i] * full[b * n + i]).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn filters_are_positive_on_their_support_only() {
        let (c, _) = front();
        let bank = MelFilterbank::new(&c, &VocalTractWarp::NONE).unwrap();
        assert_eq!(bank.weights.len(), 26);
        for w in &bank.weights {
            assert!(w.iter().all(|&v| v > 0.0 && v <= 1.0));
        }
        assert_eq!(bank.first[0], 1);
    }

    #[test]
    fn warp_scales_low_frequencies_and_keeps_nyquist() {
        let n = 8000.0;
        for alpha in [0.9, 1.1] {
            let w = VocalTractWarp::new(alpha).unwrap();
            assert!((w.apply(1000.0, n) - 1000.0 * alpha).abs() < 1e-9);
            assert!((w.apply(n, n) - n).abs() < 1e-9);
            // Monotonic, so filters keep their order.
            let f: Vec<f64> = (0..=80).map(|k| w.apply(k as f64 * 100.0, n)).collect();
            assert!(f.windows(2).all(|p| p[1] > p[0]));
        }
        assert_eq!(VocalTractWarp::NONE.apply(1234.5, n), 1234.5);
        assert!(VocalTractWarp::new(2.0).is_none());
    }

    #[test]
    fn a_tone_moves_to_a_higher_band_when_alpha_exceeds_one() {
        // With α > 1 the filterbank weight at frequency f is the one the engine gives α·f, so a
        // tone at the centre of band 10 lands in a higher band: formants move up, as for a
        // speaker with a shorter vocal tract.
        let peak = loudest_band_for_tone_of_band(VocalTractWarp::new(1.15).unwrap(), 10);
        assert!(peak > 10, "peak in band {peak}");
    }
}
