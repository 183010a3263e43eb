//! A synthetic room: the direct sound followed by an exponentially decaying diffuse tail.
//!
//! The tail is Gaussian noise under the envelope exp(−6.91·t / RT60) (60 dB of decay in RT60
//! seconds), starting 2.5 ms after the direct sound, as Polack's statistical model of a room's
//! late reverberation. It lacks early reflections and frequency-dependent decay, which matters
//! little for 25 ms MFCC frames: what the features see is the smearing of energy over time.

use crate::convolve::convolve;
use crate::rng::Rng;
use crate::SAMPLE_RATE;

/// Gap between the direct sound and the tail.
const PRE_DELAY_S: f32 = 0.0025;

/// `x` in a room with reverberation time `rt60_s` (0.2 s: a furnished study; 0.6 s: a living
/// room; 1 s and more: a hall), its active level kept.
pub fn reverberate(x: &[f32], rt60_s: f32, rng: &mut Rng) -> Vec<f32> {
    let h = impulse_response(rt60_s, rng);
    let mut y = convolve(x, &h);
    let (before, after) = (
        crate::level::active_power(x),
        crate::level::active_power(&y),
    );
    if after > 0.0 {
        let gain = (before / after).sqrt() as f32;
        y.iter_mut().for_each(|v| *v *= gain);
    }
    y
}

/// The impulse response: 1 at t = 0, then the decaying tail, `1.2 · RT60` long; the tail's
/// energy equals the direct sound's (a direct-to-reverberant ratio of 0 dB, a talker a couple of
/// metres from the microphone).
pub fn impulse_response(rt60_s: f32, rng: &mut Rng) -> Vec<f32> {
    let sr = SAMPLE_RATE as f32;
    let len = ((1.2 * rt60_s * sr) as usize).max(2);
    let start = ((PRE_DELAY_S * sr) as usize).min(len - 1);
    let mut h = vec![0.0f32; len];
    h[0] = 1.0;
    for (n, v) in h.iter_mut().enumerate().skip(start) {
        *v = rng.gaussian() * (-6.91 * n as f32 / sr / rt60_s).exp();
    }
    let tail: f32 = h[start..].iter().map(|v| v * v).sum();
    if tail > 0.0 {
        let g = tail.sqrt().recip();
        h[start..].iter_mut().for_each(|v| *v *= g);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tail_decays_by_60_db_in_rt60() {
        let h = impulse_response(0.5, &mut Rng::new(1));
        let energy = |from: f32, to: f32| -> f32 {
            let (a, b) = ((from * 16_000.0) as usize, (to * 16_000.0) as usize);
            h[a..b].iter().map(|v| v * v).sum::<f32>()
        };
        let drop_db = 10.0 * (energy(0.01, 0.06) / energy(0.51, 0.56)).log10();
        assert!((drop_db - 60.0).abs() < 4.0, "{drop_db}");
        assert_eq!(h[0], 1.0);
    }

    #[test]
    fn reverberation_smears_energy_into_pauses_and_keeps_the_level() {
        let mut x = vec![0.0f32; 16_000];
        for (n, v) in x.iter_mut().enumerate().take(4000) {
            *v = (n as f32 * 0.3).sin() * 0.5;
        }
        let y = reverberate(&x, 0.6, &mut Rng::new(2));
        let tail = crate::level::mean_power(&y[4800..6400]);
        assert!(tail > 1e-4, "{tail}");
        let (a, b) = (
            crate::level::active_power(&x),
            crate::level::active_power(&y),
        );
        assert!((a / b - 1.0).abs() < 1e-3);
    }
}
