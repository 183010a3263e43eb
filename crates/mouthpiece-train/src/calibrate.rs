//! Prior matching: offsets added to the output biases after training so that, on the
//! validation recordings, the engine's decision picks each viseme about as often as the
//! references show it.
//!
//! Why: a network trained on few voices puts too little mass on the rarer, one-viseme classes
//! on voices it has not heard — above all closed lips (M, for B, M and P), which the
//! class-first [decision](mouthpiece_core::decision) then loses to the summed teeth or open
//! classes. Raising a logit by b multiplies that viseme's probability by eᵇ before the
//! softmax's normalisation, so the offsets are a per-viseme prior correction that the model
//! file carries in its output bias: nothing changes in the engine.

use crate::error::Result;
use mouthpiece_core::decision::decide;
use mouthpiece_core::model::lstm::softmax;
use mouthpiece_core::NUM_VISEMES;

use crate::batch::segments;
use crate::network::Network;
use crate::trainer::for_each_eval_batch;
use crate::Dataset;

/// Rounds of the fixed-point iteration; it settles in well under this many.
const ROUNDS: usize = 40;
/// Each round moves an offset by this share of its log frequency ratio.
const RATE: f32 = 0.5;
/// Offsets stay within ±this (a factor of about 20 on a probability).
const LIMIT: f32 = 3.0;

/// The per-viseme offsets for `net` (a 12-viseme network) on `data` (normalised) at temporal
/// shift `shift`, and how often each viseme is decided before and after, against the
/// references' frequencies.
pub fn match_priors(net: &Network, data: &Dataset, shift: usize) -> Result<PriorMatch> {
    let (logits, targets) = validation_logits(net, data, shift)?;
    let mut reference = [0usize; NUM_VISEMES];
    targets.iter().for_each(|&t| reference[t] += 1);
    let before = decided_counts(&logits, &[0.0; NUM_VISEMES]);
    let offsets = fit_offsets(&logits, &reference);
    let after = decided_counts(&logits, &offsets);
    Ok(PriorMatch {
        offsets,
        reference,
        before,
        after,
    })
}

/// The offsets that make the decided counts on `logits` match `reference`.
fn fit_offsets(
    logits: &[[f32; NUM_VISEMES]],
    reference: &[usize; NUM_VISEMES],
) -> [f32; NUM_VISEMES] {
    let mut offsets = [0.0f32; NUM_VISEMES];
    for _ in 0..ROUNDS {
        let counts = decided_counts(logits, &offsets);
        for v in 0..NUM_VISEMES {
            // +1 keeps a viseme absent from either side finite.
            let ratio = (reference[v] as f32 + 1.0) / (counts[v] as f32 + 1.0);
            offsets[v] = (offsets[v] + RATE * ratio.ln()).clamp(-LIMIT, LIMIT);
        }
    }
    offsets
}

/// What [`match_priors`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct PriorMatch {
    /// Added to each viseme's output bias.
    pub offsets: [f32; NUM_VISEMES],
    /// Validation steps of each viseme in the references.
    pub reference: [usize; NUM_VISEMES],
    /// Steps the engine's decision gives each viseme without the offsets.
    pub before: [usize; NUM_VISEMES],
    /// The same with them.
    pub after: [usize; NUM_VISEMES],
}

/// The logits and target of every scored validation step.
fn validation_logits(
    net: &Network,
    data: &Dataset,
    shift: usize,
) -> Result<(Vec<[f32; NUM_VISEMES]>, Vec<usize>)> {
    let (mut logits, mut targets) = (Vec::new(), Vec::new());
    for_each_eval_batch(net, data, &segments(data, None), shift, |batch, out| {
        let values = out.flatten_all()?.to_vec1::<f32>()?;
        for (row, &t) in values.chunks_exact(NUM_VISEMES).zip(&batch.targets) {
            if let Ok(t) = usize::try_from(t) {
                logits.push(row.try_into().expect("rows have 12 values"));
                targets.push(t);
            }
        }
        Ok(())
    })?;
    Ok((logits, targets))
}

/// How often the decision picks each viseme with `offsets` added to the logits.
fn decided_counts(
    logits: &[[f32; NUM_VISEMES]],
    offsets: &[f32; NUM_VISEMES],
) -> [usize; NUM_VISEMES] {
    let mut counts = [0usize; NUM_VISEMES];
    let (mut shifted, mut probs) = ([0.0f32; NUM_VISEMES], [0.0f32; NUM_VISEMES]);
    for row in logits {
        for ((s, l), o) in shifted.iter_mut().zip(row).zip(offsets) {
            *s = l + o;
        }
        softmax(&shifted, &mut probs);
        counts[decide(&probs).index()] += 1;
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_under_decided_viseme_is_raised_until_it_is_decided_as_often_as_it_occurs() {
        // Viseme 6 (M) is the target of every third step but always a little less likely than
        // viseme 0 (rest) in the logits; without offsets it is never decided.
        let logits: Vec<[f32; NUM_VISEMES]> = (0..300)
            .map(|i| {
                let mut row = [-5.0f32; NUM_VISEMES];
                row[0] = 1.0;
                row[6] = if i % 3 == 0 { 0.8 } else { -1.0 };
                row
            })
            .collect();
        assert_eq!(decided_counts(&logits, &[0.0; NUM_VISEMES])[6], 0);
        let mut reference = [0usize; NUM_VISEMES];
        (reference[0], reference[6]) = (200, 100);
        let offsets = fit_offsets(&logits, &reference);
        assert_eq!(decided_counts(&logits, &offsets)[6], 100, "{offsets:?}");
        assert!(offsets[6] > offsets[0], "{offsets:?}");
    }
}
