//! Speed perturbation (Ko et al. 2015): the recording played faster or slower, pitch and
//! formants moving with it, as a different talker's rate and voice would.

use mouthpiece_core::resample::resample;
use mouthpiece_core::ResampleError;

use crate::SAMPLE_RATE;

/// `x` played at `factor` times its speed (1.1: 10% faster and shorter): the samples are read as
/// if recorded at 16000·factor Hz and resampled to 16 kHz.
pub fn change_speed(x: &[f32], factor: f32) -> Result<Vec<f32>, ResampleError> {
    let rate = (SAMPLE_RATE as f32 * factor).round() as u32;
    if rate == SAMPLE_RATE {
        return Ok(x.to_vec());
    }
    resample(x, rate, SAMPLE_RATE)
}

/// The factor [`change_speed`] really applies: the resampling rate is a whole number of Hz.
pub fn effective_factor(factor: f32) -> f64 {
    (SAMPLE_RATE as f32 * factor).round() as f64 / f64::from(SAMPLE_RATE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faster_is_shorter_and_higher() {
        let hz = 500.0f32;
        let x: Vec<f32> = (0..16_000)
            .map(|n| (2.0 * std::f32::consts::PI * hz * n as f32 / 16_000.0).sin())
            .collect();
        let y = change_speed(&x, 1.1).unwrap();
        assert!((y.len() as f64 - 16_000.0 / 1.1).abs() < 2.0);
        // Zero crossings per second rise by the factor.
        let crossings = |v: &[f32]| v.windows(2).filter(|p| p[0] < 0.0 && p[1] >= 0.0).count();
        let rate = crossings(&y[500..14_000]) as f32 / (13_500.0 / 16_000.0);
        assert!((rate - hz * 1.1).abs() < 5.0, "{rate}");
        assert_eq!(change_speed(&x, 1.0).unwrap(), x);
    }
}
