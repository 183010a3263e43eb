//! Batching: utterances (or fixed-length pieces of them) into padded, time-major tensors with
//! the temporal shift applied to the targets.
//!
//! A [`Segment`] covers targets `first .. first + len` of one utterance. Its network input is the
//! `len + d` feature frames starting at `first`, and network step i (i ≥ d) is scored against
//! target `first + i − d`: the paper's "for the current audio feature vector x_t, we predict the
//! viseme ... at x_{t−d}". The d extra frames past the audio are the silence tail
//! (see [`crate::dataset`]).

use candle_core::{Device, Result, Tensor};

use crate::dataset::{Dataset, TAIL_FRAMES};
use crate::rng::Rng;
use mouthpiece_core::viseme::Viseme;

/// Targets `first .. first + len` of utterance `utt`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Segment {
    /// Index of the utterance in its dataset.
    pub utt: usize,
    /// First target step.
    pub first: usize,
    /// Number of target steps.
    pub len: usize,
}

/// The segments of `data`: whole utterances, or consecutive pieces of at most `chunk` targets.
pub fn segments(data: &Dataset, chunk: Option<usize>) -> Vec<Segment> {
    let mut out = Vec::new();
    for (utt, u) in data.utterances.iter().enumerate() {
        let piece = chunk.unwrap_or(u.steps()).max(1);
        let mut first = 0;
        while first < u.steps() {
            let len = piece.min(u.steps() - first);
            out.push(Segment { utt, first, len });
            first += len;
        }
    }
    out
}

/// An epoch's batches (indices into `segments`): shuffled, then sorted by length within pools
/// of eight batches so that little padding is needed, then the batches shuffled.
pub fn plan_epoch(segments: &[Segment], batch_size: usize, rng: &mut Rng) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..segments.len()).collect();
    rng.shuffle(&mut order);
    let mut batches = Vec::new();
    for pool in order.chunks_mut(batch_size * 8) {
        // Stable sort on a shuffled pool: ties stay in random order.
        pool.sort_by_key(|&i| std::cmp::Reverse(segments[i].len));
        batches.extend(pool.chunks(batch_size).map(<[usize]>::to_vec));
    }
    rng.shuffle(&mut batches);
    batches
}

/// Deterministic batches for evaluation: by decreasing length, `batch_size` at a time.
pub fn plan_eval(segments: &[Segment], batch_size: usize) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..segments.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(segments[i].len));
    order.chunks(batch_size).map(<[usize]>::to_vec).collect()
}

/// One padded batch.
#[derive(Debug, Clone)]
pub struct Batch {
    /// `[T, B, F + 1]`, time-major; the last column is the constant 1 for the bias.
    pub inputs: Tensor,
    /// `[T·B, C]`: 1/n at the target class of each of the n scored rows.
    pub loss_weights: Tensor,
    /// Target class of row t·B + b, or −1 where nothing is scored (the first d steps, padding).
    pub targets: Vec<i16>,
    /// Number of scored rows.
    pub scored: usize,
    /// Network steps T (the longest segment plus d).
    pub steps: usize,
    /// Sequences B.
    pub size: usize,
    /// Network steps of each sequence (its segment plus d); the rest of its column is padding.
    pub lengths: Vec<usize>,
    /// With auxiliary outputs, `[T·B, A]`: 1/n at the phone class of each of the n rows whose
    /// utterance has phones (the same shift), no smoothing.
    pub aux_weights: Option<Tensor>,
}

/// How each scored row's target distribution is made from its reference class.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetMix {
    /// ε: 1 − ε on the reference class, ε spread evenly over all classes.
    pub label_smoothing: f32,
    /// α: the row's target is (1 − α) × the above + α × its utterance's soft targets (the
    /// teachers' probabilities), where it has them; 1 for unlabelled utterances
    /// ([`crate::dataset::Utterance::taught_only`]), whose labels are the teachers' too.
    pub distill: f32,
    /// Each row whose reference is closed lips (M) weighs this much ([`Recipe::closed_lips_weight`]).
    ///
    /// [`Recipe::closed_lips_weight`]: crate::recipe::Recipe::closed_lips_weight
    pub closed_lips_weight: f32,
}

impl Default for TargetMix {
    /// One-hot targets, every row alike.
    fn default() -> Self {
        TargetMix {
            label_smoothing: 0.0,
            distill: 0.0,
            closed_lips_weight: 1.0,
        }
    }
}

