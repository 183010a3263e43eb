//! The training loop: Adam on shuffled batches, validation each epoch, keep the best, early
//! stopping, a checkpoint after every epoch.
//!
//! Randomness (shuffling, dropout) comes from streams derived from the seed and the epoch number
//! ([`Rng::derive`]), so a resumed run draws exactly what an uninterrupted one would: the state
//! after an epoch — weights, Adam moments and step count, best weights, history — determines
//! the rest of the run.

use std::time::Instant;

use candle_core::{Device, Tensor};
use mouthpiece_core::decision::Decision;
use mouthpiece_core::filter::VisemeFilter;
use mouthpiece_core::model::lstm::softmax;
use mouthpiece_core::model::LstmWeights;
use mouthpiece_core::{Fps, Viseme, NUM_VISEMES};
use serde::{Deserialize, Serialize};

use crate::adam::{clip_global_norm, Adam};
use crate::average::WeightAverage;
use crate::batch::{
    build_batch, count_correct, plan_epoch, plan_eval, segments, Batch, Segment, TargetMix,
};
use crate::copies::choose_copies;
use crate::dataset::{Dataset, NormStats, STEPS_PER_SECOND};
use crate::epoch_mean::RecentEpochs;
use crate::error::{Result, TrainError};
use crate::network::{mouth_class_cross_entropy, weighted_cross_entropy, Network};
use crate::recipe::Recipe;
use crate::rng::Rng;

/// Utterances per validation batch: wide enough for efficient products, small enough that a
/// batch's buffers stay below the allocator's 32 MiB reuse limit.
const EVAL_BATCH: usize = 32;

/// The figures of one finished epoch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochRecord {
    /// 1-based.
    pub epoch: usize,
    /// Mean training cross-entropy (with dropout), per scored step.
    pub train_loss: f64,
    /// Training accuracy of the dropout forward passes, per scored 10 ms step.
    pub train_accuracy: f64,
    /// Mean validation cross-entropy per scored step.
    pub val_loss: f64,
    /// Validation accuracy per scored 10 ms step (no dropout): the early-stopping criterion.
    pub val_accuracy: f64,
    /// Mouth-class accuracy of the validation tracks the engine would show: each step decided
    /// at the recipe's closed-lips bias, filtered, at 24 fps ([`decided_frames`]); `None` for
    /// a phone model.
    #[serde(default)]
    pub val_mouth_class: Option<f64>,
    /// Seconds spent on the training batches.
    pub train_seconds: f64,
    /// Seconds spent on validation.
    pub val_seconds: f64,
    /// Whether this epoch is the best so far.
    pub improved: bool,
}

/// The best epoch so far and its weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Best {
    /// 1-based.
    pub epoch: usize,
    /// Its validation accuracy per 10 ms step.
    pub val_accuracy: f64,
    /// The network's weights after that epoch.
    pub weights: LstmWeights,
}

/// Everything a run needs to continue: what a checkpoint stores.
#[derive(Debug, Clone)]
pub struct TrainState {
    /// The current weights.
    pub network: Network,
    /// The optimiser's moments and step count.
    pub adam: Adam,
    /// The running average of the weights, when the recipe validates and exports it.
    pub average: Option<WeightAverage>,
    /// The last epochs' judged weights, when the recipe exports their mean.
    pub recent: Option<RecentEpochs>,
    /// The normalisation the datasets were normalised with (exported with the model).
    pub norm: NormStats,
    /// Epochs finished so far.
    pub epochs_done: usize,
    /// Epochs since the last improvement.
    pub bad_epochs: usize,
    /// The best epoch so far.
    pub best: Option<Best>,
    /// Every finished epoch's figures.
    pub history: Vec<EpochRecord>,
}

impl TrainState {
    /// A run that has not started: `network` as initialised (fresh or from `--init`).
    pub fn new(network: Network, norm: NormStats, recipe: &Recipe) -> Self {
        let sizes: Vec<usize> = network
            .parameters()
            .iter()
            .map(|v| v.elem_count())
            .collect();
        TrainState {
            adam: Adam::new(recipe.learning_rate, &sizes),
            average: recipe
                .weight_average
                .map(|decay| WeightAverage::new(decay, &sizes)),
            recent: recipe.epoch_average.map(RecentEpochs::new),
            network,
            norm,
            epochs_done: 0,
            bad_epochs: 0,
            best: None,
            history: Vec::new(),
        }
    }
}

