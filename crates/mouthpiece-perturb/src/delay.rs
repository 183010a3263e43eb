//! A capture's start delay: live audio reaches the engine delayed by an arbitrary time relative
//! to the frame grid its labels were made on (where in a 10 ms step, where in a frame a capture
//! started), plus the sub-sample delay of a sound server's resampler (PulseAudio's default,
//! `speex-float-1`, about 0.4 samples at 16 kHz through a 48 kHz sink). `docs/live.md`
//! ("Through a sound server") measures what such delays cost a model trained on grid-aligned
//! files; training on recordings delayed by [`delay`] with a random `samples` in [0, one frame)
//! (the labels left as they are) would teach it to ignore the phase.

/// Half-length of the interpolation kernel in samples: a 0.5-sample delay of a 4 kHz tone at
/// 16 kHz comes out within 1e-3 of the exact one.
const HALF_TAPS: i64 = 32;

/// `x` delayed by `samples` (≥ 0, fractional allowed), the same length: the first samples are
/// silence, the last ones fall off the end. The whole part is a shift; the fraction a
/// Hann-windowed sinc interpolation.
pub fn delay(x: &[f32], samples: f64) -> Vec<f32> {
    assert!(samples >= 0.0 && samples.is_finite(), "delay {samples}");
    let whole = samples.floor() as i64;
    let frac = samples - samples.floor();
    let kernel: Vec<f64> = (-HALF_TAPS..=HALF_TAPS)
        .map(|k| {
            let t = k as f64 - frac;
            let sinc = match t == 0.0 {
                true => 1.0,
                false => (std::f64::consts::PI * t).sin() / (std::f64::consts::PI * t),
            };
            let hann = 0.5 + 0.5 * (std::f64::consts::PI * t / (HALF_TAPS + 1) as f64).cos();
            sinc * hann
        })
        .collect();
    (0..x.len() as i64)
        .map(|n| {
            let centre = n - whole;
            let acc: f64 = kernel
                .iter()
                .zip(-HALF_TAPS..)
                .filter_map(|(c, k)| {
                    let i = centre - k;
                    (0..x.len() as i64)
                        .contains(&i)
                        .then(|| c * x[i as usize] as f64)
                })
                .sum();
            acc as f32
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(freq: f64, delay: f64, len: usize) -> Vec<f32> {
        (0..len)
            .map(|n| {
                (2.0 * std::f64::consts::PI * freq * (n as f64 - delay) / 16_000.0).sin() as f32
            })
            .collect()
    }

    #[test]
    fn a_whole_delay_shifts_exactly() {
        let x: Vec<f32> = (0..100).map(|n| (n as f32 * 0.37).sin()).collect();
        let y = delay(&x, 7.0);
        assert!(y[..7].iter().all(|&v| v.abs() < 1e-6));
        for n in 7..100 {
            assert!((y[n] - x[n - 7]).abs() < 1e-6, "{n}");
        }
        assert_eq!(delay(&x, 0.0).len(), 100);
    }

    #[test]
    fn a_fractional_delay_moves_a_tone_by_that_much() {
        for (freq, d) in [(440.0, 0.5), (4000.0, 0.5), (1000.0, 0.42), (250.0, 83.25)] {
            let x = tone(freq, 0.0, 2000);
            let want = tone(freq, d, 2000);
            let got = delay(&x, d);
            // Away from the edges, where the kernel sees the whole signal.
            let worst = (200..1800)
                .map(|n| (got[n] - want[n]).abs())
                .fold(0.0f32, f32::max);
            assert!(worst < 1e-3, "{freq} Hz by {d}: off by {worst}");
        }
    }
}