/// Builds the batch of `members` (indices into `segs`) for temporal shift `shift`, each scored
/// row's loss weights made by `mix`. With `aux_classes` > 0 the utterances' phones are the
/// auxiliary targets.
pub fn build_batch(
    data: &Dataset,
    segs: &[Segment],
    members: &[usize],
    shift: usize,
    (classes, aux_classes): (usize, usize),
    mix: TargetMix,
) -> Result<Batch> {
    assert!(
        shift <= TAIL_FRAMES,
        "shift {shift} exceeds the {TAIL_FRAMES}-frame silence tail"
    );
    let (b, f) = (members.len(), data.dim);
    let steps = members.iter().map(|&m| segs[m].len).max().unwrap_or(0) + shift;
    let width = f + 1;
    let mut inputs = vec![0.0f32; steps * b * width];
    let mut targets = vec![-1i16; steps * b];
    let mut phones = vec![-1i16; steps * b];
    let mut soft: Vec<Option<(&[f32], f32)>> = vec![None; steps * b];
    for (col, &m) in members.iter().enumerate() {
        let seg = segs[m];
        let u = &data.utterances[seg.utt];
        for i in 0..seg.len + shift {
            let row = i * b + col;
            let src = &u.features[(seg.first + i) * f..(seg.first + i + 1) * f];
            inputs[row * width..row * width + f].copy_from_slice(src);
            if i >= shift {
                let step = seg.first + i - shift;
                targets[row] = i16::from(u.labels[step]);
                if let Some(&p) = u.phones.get(step) {
                    phones[row] = i16::from(p);
                }
                let alpha = if u.taught_only { 1.0 } else { mix.distill };
                soft[row] = u
                    .soft
                    .get(step * classes..(step + 1) * classes)
                    .map(|s| (s, alpha));
            }
        }
    }
    for row in inputs.chunks_exact_mut(width) {
        row[f] = 1.0;
    }
    let (mut weights, scored) = target_weights(&targets, classes, mix.label_smoothing);
    mix_in_soft_targets(&mut weights, &soft, scored);
    weigh_closed_lips(&mut weights, &targets, mix.closed_lips_weight);
    let aux_weights = match aux_classes {
        0 => None,
        a => Some(Tensor::from_vec(
            target_weights(&phones, a, 0.0).0,
            (steps * b, a),
            &Device::Cpu,
        )?),
    };
    Ok(Batch {
        inputs: Tensor::from_vec(inputs, (steps, b, width), &Device::Cpu)?,
        loss_weights: Tensor::from_vec(weights, (steps * b, classes), &Device::Cpu)?,
        targets,
        scored,
        steps,
        size: b,
        lengths: members.iter().map(|&m| segs[m].len + shift).collect(),
        aux_weights,
    })
}

/// Loss weights `[rows, classes]` for `targets` (−1: unscored) and the number of scored rows:
/// each scored row sums to 1/n, 1 − ε of it on the target and ε spread over every class.
fn target_weights(targets: &[i16], classes: usize, smoothing: f32) -> (Vec<f32>, usize) {
    let scored = targets.iter().filter(|&&t| t >= 0).count();
    let mut weights = vec![0.0f32; targets.len() * classes];
    let w = 1.0 / scored.max(1) as f32;
    let spread = w * smoothing / classes as f32;
    for (row, &t) in targets.iter().enumerate() {
        if t >= 0 {
            let row = &mut weights[row * classes..(row + 1) * classes];
            row.fill(spread);
            row[t as usize] += w * (1.0 - smoothing);
        }
    }
    (weights, scored)
}

/// Blends each row of `weights` that has soft targets and a share α > 0 of them: (1 − α) × the
/// row + α × its soft targets at the row's weight 1/n.
fn mix_in_soft_targets(weights: &mut [f32], soft: &[Option<(&[f32], f32)>], scored: usize) {
    let classes = weights.len() / soft.len().max(1);
    for (row, soft) in weights.chunks_exact_mut(classes).zip(soft) {
        if let Some((soft, alpha)) = soft.filter(|(_, alpha)| *alpha > 0.0) {
            let w = alpha / scored.max(1) as f32;
            for (x, p) in row.iter_mut().zip(soft) {
                *x = (1.0 - alpha) * *x + w * p;
            }
        }
    }
}

/// Scales the rows of `weights` whose target is closed lips by `weight`.
fn weigh_closed_lips(weights: &mut [f32], targets: &[i16], weight: f32) {
    if weight == 1.0 {
        return;
    }
    let classes = weights.len() / targets.len().max(1);
    let closed = Viseme::M.index() as i16;
    for (row, _) in weights
        .chunks_exact_mut(classes)
        .zip(targets)
        .filter(|(_, &t)| t == closed)
    {
        row.iter_mut().for_each(|x| *x *= weight);
    }
}

