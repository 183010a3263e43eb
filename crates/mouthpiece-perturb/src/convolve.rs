//! Linear convolution by FFT, for room impulse responses and band-pass filters.

use realfft::RealFftPlanner;

/// `x * h`, truncated to `x.len()` samples (the output keeps the input's timeline: sample n of
/// the result is the response at the time of input sample n).
pub(crate) fn convolve(x: &[f32], h: &[f32]) -> Vec<f32> {
    if x.is_empty() || h.is_empty() {
        return vec![0.0; x.len()];
    }
    let n = (x.len() + h.len() - 1).next_power_of_two();
    let mut planner = RealFftPlanner::<f64>::new();
    let forward = planner.plan_fft_forward(n);
    let inverse = planner.plan_fft_inverse(n);
    let spectrum = |v: &[f32]| {
        let mut buf = forward.make_input_vec();
        for (b, &s) in buf.iter_mut().zip(v) {
            *b = f64::from(s);
        }
        let mut out = forward.make_output_vec();
        forward
            .process(&mut buf, &mut out)
            .expect("buffer lengths come from the plan");
        out
    };
    let (sx, sh) = (spectrum(x), spectrum(h));
    let mut product: Vec<_> = sx.iter().zip(&sh).map(|(a, b)| a * b).collect();
    let mut y = inverse.make_output_vec();
    inverse
        .process(&mut product, &mut y)
        .expect("buffer lengths come from the plan");
    y.iter()
        .take(x.len())
        .map(|&v| (v / n as f64) as f32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_direct_convolution() {
        let x: Vec<f32> = (0..50).map(|i| ((i * 7) % 11) as f32 - 5.0).collect();
        let h = [0.5f32, -0.25, 0.125, 1.0];
        let y = convolve(&x, &h);
        for n in 0..x.len() {
            let direct: f32 = (0..h.len())
                .filter(|&k| k <= n)
                .map(|k| h[k] * x[n - k])
                .sum();
            assert!((y[n] - direct).abs() < 1e-4, "{n}");
        }
    }
}