impl TrainState {
    /// The network validation judges and export writes: the weight average when there is one
    /// (and an update has been taken), else the current weights.
    pub fn judged_network(&self) -> Result<Network> {
        match &self.average {
            Some(avg) if self.adam.step > 0 => {
                Ok(self.network.with_values(&avg.weights(self.adam.step))?)
            }
            _ => Ok(self.network.clone()),
        }
    }

    /// Books a finished epoch whose judged network was `judged`: history, best weights,
    /// early-stopping count. Returns a copy of the best epoch so far.
    fn finish_epoch(&mut self, record: EpochRecord, judged: &Network) -> Result<Best> {
        if let Some(recent) = &mut self.recent {
            recent.push(record.epoch, judged.values()?);
        }
        if record.improved {
            self.best = Some(Best {
                epoch: record.epoch,
                val_accuracy: record.val_accuracy,
                weights: judged.to_weights()?,
            });
            self.bad_epochs = 0;
        } else {
            self.bad_epochs += 1;
        }
        self.epochs_done = record.epoch;
        self.history.push(record);
        Ok(self.best.clone().expect("an epoch has been booked"))
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The epoch limit was reached.
    MaxEpochs,
    /// `patience` epochs passed without a better validation accuracy.
    EarlyStopping,
}

/// Receives progress; every method has a do-nothing default.
pub trait Observer {
    /// A line of information for the user (what was loaded, what was rejected, …).
    fn info(&mut self, _line: &str) {}
    /// Epoch `epoch` (1-based) of at most `max_epochs` starts with `batches` batches.
    fn epoch_started(&mut self, _epoch: usize, _max_epochs: usize, _batches: usize) {}
    /// A batch finished with this mean loss.
    fn batch_done(&mut self, _loss: f64) {}
    /// An epoch finished (after validation); `best` is the best epoch so far.
    fn epoch_done(&mut self, _record: &EpochRecord, _best: &Best) {}
}

/// An observer that ignores everything.
pub struct Silent;
impl Observer for Silent {}

/// Called after every epoch with the state to checkpoint.
pub type CheckpointFn<'a> = dyn FnMut(&TrainState) -> Result<()> + 'a;

/// How a run is driven: the recipe, the seed of its random streams, and the epoch limit (the
/// recipe's, or `--epochs`).
#[derive(Debug, Clone, Copy)]
pub struct Schedule<'a> {
    /// The recipe trained with.
    pub recipe: &'a Recipe,
    /// Seed of the shuffling and dropout streams.
    pub seed: u64,
    /// Run no further than this epoch.
    pub max_epochs: usize,
}

/// Runs epochs `state.epochs_done + 1 ..= max_epochs` on normalised datasets, stopping early
/// when the recipe's patience runs out.
pub fn train(
    state: &mut TrainState,
    train_set: &Dataset,
    val_set: &Dataset,
    schedule: Schedule<'_>,
    observer: &mut dyn Observer,
    checkpoint: &mut CheckpointFn<'_>,
) -> Result<StopReason> {
    let (recipe, max_epochs) = (schedule.recipe, schedule.max_epochs);
    if train_set.utterances.is_empty() || val_set.utterances.is_empty() {
        return Err(TrainError::Invalid(
            "training needs at least one training and one validation utterance".into(),
        ));
    }
    let train_segs = segments(train_set, recipe.chunk_steps);
    let val_segs = segments(val_set, None);
    while state.epochs_done < max_epochs {
        if state.bad_epochs >= recipe.patience && state.best.is_some() {
            return Ok(StopReason::EarlyStopping);
        }
        let epoch = state.epochs_done + 1;
        let started = Instant::now();
        let (train_loss, train_accuracy) =
            train_epoch(state, train_set, &train_segs, schedule, observer)?;
        let train_seconds = started.elapsed().as_secs_f64();
        let started = Instant::now();
        let judged = state.judged_network()?;
        let decision = Decision::new(recipe.closed_lips_bias);
        let val = evaluate(&judged, val_set, &val_segs, recipe.shift, decision)?;
        let val_accuracy = val.step_accuracy;
        let improved = state
            .best
            .as_ref()
            .is_none_or(|b| val_accuracy > b.val_accuracy);
        let record = EpochRecord {
            epoch,
            train_loss,
            train_accuracy,
            val_loss: val.loss,
            val_accuracy,
            val_mouth_class: val.mouth_class(),
            train_seconds,
            val_seconds: started.elapsed().as_secs_f64(),
            improved,
        };
        let best = state.finish_epoch(record.clone(), &judged)?;
        checkpoint(state)?;
        observer.epoch_done(&record, &best);
    }
    Ok(StopReason::MaxEpochs)
}

