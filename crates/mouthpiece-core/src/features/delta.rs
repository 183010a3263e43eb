//! HTK regression deltas over a sliding window of base vectors.

/// Holds the last 2N + 1 base vectors and turns base frame t + N into feature frame t.
#[derive(Clone, Debug)]
pub(crate) struct DeltaWindow {
    width: usize,
    base_dim: usize,
    /// 2N + 1 base vectors; base frame n lives in slot n mod (2N + 1).
    ring: Vec<f64>,
    /// Base frames pushed so far.
    count: u64,
    denominator: f64,
    /// Emit frame t as soon as base frame t is in, with the slope of the last 2N + 1 frames.
    past_only: bool,
}

impl DeltaWindow {
    pub(crate) fn new(width: usize, base_dim: usize, past_only: bool) -> Self {
        let denominator = 2.0 * (1..=width).map(|k| (k * k) as f64).sum::<f64>();
        Self {
            width,
            base_dim,
            ring: vec![0.0; (2 * width + 1) * base_dim],
            count: 0,
            denominator,
            past_only,
        }
    }

    pub(crate) fn reset(&mut self) {
        self.count = 0;
    }

    fn slot(&self, n: u64) -> &[f64] {
        let i = (n % (2 * self.width as u64 + 1)) as usize;
        &self.ring[i * self.base_dim..(i + 1) * self.base_dim]
    }

    /// Adds the next base frame; once frame t + N is in, writes [b_t, d_t] (as `f32`) to `out`
    /// and returns t. d_t = Σ_k k·(b_(t+k) − b_(t−k)) / (2·Σ_k k²), k = 1..=N, where b_(t−k) for
    /// t − k < 0 is b_0 (the stream has no earlier frames to replicate). Past-only: frame t is
    /// written when base frame t is in, [b_t, d_(t−N)] with the same edge rule.
    pub(crate) fn push(&mut self, base: &[f64], out: &mut [f32]) -> Option<u64> {
        let n = self.count;
        let i = (n % (2 * self.width as u64 + 1)) as usize;
        self.ring[i * self.base_dim..(i + 1) * self.base_dim].copy_from_slice(base);
        self.count += 1;
        let (t, centre) = match self.past_only {
            true => (n, n as i64 - self.width as i64),
            false => {
                let t = n.checked_sub(self.width as u64)?;
                (t, t as i64)
            }
        };
        let (head, deltas) = out.split_at_mut(self.base_dim);
        for (o, &b) in head.iter_mut().zip(self.slot(t)) {
            *o = b as f32;
        }
        // Frames before the stream's start are b_0.
        let at = |j: i64| j.max(0) as u64;
        for (d, o) in deltas.iter_mut().enumerate() {
            let num: f64 = (1..=self.width as i64)
                .map(|k| k as f64 * (self.slot(at(centre + k))[d] - self.slot(at(centre - k))[d]))
                .sum();
            *o = (num / self.denominator) as f32;
        }
        Some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(width: usize, bases: &[[f64; 2]]) -> Vec<(u64, Vec<f32>)> {
        let mut w = DeltaWindow::new(width, 2, false);
        let mut out = vec![0.0; 4];
        bases
            .iter()
            .filter_map(|b| w.push(b, &mut out).map(|t| (t, out.clone())))
            .collect()
    }

    #[test]
    fn delta_of_a_ramp_is_its_slope() {
        let bases: Vec<[f64; 2]> = (0..10)
            .map(|t| [3.0 * t as f64, -0.5 * t as f64 + 1.0])
            .collect();
        let frames = run(2, &bases);
        assert_eq!(frames.len(), 8);
        for (t, f) in &frames[2..] {
            assert_eq!(f[0], bases[*t as usize][0] as f32);
            assert!((f[2] - 3.0).abs() < 1e-6 && (f[3] + 0.5).abs() < 1e-6);
        }
    }

    #[test]
    fn first_frames_replicate_frame_zero() {
        let bases: Vec<[f64; 2]> = (0..6).map(|t| [t as f64, 0.0]).collect();
        let frames = run(2, &bases);
        assert_eq!(frames[0].0, 0);
        // t = 0: (1·(1 − 0) + 2·(2 − 0)) / 10
        assert!((frames[0].1[2] - 0.5).abs() < 1e-7);
        // t = 1: (1·(2 − 0) + 2·(3 − 0)) / 10
        assert!((frames[1].1[2] - 0.8).abs() < 1e-7);
    }

    #[test]
    fn past_only_deltas_are_the_centred_ones_delayed() {
        let bases: Vec<[f64; 2]> = (0..12)
            .map(|t| [(t * t) as f64, (t as f64 * 0.7).sin()])
            .collect();
        let centred = run(2, &bases);
        let mut w = DeltaWindow::new(2, 2, true);
        let mut out = vec![0.0; 4];
        let past: Vec<(u64, Vec<f32>)> = bases
            .iter()
            .filter_map(|b| w.push(b, &mut out).map(|t| (t, out.clone())))
            .collect();
        // One frame per base frame, no waiting.
        assert_eq!(past.len(), bases.len());
        for (t, f) in &past {
            assert_eq!(
                f[..2],
                [bases[*t as usize][0] as f32, bases[*t as usize][1] as f32]
            );
            if *t >= 2 {
                // The slope around t − 2, exactly as the centred window gives it for t − 2.
                assert_eq!(f[2..], centred[*t as usize - 2].1[2..]);
            }
        }
    }
}
