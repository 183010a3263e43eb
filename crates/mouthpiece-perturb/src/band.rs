//! The telephone band: 300–3400 Hz, the passband of a narrow-band (8 kHz) phone line or a cheap
//! headset.

use crate::convolve::convolve;
use crate::SAMPLE_RATE;

/// Pass band edges in Hz.
const LOW_HZ: f64 = 300.0;
const HIGH_HZ: f64 = 3400.0;
/// Odd, so the filter has a whole-sample delay that can be removed exactly.
const TAPS: usize = 511;

/// `x` through a linear-phase 300–3400 Hz band-pass (windowed sinc, Blackman window), delay
/// removed so the timeline is unchanged.
pub fn telephone_band(x: &[f32]) -> Vec<f32> {
    let h = band_pass_kernel();
    let delay = TAPS / 2;
    let mut padded = x.to_vec();
    padded.extend(std::iter::repeat_n(0.0, delay));
    convolve(&padded, &h)[delay..].to_vec()
}

fn band_pass_kernel() -> Vec<f32> {
    let sr = f64::from(SAMPLE_RATE);
    let centre = (TAPS / 2) as f64;
    let sinc = |fc: f64, t: f64| {
        if t == 0.0 {
            2.0 * fc / sr
        } else {
            (2.0 * std::f64::consts::PI * fc * t / sr).sin() / (std::f64::consts::PI * t)
        }
    };
    (0..TAPS)
        .map(|n| {
            let t = n as f64 - centre;
            let x = 2.0 * std::f64::consts::PI * n as f64 / (TAPS - 1) as f64;
            let blackman = 0.42 - 0.5 * x.cos() + 0.08 * (2.0 * x).cos();
            ((sinc(HIGH_HZ, t) - sinc(LOW_HZ, t)) * blackman) as f32
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::level::mean_power;

    fn tone(hz: f32) -> Vec<f32> {
        (0..16_000)
            .map(|n| (2.0 * std::f32::consts::PI * hz * n as f32 / 16_000.0).sin())
            .collect()
    }

    #[test]
    fn passes_the_voice_band_and_stops_the_rest() {
        let gain = |hz: f32| {
            let x = tone(hz);
            let y = telephone_band(&x);
            assert_eq!(y.len(), x.len());
            (mean_power(&y[1000..15_000]) / mean_power(&x[1000..15_000])).sqrt()
        };
        assert!((gain(1000.0) - 1.0).abs() < 0.02);
        assert!(gain(100.0) < 0.05);
        assert!(gain(6000.0) < 0.01);
    }
}