/// What validation measured of the mean of a run's last epochs ([`crate::epoch_mean`]), the
/// model a recipe with an `epoch_average` exports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpochMean {
    /// The first and the last epoch averaged (1-based).
    pub epochs: (usize, usize),
    /// Validation accuracy per 10 ms step.
    pub val_accuracy: f64,
    /// Mouth class of the decided validation tracks, as [`EpochRecord::val_mouth_class`].
    pub val_mouth_class: Option<f64>,
}

/// The mean of `state`'s recent epochs and its validation on `val_set`; `None` when the
/// recipe exports the best epoch instead (or no epoch ran).
pub fn epoch_mean(
    state: &TrainState,
    val_set: &Dataset,
    recipe: &Recipe,
) -> Result<Option<(EpochMean, LstmWeights)>> {
    let Some(recent) = &state.recent else {
        return Ok(None);
    };
    let (Some(values), Some(epochs)) = (recent.mean(), recent.span()) else {
        return Ok(None);
    };
    let net = state.network.with_values(&values)?;
    let decision = Decision::new(recipe.closed_lips_bias);
    let val = evaluate(
        &net,
        val_set,
        &segments(val_set, None),
        recipe.shift,
        decision,
    )?;
    let mean = EpochMean {
        epochs,
        val_accuracy: val.step_accuracy,
        val_mouth_class: val.mouth_class(),
    };
    Ok(Some((mean, net.to_weights()?)))
}

/// One pass over the training segments; returns (mean loss, accuracy) per scored step.
fn train_epoch(
    state: &mut TrainState,
    data: &Dataset,
    segs: &[Segment],
    schedule: Schedule<'_>,
    observer: &mut dyn Observer,
) -> Result<(f64, f64)> {
    let Schedule {
        recipe,
        seed,
        max_epochs,
    } = schedule;
    let epoch = state.epochs_done as u64;
    state.adam.learning_rate = recipe.learning_rate_at(state.epochs_done);
    let segs = &choose_copies(data, segs, &mut Rng::derive(seed, "copies", epoch));
    let plan = plan_epoch(
        segs,
        recipe.batch_size,
        &mut Rng::derive(seed, "shuffle", epoch),
    );
    let mut dropout_rng = Rng::derive(seed, "dropout", epoch);
    observer.epoch_started(state.epochs_done + 1, max_epochs, plan.len());
    let classes = (state.network.classes(), state.network.aux_classes());
    let (mut loss_sum, mut correct, mut scored) = (0.0, 0usize, 0usize);
    for members in &plan {
        let batch = build_batch(
            data,
            segs,
            members,
            recipe.shift,
            classes,
            TargetMix {
                label_smoothing: recipe.label_smoothing,
                distill: recipe.distill,
                closed_lips_weight: recipe.closed_lips_weight,
            },
        )?;
        let (loss, right) = train_batch(state, &batch, recipe, &mut dropout_rng)?;
        loss_sum += loss * batch.scored as f64;
        correct += right;
        scored += batch.scored;
        observer.batch_done(loss);
    }
    let n = scored.max(1) as f64;
    Ok((loss_sum / n, correct as f64 / n))
}

/// Forward, backward and one Adam update; returns (mean loss, correct rows).
fn train_batch(
    state: &mut TrainState,
    batch: &Batch,
    recipe: &Recipe,
    rng: &mut Rng,
) -> Result<(f64, usize)> {
    let net = &state.network;
    let mask = dropout_mask(
        batch.steps * batch.size,
        net.output_width(),
        recipe.dropout,
        rng,
    )?;
    let (logits, aux) = net.forward_heads(&batch.inputs, &batch.lengths, mask.as_ref(), true)?;
    let mut loss = weighted_cross_entropy(&logits, &batch.loss_weights)?;
    if let (Some(aux), Some(weights)) = (&aux, &batch.aux_weights) {
        let phone_loss = weighted_cross_entropy(aux, weights)?;
        loss = (loss + (phone_loss * f64::from(recipe.phone_loss))?)?;
    }
    if recipe.mouth_class_loss > 0.0 {
        let class_loss = mouth_class_cross_entropy(&logits, &batch.loss_weights)?;
        loss = (loss + (class_loss * f64::from(recipe.mouth_class_loss))?)?;
    }
    let grads = loss.backward()?;
    let params = net.parameters();
    let mut grad_vecs = Vec::with_capacity(params.len());
    for var in &params {
        let g = match grads.get(var.as_tensor()) {
            Some(g) => g.flatten_all()?.to_vec1::<f32>()?,
            None => vec![0.0; var.elem_count()],
        };
        grad_vecs.push(g);
    }
    if let Some(max_norm) = recipe.grad_clip {
        clip_global_norm(&mut grad_vecs, max_norm);
    }
    let mut values = net.values()?;
    state.adam.update(&mut values, &grad_vecs);
    if let Some(average) = &mut state.average {
        average.update(&values);
    }
    for (var, value) in params.iter().zip(values) {
        var.set(&Tensor::from_vec(value, var.shape(), &Device::Cpu)?)?;
    }
    let logits = logits.flatten_all()?.to_vec1::<f32>()?;
    let correct = count_correct(&logits, net.classes(), &batch.targets);
    Ok((loss.to_scalar::<f32>()? as f64, correct))
}

