//! The frames DTW compares: the engine's own features ([`extract_features`]), a chosen subset of
//! their columns, normalised per recording.
//!
//! The engine's 28-value frame is [c0..c12, logE, Δc0..Δc12, ΔlogE]. Two speakers reading the
//! same sentence differ in level, microphone and vocal tract; per-recording mean and variance
//! normalisation (CMVN) of each column removes the constant part of that, so the Euclidean
//! distance compares what is said rather than who says it. c0 and logE measure loudness, which
//! CMVN only partly equalises; yet the energy contour marks pauses and syllables, and keeping it
//! measured slightly better (`docs/augmentation.md`), so [`DtwFeatures::All`] is the default and
//! [`DtwFeatures::Mfcc`] (no energy terms) the alternative.

use mouthpiece_core::{extract_features, FeatureConfig, FeatureConfigError};

/// Which feature columns DTW compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize)]
pub enum DtwFeatures {
    /// c1..c12 and their deltas (24 values): no energy terms.
    Mfcc,
    /// All 28 values, energy (c0, logE) and its deltas included: the default, slightly better
    /// than `Mfcc` on VCC2016 (`docs/augmentation.md`).
    #[default]
    All,
}

impl DtwFeatures {
    /// The feature kind's name in options and reports.
    pub fn id(self) -> &'static str {
        match self {
            DtwFeatures::Mfcc => "mfcc",
            DtwFeatures::All => "all",
        }
    }

    /// The kept column indices of a frame with `n_mfcc` cepstra plus logE, then their deltas.
    fn columns(self, n_mfcc: usize) -> Vec<usize> {
        let base = n_mfcc + 1;
        match self {
            DtwFeatures::All => (0..2 * base).collect(),
            DtwFeatures::Mfcc => (1..n_mfcc).chain(base + 1..base + n_mfcc).collect(),
        }
    }
}

impl std::str::FromStr for DtwFeatures {
    type Err = crate::AugmentError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "mfcc" => Ok(DtwFeatures::Mfcc),
            "all" => Ok(DtwFeatures::All),
            _ => Err(crate::AugmentError::UnknownFeatures(s.to_string())),
        }
    }
}

/// A recording's DTW frames: row-major, `dim` values per 10 ms step.
#[derive(Clone, Debug, PartialEq)]
pub struct DtwFrames {
    /// `frames × dim` values, row-major.
    pub data: Vec<f32>,
    /// Values per step.
    pub dim: usize,
    /// Steps.
    pub frames: usize,
}

/// Features of 16 kHz mono `samples`, column subset `which`, each column normalised to zero
/// mean and unit variance over the recording.
pub fn dtw_frames(
    config: &FeatureConfig,
    samples: &[f32],
    which: DtwFeatures,
) -> Result<DtwFrames, FeatureConfigError> {
    let matrix = extract_features(config, samples)?;
    let columns = which.columns(config.n_mfcc);
    let mut data: Vec<f32> = matrix
        .rows()
        .flat_map(|row| columns.iter().map(|&c| row[c]))
        .collect();
    normalise_columns(&mut data, columns.len());
    Ok(DtwFrames {
        data,
        dim: columns.len(),
        frames: matrix.frames,
    })
}

/// Per-column mean and variance normalisation in place (constant columns become 0).
pub fn normalise_columns(data: &mut [f32], dim: usize) {
    let n = data.len() / dim.max(1);
    if n == 0 {
        return;
    }
    for c in 0..dim {
        let column = || data.iter().skip(c).step_by(dim);
        let mean = column().map(|&v| f64::from(v)).sum::<f64>() / n as f64;
        let var = column()
            .map(|&v| (f64::from(v) - mean).powi(2))
            .sum::<f64>()
            / n as f64;
        let scale = if var > 1e-12 { 1.0 / var.sqrt() } else { 0.0 };
        for v in data.iter_mut().skip(c).step_by(dim) {
            *v = ((f64::from(*v) - mean) * scale) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mfcc_columns_leave_out_energy() {
        let cols = DtwFeatures::Mfcc.columns(13);
        assert_eq!(cols.len(), 24);
        assert!(!cols.contains(&0) && !cols.contains(&13));
        assert!(!cols.contains(&14) && !cols.contains(&27));
        assert_eq!(DtwFeatures::All.columns(13).len(), 28);
    }

    #[test]
    fn columns_are_normalised() {
        let mut d = vec![1.0, 5.0, 3.0, 5.0, 5.0, 5.0];
        normalise_columns(&mut d, 2);
        assert!((d[0] + 1.2247).abs() < 1e-3 && d[2].abs() < 1e-6);
        assert_eq!(d[1], 0.0);
    }
}
