//! The acoustic side as the aligner sees it: phone probabilities per model step.

use mouthpiece_core::phones::PHONE_CLASSES;

/// The smallest probability a step gives any phone.
const FLOOR: f32 = 1e-5;

/// Posteriors the aligner cannot use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PosteriorError {
    /// Not one column per phone class.
    #[error("the phone model gives {got} classes per step; transcript mode needs {expected} (silence + CMUdict's 39 phones)")]
    Classes {
        /// Classes per step given.
        got: usize,
        /// [`PHONE_CLASSES`]'s length.
        expected: usize,
    },
    /// The probabilities are not whole rows.
    #[error("{len} probabilities are not whole rows of {classes}")]
    Ragged {
        /// Values given.
        len: usize,
        /// Classes per row.
        classes: usize,
    },
    /// A step that is not positive and finite.
    #[error("step of {0} ms is not a positive duration")]
    Step(f64),
    /// A probability that is negative, infinite or NaN.
    #[error("step {0} has a probability that is not a finite number ≥ 0")]
    Value(usize),
}

/// Per-step phone probabilities, row `t` for `[t·step, (t+1)·step)` s, the model's temporal
/// shift already undone (what `mouthpiece_core::posteriors` computes).
#[derive(Debug, Clone, Copy)]
pub struct PhonePosteriors<'a> {
    probs: &'a [f32],
    step_s: f64,
}

impl<'a> PhonePosteriors<'a> {
    /// Checks the shape and values: `classes` must be [`PHONE_CLASSES`]'s 40.
    pub fn new(classes: usize, step_ms: f64, probs: &'a [f32]) -> Result<Self, PosteriorError> {
        if classes != PHONE_CLASSES.len() {
            return Err(PosteriorError::Classes {
                got: classes,
                expected: PHONE_CLASSES.len(),
            });
        }
        if probs.len() % classes != 0 {
            return Err(PosteriorError::Ragged {
                len: probs.len(),
                classes,
            });
        }
        if !(step_ms.is_finite() && step_ms > 0.0) {
            return Err(PosteriorError::Step(step_ms));
        }
        if let Some(i) = probs.iter().position(|p| !(p.is_finite() && *p >= 0.0)) {
            return Err(PosteriorError::Value(i / classes));
        }
        Ok(PhonePosteriors {
            probs,
            step_s: step_ms / 1000.0,
        })
    }

    /// Steps.
    pub fn steps(&self) -> usize {
        self.probs.len() / PHONE_CLASSES.len()
    }

    /// Seconds per step.
    pub fn step_s(&self) -> f64 {
        self.step_s
    }

    /// Natural-log probabilities, floored so that one odd step cannot veto a path (what the
    /// credibility check compares paths by).
    pub(crate) fn log_probs(&self) -> Vec<f32> {
        self.probs.iter().map(|p| p.max(FLOOR).ln()).collect()
    }

    /// Per step, the natural log of each phone's probability divided by its prior raised to
    /// `prior_scale`, floored likewise: what the script's path is searched by.
    ///
    /// A network's posterior p(phone | audio) favours the phones that were common in training
    /// (silence above all); the aligner wants how well each phone explains the audio, which is
    /// p(phone | audio) / p(phone) up to a constant per step (the "scaled likelihoods" of hybrid
    /// network/HMM recognisers, Bourlard & Morgan 1994). The prior is the file's own mean
    /// posterior, so no statistics of the training data are needed. On the dev set (train-split
    /// phone model, docs/transcript.md) this moved phone boundaries closer to the reference: 1.7
    /// points of 12-set frames.
    pub(crate) fn scaled_log_probs(&self, prior_scale: f32) -> Vec<f32> {
        let n = PHONE_CLASSES.len();
        let mut prior = vec![0.0f64; n];
        for row in self.probs.chunks_exact(n) {
            for (sum, &p) in prior.iter_mut().zip(row) {
                *sum += f64::from(p);
            }
        }
        let steps = self.steps().max(1) as f64;
        let log_prior: Vec<f32> = prior
            .iter()
            .map(|sum| ((sum / steps) as f32).max(FLOOR).ln())
            .collect();
        let mut scaled: Vec<f32> = self
            .probs
            .chunks_exact(n)
            .flat_map(|row| {
                row.iter()
                    .zip(&log_prior)
                    .map(|(&p, lp)| p.max(FLOOR).ln() - prior_scale * lp)
            })
            .collect();
        // Renormalised per step: a log-probability row again.
        for row in scaled.chunks_exact_mut(n) {
            let norm = row.iter().map(|x| x.exp()).sum::<f32>().ln();
            row.iter_mut().for_each(|x| *x -= norm);
        }
        scaled
    }
}