/// The inverted-dropout mask `[rows, width]`: each value 0 with probability p, else 1/(1 − p).
fn dropout_mask(rows: usize, hidden: usize, p: f32, rng: &mut Rng) -> Result<Option<Tensor>> {
    if p <= 0.0 {
        return Ok(None);
    }
    let keep = 1.0 / (1.0 - p);
    let mask: Vec<f32> = (0..rows * hidden)
        .map(|_| if rng.next_f32() < p { 0.0 } else { keep })
        .collect();
    Ok(Some(Tensor::from_vec(mask, (rows, hidden), &Device::Cpu)?))
}

/// What validation measures of a network, without dropout, on whole utterances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Validation {
    /// Mean cross-entropy per scored 10 ms step.
    pub loss: f64,
    /// Accuracy per scored 10 ms step (the network's argmax).
    pub step_accuracy: f64,
    /// The decided 24 fps tracks ([`decided_frames`]).
    pub frames: FrameCounts,
}

impl Validation {
    /// The decided tracks' mouth class; `None` for a phone model, which has no tracks.
    pub fn mouth_class(&self) -> Option<f64> {
        (self.frames.frames > 0).then(|| self.frames.mouth_class())
    }
}

/// Validation figures of `net` on `segs` (whole utterances) at temporal shift `shift`, its
/// tracks decided by `decision`.
pub fn evaluate(
    net: &Network,
    data: &Dataset,
    segs: &[Segment],
    shift: usize,
    decision: Decision,
) -> Result<Validation> {
    let (mut loss_sum, mut correct, mut scored) = (0.0, 0usize, 0usize);
    let mut frames = FrameCounts::default();
    for_each_eval_batch(net, data, segs, shift, |batch, logits| {
        let loss = weighted_cross_entropy(logits, &batch.loss_weights)?.to_scalar::<f32>()?;
        loss_sum += f64::from(loss) * batch.scored as f64;
        let values = logits.flatten_all()?.to_vec1::<f32>()?;
        correct += count_correct(&values, net.classes(), &batch.targets);
        scored += batch.scored;
        if net.classes() == NUM_VISEMES {
            frames.add(decided_frames(&values, batch, decision));
        }
        Ok(())
    })?;
    let n = scored.max(1) as f64;
    Ok(Validation {
        loss: loss_sum / n,
        step_accuracy: correct as f64 / n,
        frames,
    })
}

/// The frame rate validation scores the decided tracks at: the one `eval` reports.
const VALIDATION_FPS: u32 = 24;

/// Frames of decided tracks and how many show the reference's mouth class.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameCounts {
    /// Frames scored.
    pub frames: usize,
    /// Frames whose mouth class is the reference's.
    pub correct_class: usize,
}

impl FrameCounts {
    fn add(&mut self, other: FrameCounts) {
        self.frames += other.frames;
        self.correct_class += other.correct_class;
    }

    /// The share of frames with the reference's mouth class (0 with none).
    pub fn mouth_class(&self) -> f64 {
        self.correct_class as f64 / self.frames.max(1) as f64
    }
}

/// Scores the tracks the engine would show for the sequences of an evaluation batch (`logits`:
/// `[T·B, 12]` row-major values): each scored step decided by `decision`, then the engine's
/// filter at [`VALIDATION_FPS`], each frame against the label of the step it shows (the labels
/// are the 24 fps reference upsampled, so that is the reference's frame). The filter decides a
/// step three steps later, so the last few frames of each sequence go unscored.
fn decided_frames(logits: &[f32], batch: &Batch, decision: Decision) -> FrameCounts {
    let mut counts = FrameCounts::default();
    let mut probs = [0.0f32; NUM_VISEMES];
    for col in 0..batch.size {
        let mut filter = VisemeFilter::new(Fps::from(VALIDATION_FPS), STEPS_PER_SECOND);
        let mut labels = Vec::with_capacity(batch.steps);
        for i in 0..batch.steps {
            let row = i * batch.size + col;
            let Ok(label) = usize::try_from(batch.targets[row]) else {
                continue;
            };
            softmax(
                &logits[row * NUM_VISEMES..(row + 1) * NUM_VISEMES],
                &mut probs,
            );
            let step = labels.len() as u64;
            labels.push(label);
            if let Some(frame) = filter.push(step, decision.decide(&probs)) {
                let reference = Viseme::from_index(labels[frame.step as usize]);
                counts.frames += 1;
                counts.correct_class += usize::from(
                    reference.map(Viseme::mouth_class) == Some(frame.viseme.mouth_class()),
                );
            }
        }
    }
    counts
}

