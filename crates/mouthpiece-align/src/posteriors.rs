//! The acoustic side as the aligner sees it: phone probabilities per model step.

use mouthpiece_core::phones::PHONE_CLASSES;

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

    /// Natural-log probabilities, floored so that one odd step cannot veto a path.
    pub(crate) fn log_probs(&self) -> Vec<f32> {
        const FLOOR: f32 = 1e-5;
        self.probs.iter().map(|p| p.max(FLOOR).ln()).collect()
    }
}
