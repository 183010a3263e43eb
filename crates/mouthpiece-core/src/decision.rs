//! From the model's class probabilities to one viseme per 10 ms step, before the filter.
//!
//! The decision is made in two levels: first the mouth class (rest, closed, teeth, open, round,
//! lip-teeth) with the highest total probability, then the most probable viseme of that class.
//! Visemes of one class are drawings of nearly the same mouth, so when the model hesitates
//! between D and S its combined belief in "teeth" should outvote a single more probable Ah:
//! a wrong viseme of the right class looks nearly right, a wrong class does not. On the VCC2016
//! dev speakers this scored +0.5 points on the 12-set and +0.7 on mouth classes over the plain
//! argmax with the augmented train-split model (README, "The built-in model").
//!
//! A model may carry a closed-lips bias ([`Decision`]): closed lips are a one-viseme class,
//! and a model that has heard few voices gives M too little mass on a new one, so the class
//! loses to the summed teeth or open classes even where the lips close — the error viewers
//! notice first. Raising M's probability by a fixed factor before the decision gives closures
//! back at little cost elsewhere (docs/robustness.md, "Closed lips in the decision").

use crate::viseme::{MouthClass, Viseme, NUM_VISEMES};

/// The viseme shown for one step: the best viseme of the most probable mouth class. Ties go to
/// the earlier class and viseme in [`MouthClass::ALL`] and [`Viseme::ALL`] order.
pub fn decide(probabilities: &[f32; NUM_VISEMES]) -> Viseme {
    let mut class_total = [0.0f32; MouthClass::ALL.len()];
    for (v, &p) in Viseme::ALL.iter().zip(probabilities) {
        class_total[v.mouth_class() as usize] += p;
    }
    let mut best_class = 0;
    for (c, &total) in class_total.iter().enumerate() {
        if total > class_total[best_class] {
            best_class = c;
        }
    }
    let mut best: Option<(Viseme, f32)> = None;
    for (&v, &p) in Viseme::ALL.iter().zip(probabilities) {
        if v.mouth_class() as usize == best_class && best.is_none_or(|(_, q)| p > q) {
            best = Some((v, p));
        }
    }
    best.map_or(Viseme::REST, |(v, _)| v)
}

/// The decision of one model: [`decide`] on its probabilities with closed lips' (M's) raised
/// by e^`closed_lips_bias` (the model's [`crate::ModelMetadata::closed_lips_bias`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    closed_lips_factor: f32,
}

impl Decision {
    /// The decision with M's log-probability raised by `closed_lips_bias` (0: [`decide`] itself).
    pub fn new(closed_lips_bias: f32) -> Self {
        Decision {
            closed_lips_factor: closed_lips_bias.exp(),
        }
    }

    /// The viseme shown for one step.
    pub fn decide(&self, probabilities: &[f32; NUM_VISEMES]) -> Viseme {
        let mut raised = *probabilities;
        raised[Viseme::M.index()] *= self.closed_lips_factor;
        decide(&raised)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Viseme::*;

    #[test]
    fn a_closed_lips_bias_gives_m_the_steps_it_nearly_won() {
        // Teeth (D + S) hold 0.45, closed lips 0.3: e^1 × 0.3 = 0.82 wins.
        let p = probs(&[(D, 0.25), (S, 0.2), (M, 0.3), (Ah, 0.25)]);
        assert_eq!(Decision::new(0.0).decide(&p), D);
        assert_eq!(decide(&p), D);
        assert_eq!(Decision::new(1.0).decide(&p), M);
        // A confident other class is kept.
        let p = probs(&[(Ah, 0.85), (M, 0.05), (Neutral, 0.1)]);
        assert_eq!(Decision::new(1.0).decide(&p), Ah);
        // A negative bias takes closures away.
        assert_eq!(Decision::new(-2.0).decide(&probs(&[(M, 0.5), (D, 0.3)])), D);
    }

    fn probs(pairs: &[(Viseme, f32)]) -> [f32; NUM_VISEMES] {
        let mut p = [0.0; NUM_VISEMES];
        for &(v, q) in pairs {
            p[v.index()] = q;
        }
        p
    }

    #[test]
    fn a_class_outvotes_a_single_likelier_viseme() {
        // Ah (open) is the argmax, but D + S (teeth) hold more.
        let p = probs(&[(Ah, 0.40), (D, 0.25), (S, 0.30), (Oh, 0.05)]);
        assert_eq!(decide(&p), S);
    }

    #[test]
    fn a_clear_winner_is_kept() {
        let p = probs(&[(Ah, 0.7), (D, 0.1), (S, 0.1), (M, 0.1)]);
        assert_eq!(decide(&p), Ah);
        assert_eq!(decide(&probs(&[(M, 0.9), (Neutral, 0.1)])), M);
    }

    #[test]
    fn every_viseme_can_be_decided() {
        for v in Viseme::ALL {
            assert_eq!(decide(&probs(&[(v, 1.0)])), v);
        }
        // All zero (never from a softmax): rest, by the tie rule.
        assert_eq!(decide(&[0.0; NUM_VISEMES]), Neutral);
    }

    #[test]
    fn classes_are_indexed_in_their_order() {
        for (i, c) in MouthClass::ALL.iter().enumerate() {
            assert_eq!(*c as usize, i);
        }
    }
}
