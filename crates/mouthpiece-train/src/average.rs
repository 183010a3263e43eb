//! An exponential moving average of the weights over the Adam updates (Polyak averaging): with
//! a constant step size the weights keep jittering around a good region; their average sits
//! nearer its middle, so validation (and the exported model) use it when the recipe asks.
//!
//! The average starts at zero and is debiased by 1 − decayᵗ (as Adam's moments), so it does not
//! lean towards the initial weights, and it depends only on the updates taken: a resumed run
//! averages exactly what an uninterrupted one would.

/// The running average of every parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightAverage {
    /// Weight of the old average at each update (e.g. 0.99: about the last 100 updates).
    pub decay: f64,
    /// The undebiased averages, one vector per parameter (in `Network::parameters` order).
    pub sums: Vec<Vec<f32>>,
}

impl WeightAverage {
    /// An empty average of parameters of these sizes.
    pub fn new(decay: f64, sizes: &[usize]) -> Self {
        WeightAverage {
            decay,
            sums: sizes.iter().map(|&n| vec![0.0; n]).collect(),
        }
    }

    /// Takes in the weights after an update.
    pub fn update(&mut self, values: &[Vec<f32>]) {
        let (keep, take) = (self.decay as f32, (1.0 - self.decay) as f32);
        for (sum, value) in self.sums.iter_mut().zip(values) {
            for (s, &v) in sum.iter_mut().zip(value) {
                *s = keep * *s + take * v;
            }
        }
    }

    /// The average after `updates` updates (at least one).
    pub fn weights(&self, updates: u64) -> Vec<Vec<f32>> {
        let exponent = i32::try_from(updates).unwrap_or(i32::MAX);
        let scale = (1.0 / (1.0 - self.decay.powi(exponent))) as f32;
        self.sums
            .iter()
            .map(|sum| sum.iter().map(|s| s * scale).collect())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_weights_average_to_themselves_from_the_first_update() {
        let mut avg = WeightAverage::new(0.99, &[2, 1]);
        let values = vec![vec![1.5, -2.0], vec![0.25]];
        avg.update(&values);
        let w = avg.weights(1);
        assert!((w[0][0] - 1.5).abs() < 1e-6 && (w[0][1] + 2.0).abs() < 1e-6);
        assert!((w[1][0] - 0.25).abs() < 1e-6);
        for _ in 0..500 {
            avg.update(&values);
        }
        assert!((avg.weights(501)[0][1] + 2.0).abs() < 1e-5);
    }

    #[test]
    fn the_average_weights_recent_updates_by_the_decay() {
        let mut avg = WeightAverage::new(0.5, &[1]);
        avg.update(&[vec![0.0]]);
        avg.update(&[vec![4.0]]);
        // (0.5 · (0.5 · 0) + 0.5 · 4) / (1 − 0.25) = 2 / 0.75
        assert!((avg.weights(2)[0][0] - 2.0 / 0.75).abs() < 1e-6);
        // Jitter around 1 averages close to 1.
        let mut avg = WeightAverage::new(0.9, &[1]);
        for i in 0..1000 {
            avg.update(&[vec![if i % 2 == 0 { 0.0 } else { 2.0 }]]);
        }
        assert!((avg.weights(1000)[0][0] - 1.0).abs() < 0.06);
    }
}
