//! Speech level, for signal-to-noise ratios that mean what they say.

/// Blocks of 10 ms at 16 kHz.
const BLOCK: usize = 160;
/// Blocks more than this far below the loudest count as pauses, not speech.
const ACTIVE_RANGE_DB: f32 = 40.0;

/// Mean power of the active parts of `x`: the 10 ms blocks within 40 dB of the loudest block (a
/// simple stand-in for ITU-T P.56's active speech level). Pauses would otherwise make a
/// 20 dB SNR mean much more noise in a sentence with long silences than in one without.
/// Zero for silence.
pub fn active_power(x: &[f32]) -> f64 {
    let powers: Vec<f64> = x.chunks(BLOCK).map(mean_power).collect();
    let peak = powers.iter().copied().fold(0.0, f64::max);
    if peak <= 0.0 {
        return 0.0;
    }
    let threshold = peak * 10f64.powf(-f64::from(ACTIVE_RANGE_DB) / 10.0);
    let active: Vec<f64> = powers.into_iter().filter(|&p| p >= threshold).collect();
    active.iter().sum::<f64>() / active.len() as f64
}

/// Mean of x² (0 for an empty slice).
pub fn mean_power(x: &[f32]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    x.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>() / x.len() as f64
}

/// Adds `noise` to `x` scaled so that active speech power over noise power is `snr_db`.
/// Leaves `x` unchanged when either is silent.
pub fn mix_at_snr(x: &mut [f32], noise: &[f32], snr_db: f32) {
    let speech = active_power(x);
    let noise_power = mean_power(&noise[..noise.len().min(x.len())]);
    if speech <= 0.0 || noise_power <= 0.0 {
        return;
    }
    let gain = (speech / noise_power / 10f64.powf(f64::from(snr_db) / 10.0)).sqrt() as f32;
    for (s, n) in x.iter_mut().zip(noise) {
        *s += gain * n;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pauses_do_not_lower_the_active_level() {
        let tone: Vec<f32> = (0..16_000).map(|n| (n as f32 * 0.1).sin() * 0.5).collect();
        let mut padded = vec![0.0; 32_000];
        padded.extend_from_slice(&tone);
        let a = active_power(&tone);
        assert!((active_power(&padded) - a).abs() < 1e-9);
        assert!((a - 0.125).abs() < 1e-3);
        assert_eq!(active_power(&[0.0; 500]), 0.0);
    }

    #[test]
    fn mixing_reaches_the_requested_snr() {
        let tone: Vec<f32> = (0..16_000).map(|n| (n as f32 * 0.1).sin() * 0.5).collect();
        let noise: Vec<f32> = (0..16_000).map(|n| (n as f32 * 2.7).cos()).collect();
        let mut mixed = tone.clone();
        mix_at_snr(&mut mixed, &noise, 20.0);
        let added: Vec<f32> = mixed.iter().zip(&tone).map(|(m, t)| m - t).collect();
        let snr = 10.0 * (active_power(&tone) / mean_power(&added)).log10();
        assert!((snr - 20.0).abs() < 0.01, "{snr}");
    }
}