/// Runs `net` without dropout over `segs` in deterministic batches, handing each batch and its
/// logits to `visit` (validation and [`crate::calibrate`]).
pub fn for_each_eval_batch(
    net: &Network,
    data: &Dataset,
    segs: &[Segment],
    shift: usize,
    mut visit: impl FnMut(&Batch, &Tensor) -> Result<()>,
) -> Result<()> {
    for members in plan_eval(segs, EVAL_BATCH) {
        let batch = build_batch(
            data,
            segs,
            &members,
            shift,
            (net.classes(), 0),
            TargetMix::default(),
        )?;
        let logits = net.forward(&batch.inputs, &batch.lengths, None, false)?;
        visit(&batch, &logits)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An evaluation batch of two sequences with shift 2: `labels[c]` are column c's scored
    /// steps (the rest padding), `favoured[c]` the viseme its logits favour at every step, by
    /// `margin` over D (`margin` < 0: D is favoured by that much).
    fn batch_and_logits(
        labels: [&[Viseme]; 2],
        favoured: [Viseme; 2],
        margin: f32,
    ) -> (Batch, Vec<f32>) {
        let (shift, size) = (2, 2);
        let steps = labels.iter().map(|l| l.len()).max().unwrap() + shift;
        let mut targets = vec![-1i16; steps * size];
        let mut logits = vec![0.0f32; steps * size * NUM_VISEMES];
        for col in 0..size {
            for (s, v) in labels[col].iter().enumerate() {
                targets[(s + shift) * size + col] = v.index() as i16;
            }
            for i in 0..steps {
                let row = &mut logits[(i * size + col) * NUM_VISEMES..][..NUM_VISEMES];
                row[Viseme::D.index()] = 5.0;
                row[favoured[col].index()] = 5.0 + margin;
            }
        }
        let zeros = |shape: (usize, usize)| {
            Tensor::zeros(shape, candle_core::DType::F32, &Device::Cpu).unwrap()
        };
        let batch = Batch {
            inputs: Tensor::zeros((steps, size, 1), candle_core::DType::F32, &Device::Cpu).unwrap(),
            loss_weights: zeros((steps * size, NUM_VISEMES)),
            scored: targets.iter().filter(|&&t| t >= 0).count(),
            targets,
            steps,
            size,
            lengths: labels.iter().map(|l| l.len() + shift).collect(),
            aux_weights: None,
        };
        (batch, logits)
    }

    #[test]
    fn decided_frames_are_the_engines_frames_of_each_sequence_against_its_labels() {
        // 38 and 20 scored steps: the filter decides the frames whose step is at most 34 and
        // 16, frames 0–7 and 0–3 at 24 fps (frame k shows step ⌊100·(k + ½)/24⌋).
        let (right, wrong) = (vec![Viseme::Ah; 38], vec![Viseme::M; 20]);
        let (batch, logits) = batch_and_logits([&right, &wrong], [Viseme::Ah, Viseme::Ee], 2.0);
        let counts = decided_frames(&logits, &batch, Decision::new(0.0));
        assert_eq!(
            counts,
            FrameCounts {
                frames: 12,
                correct_class: 8
            }
        );
        assert!((counts.mouth_class() - 8.0 / 12.0).abs() < 1e-12);
    }

    #[test]
    fn decided_frames_use_the_closed_lips_bias() {
        // M a little less likely than D everywhere, and the reference is M.
        let closed = vec![Viseme::M; 38];
        let (batch, logits) = batch_and_logits([&closed, &closed], [Viseme::M, Viseme::M], -0.5);
        let plain = decided_frames(&logits, &batch, Decision::new(0.0));
        let biased = decided_frames(&logits, &batch, Decision::new(1.0));
        assert_eq!((plain.correct_class, biased.correct_class), (0, 16));
        assert_eq!(biased.frames, 16);
    }
}
