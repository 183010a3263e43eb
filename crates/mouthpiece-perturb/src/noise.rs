//! Additive noise: white (a hissing preamp, fans) and babble (other people talking).

use crate::rng::Rng;

/// Talkers superimposed in babble: few enough that it still sounds like speech, the hardest
/// case for a lip-sync model (six, as in common noisy-speech benchmarks).
pub const BABBLE_TALKERS: usize = 6;

/// `len` samples of Gaussian white noise, unit variance.
pub fn white(len: usize, rng: &mut Rng) -> Vec<f32> {
    (0..len).map(|_| rng.gaussian()).collect()
}

/// Speech recordings that babble is made of.
#[derive(Debug, Clone, Default)]
pub struct BabblePool {
    signals: Vec<Vec<f32>>,
}

impl BabblePool {
    /// A pool of recordings (16 kHz mono), numbered in order; empty and silent ones are never
    /// mixed into babble.
    pub fn new(signals: Vec<Vec<f32>>) -> Self {
        BabblePool { signals }
    }

    /// Number of recordings.
    pub fn len(&self) -> usize {
        self.signals.len()
    }

    /// Whether the pool has no recording.
    pub fn is_empty(&self) -> bool {
        self.signals.is_empty()
    }

    /// Recording `i`.
    pub fn signal(&self, i: usize) -> Option<&[f32]> {
        self.signals.get(i).map(Vec::as_slice)
    }

    /// `len` samples of babble: [`BABBLE_TALKERS`] recordings (never `exclude`, the one the babble
    /// is added to) at equal active level, each from a random offset and looped. `None` when the
    /// pool has no other recording.
    pub fn babble(&self, len: usize, exclude: Option<usize>, rng: &mut Rng) -> Option<Vec<f32>> {
        let others: Vec<usize> = (0..self.signals.len())
            .filter(|&i| Some(i) != exclude && crate::level::mean_power(&self.signals[i]) > 0.0)
            .collect();
        if others.is_empty() {
            return None;
        }
        let mut out = vec![0.0f32; len];
        for _ in 0..BABBLE_TALKERS {
            let s = &self.signals[others[rng.below(others.len())]];
            let gain = crate::level::active_power(s).sqrt().recip() as f32;
            let offset = rng.below(s.len());
            for (n, o) in out.iter_mut().enumerate() {
                *o += gain * s[(offset + n) % s.len()];
            }
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_noise_has_unit_variance() {
        let n = white(100_000, &mut Rng::new(4));
        let p = crate::level::mean_power(&n);
        assert!((p - 1.0).abs() < 0.02, "{p}");
    }

    #[test]
    fn babble_never_uses_the_excluded_recording() {
        let pool = BabblePool::new(vec![vec![1.0; 100], vec![-1.0; 100], vec![0.0; 100]]);
        assert_eq!(pool.len(), 3);
        let b = pool.babble(50, Some(0), &mut Rng::new(1)).unwrap();
        // Only the −1 recording is left: six copies of it.
        assert!(b.iter().all(|&v| (v + BABBLE_TALKERS as f32).abs() < 1e-5));
        let single = BabblePool::new(vec![vec![1.0; 10]]);
        assert!(single.babble(5, Some(0), &mut Rng::new(1)).is_none());
    }
}