/// Correctly classified scored rows of `logits` (`[T·B, C]`, row-major values).
pub fn count_correct(logits: &[f32], classes: usize, targets: &[i16]) -> usize {
    logits
        .chunks_exact(classes)
        .zip(targets)
        .filter(|(row, &t)| t >= 0 && mouthpiece_core::model::lstm::argmax(row) == t as usize)
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::Utterance;

    fn data() -> Dataset {
        let utt = |steps: usize, base: f32, source: usize| Utterance {
            name: format!("u{steps}"),
            speaker: "s".into(),
            source,
            features: (0..(steps + TAIL_FRAMES))
                .map(|t| base + t as f32)
                .collect(),
            labels: (0..steps).map(|t| (t % 12) as u8).collect(),
            phones: Vec::new(),
            soft: Vec::new(),
            taught_only: false,
        };
        Dataset {
            dim: 1,
            utterances: vec![utt(5, 0.0, 0), utt(3, 100.0, 1)],
        }
    }

    #[test]
    fn chunks_tile_each_utterance() {
        let d = data();
        let s = segments(&d, Some(2));
        let lens: Vec<(usize, usize, usize)> = s.iter().map(|s| (s.utt, s.first, s.len)).collect();
        assert_eq!(
            lens,
            [(0, 0, 2), (0, 2, 2), (0, 4, 1), (1, 0, 2), (1, 2, 1)]
        );
        assert_eq!(segments(&d, None).len(), 2);
    }

    #[test]
    fn targets_are_shifted_by_d_and_padding_is_unscored() {
        let d = data();
        let segs = segments(&d, None);
        let batch = build_batch(&d, &segs, &[0, 1], 2, (12, 0), TargetMix::default()).unwrap();
        assert_eq!((batch.steps, batch.size, batch.scored), (7, 2, 8));
        let x = batch.inputs.to_vec3::<f32>().unwrap();
        // Step 6 of utterance 0 reads its feature frame 6 (a tail frame); bias column is 1.
        assert_eq!(x[6][0], [6.0, 1.0]);
        assert_eq!(x[4][1], [104.0, 1.0]);
        // Row t·B + b: step t of utterance b predicts target t − 2.
        let col = |b: usize| (0..7).map(|t| batch.targets[t * 2 + b]).collect::<Vec<_>>();
        assert_eq!(col(0), [-1, -1, 0, 1, 2, 3, 4]);
        assert_eq!(col(1), [-1, -1, 0, 1, 2, -1, -1]);
        let w = batch
            .loss_weights
            .sum_all()
            .unwrap()
            .to_scalar::<f32>()
            .unwrap();
        assert!((w - 1.0).abs() < 1e-6);
    }

    #[test]
    fn phones_are_auxiliary_targets_with_the_same_shift() {
        let mut d = data();
        d.utterances[0].phones = (0..5).map(|t| 30 + t as u8).collect();
        let segs = segments(&d, None);
        let batch = build_batch(&d, &segs, &[0, 1], 2, (12, 40), TargetMix::default()).unwrap();
        let w = batch.aux_weights.unwrap().to_vec2::<f32>().unwrap();
        // Utterance 0 (column 0) has phones; utterance 1 (column 1) has none: unscored.
        for (row, weights) in w.iter().enumerate() {
            let (t, col) = (row / 2, row % 2);
            let target = (col == 0 && t >= 2).then(|| 30 + t - 2);
            for (c, &x) in weights.iter().enumerate() {
                let want = if Some(c) == target { 0.2 } else { 0.0 };
                assert!((x - want).abs() < 1e-6, "row {row} class {c}: {x}");
            }
        }
        let plain = build_batch(&d, &segs, &[0, 1], 2, (12, 0), TargetMix::default()).unwrap();
        assert!(plain.aux_weights.is_none());
    }

    #[test]
    fn smoothed_targets_spread_epsilon_over_every_class() {
        let d = data();
        let segs = segments(&d, None);
        let smoothing = TargetMix {
            label_smoothing: 0.24,
            ..TargetMix::default()
        };
        let batch = build_batch(&d, &segs, &[0, 1], 2, (12, 0), smoothing).unwrap();
        assert_scaled_weights(&batch, |_, t, c| match t {
            None => 0.0,
            Some(t) if c == t => 0.76 + 0.02,
            Some(_) => 0.02,
        });
    }

    /// Checks every loss weight of `batch`, times the number of scored rows, against
    /// `want(row, target, class)` (target `None` where the row is unscored).
    fn assert_scaled_weights(batch: &Batch, want: impl Fn(usize, Option<usize>, usize) -> f32) {
        let w = batch.loss_weights.to_vec2::<f32>().unwrap();
        let n = batch.scored as f32;
        for (row, (weights, &t)) in w.iter().zip(&batch.targets).enumerate() {
            let target = usize::try_from(t).ok();
            for (c, &x) in weights.iter().enumerate() {
                let want = want(row, target, c);
                assert!(
                    (x * n - want).abs() < 1e-6,
                    "row {row} class {c}: {}",
                    x * n
                );
            }
        }
    }

    #[test]
    fn soft_targets_take_their_share_of_each_row_that_has_them() {
        let mut d = data();
        // Utterance 0's teachers put everything on class 11 at every step; utterance 1 has none.
        d.utterances[0].soft = (0..5 * 12).map(|k| f32::from(k % 12 == 11)).collect();
        let segs = segments(&d, None);
        let mix = TargetMix {
            distill: 0.25,
            ..TargetMix::default()
        };
        let batch = build_batch(&d, &segs, &[0, 1], 2, (12, 0), mix).unwrap();
        // Column 0 (utterance 0) has soft targets, column 1 none.
        assert_scaled_weights(&batch, |row, t, c| match (t, row % 2 == 0) {
            (None, _) => 0.0,
            (Some(t), false) => f32::from(c == t),
            (Some(t), true) => 0.75 * f32::from(c == t) + 0.25 * f32::from(c == 11),
        });
    }

    #[test]
    fn unlabelled_rows_learn_the_teachers_alone() {
        let mut d = data();
        d.utterances[0].soft = (0..5 * 12).map(|k| f32::from(k % 12 == 11)).collect();
        d.utterances[0].taught_only = true;
        let segs = segments(&d, None);
        let mix = TargetMix {
            distill: 0.25,
            label_smoothing: 0.1,
            ..TargetMix::default()
        };
        let batch = build_batch(&d, &segs, &[0, 1], 2, (12, 0), mix).unwrap();
        assert_scaled_weights(&batch, |row, t, c| match (t, row % 2 == 0) {
            (None, _) => 0.0,
            (Some(t), false) => 0.9 * f32::from(c == t) + 0.1 / 12.0,
            (Some(_), true) => f32::from(c == 11),
        });
    }

    #[test]
    fn closed_lips_rows_weigh_more_teachers_share_included() {
        let mut d = data();
        let closed = Viseme::M.index() as u8;
        d.utterances[0].labels = vec![closed, 1, closed, 2, 3];
        d.utterances[0].soft = (0..5 * 12).map(|k| f32::from(k % 12 == 11)).collect();
        let segs = segments(&d, None);
        let mix = TargetMix {
            distill: 0.25,
            closed_lips_weight: 3.0,
            ..TargetMix::default()
        };
        let batch = build_batch(&d, &segs, &[0, 1], 2, (12, 0), mix).unwrap();
        let closed = usize::from(closed);
        assert_scaled_weights(&batch, |row, t, c| match (t, row % 2 == 0) {
            (None, _) => 0.0,
            (Some(t), false) => f32::from(c == t),
            (Some(t), true) => {
                let w = if t == closed { 3.0 } else { 1.0 };
                w * (0.75 * f32::from(c == t) + 0.25 * f32::from(c == 11))
            }
        });
        let plain = build_batch(&d, &segs, &[0, 1], 2, (12, 0), TargetMix::default()).unwrap();
        let closed_rows = plain
            .targets
            .iter()
            .filter(|&&t| t == closed as i16)
            .count();
        assert_eq!(closed_rows, 2);
    }

    #[test]
    fn epoch_plans_cover_every_segment_once() {
        let segs: Vec<Segment> = (0..50)
            .map(|i| Segment {
                utt: i,
                first: 0,
                len: i % 7 + 1,
            })
            .collect();
        let plan = plan_epoch(&segs, 4, &mut Rng::new(5));
        let mut all: Vec<usize> = plan.concat();
        all.sort_unstable();
        assert_eq!(all, (0..50).collect::<Vec<_>>());
        assert_eq!(plan, plan_epoch(&segs, 4, &mut Rng::new(5)));
        assert_ne!(plan, plan_epoch(&segs, 4, &mut Rng::new(6)));
    }
}
