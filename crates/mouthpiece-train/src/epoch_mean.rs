//! The mean of the last epochs' weights (stochastic weight averaging over epochs): the judged
//! weights of successive epochs sit at different points of the same basin, and their mean
//! usually sits nearer its middle than any one of them — for a two-layer network the epochs'
//! scores on unheard voices swing by a point or more while their mean scores above nearly all
//! of them (docs/robustness.md, "Two stacked layers").
//!
//! The window holds the weights themselves, not a running sum, because a sum cannot forget its
//! oldest epoch; a checkpoint stores them, so a resumed run averages what an uninterrupted one
//! would.

use std::collections::VecDeque;

/// The judged weights of at most `capacity` recent epochs, oldest first.
#[derive(Debug, Clone, PartialEq)]
pub struct RecentEpochs {
    /// How many epochs the mean is taken over.
    pub capacity: usize,
    /// (1-based epoch, its parameter values in `Network::parameters` order), oldest first.
    pub epochs: VecDeque<(usize, Vec<Vec<f32>>)>,
}

impl RecentEpochs {
    /// An empty window over `capacity` (at least 1) epochs.
    pub fn new(capacity: usize) -> Self {
        RecentEpochs {
            capacity: capacity.max(1),
            epochs: VecDeque::new(),
        }
    }

    /// Takes in epoch `epoch`'s values, forgetting the oldest beyond the capacity.
    pub fn push(&mut self, epoch: usize, values: Vec<Vec<f32>>) {
        if self.epochs.len() == self.capacity {
            self.epochs.pop_front();
        }
        self.epochs.push_back((epoch, values));
    }

    /// The first and last epoch in the window (`None` when empty).
    pub fn span(&self) -> Option<(usize, usize)> {
        Some((self.epochs.front()?.0, self.epochs.back()?.0))
    }

    /// The element-wise mean of the window's values (`None` when empty): summed in f64 in epoch
    /// order and rounded once, so it does not depend on how many epochs came before.
    pub fn mean(&self) -> Option<Vec<Vec<f32>>> {
        let (_, first) = self.epochs.front()?;
        let count = self.epochs.len() as f64;
        let mean = (0..first.len())
            .map(|p| {
                let mut sums = vec![0.0f64; first[p].len()];
                for (_, values) in &self.epochs {
                    for (sum, &v) in sums.iter_mut().zip(&values[p]) {
                        *sum += f64::from(v);
                    }
                }
                sums.iter().map(|&s| (s / count) as f32).collect()
            })
            .collect();
        Some(mean)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mean_is_over_the_last_epochs_only() {
        let mut recent = RecentEpochs::new(2);
        assert_eq!((recent.mean(), recent.span()), (None, None));
        for (epoch, x) in [(1, 100.0), (2, 1.0), (3, 2.0)] {
            recent.push(epoch, vec![vec![x, -x], vec![10.0 * x]]);
        }
        assert_eq!(recent.span(), Some((2, 3)));
        assert_eq!(recent.mean().unwrap(), vec![vec![1.5, -1.5], vec![15.0]]);
    }

    #[test]
    fn the_mean_is_rounded_once() {
        // In f32, 1 + 2⁻²⁴ + 2⁻²⁴ − 1 sums to 0 one by one; in f64 it is 2⁻²³.
        let tiny = f32::EPSILON / 2.0;
        let mut recent = RecentEpochs::new(4);
        for (epoch, x) in [(1, 1.0), (2, tiny), (3, tiny), (4, -1.0)] {
            recent.push(epoch, vec![vec![x]]);
        }
        assert_eq!(recent.mean().unwrap(), vec![vec![tiny / 2.0]]);
    }
}
