//! A model's class probabilities for every 10 ms step of a whole recording, offline.
//!
//! The transcript aligner reads a phone model this way: it needs the whole matrix, not a
//! stream, so this allocates freely and is not part of the real-time path. The steps and the
//! temporal shift follow the engine's conventions (crate docs, "Timing conventions"): step t
//! covers [10t, 10t + 10) ms, and the output after feature frame t is the class of step t − d,
//! so the audio is followed by d hops of silence, as the engine's `finish` does and as the
//! model was trained.

use crate::features::{extract_features, FeatureConfigError};
use crate::model::lstm::softmax;
use crate::model::Model;

/// Class probabilities, one row per 10 ms step.
#[derive(Debug, Clone, PartialEq)]
pub struct Posteriors {
    /// Values per row (the model's outputs: 40 for a phone model).
    pub classes: usize,
    /// Rows: steps of audio, ⌈samples / hop⌉.
    pub frames: usize,
    /// Duration of a step in milliseconds (10).
    pub step_ms: f64,
    /// `frames × classes` probabilities, row-major; each row sums to 1.
    pub probs: Vec<f32>,
}

impl Posteriors {
    /// The probabilities of step `t`.
    pub fn row(&self, t: usize) -> &[f32] {
        &self.probs[t * self.classes..(t + 1) * self.classes]
    }
}

/// The probabilities `model` gives each step of `samples` (at the model's sample rate).
pub fn posteriors(model: &Model, samples: &[f32]) -> Result<Posteriors, FeatureConfigError> {
    posteriors_with_tail(model, samples, 0)
}

/// [`posteriors`] of `samples` followed by `tail` steps of silence (their rows included).
pub(crate) fn posteriors_with_tail(
    model: &Model,
    samples: &[f32],
    tail: usize,
) -> Result<Posteriors, FeatureConfigError> {
    let (frames, steps) = feature_frames_with_tail(model, samples, tail)?;
    Ok(posteriors_of_frames(model, frames, steps))
}

/// The raw feature frames [`posteriors`] runs `model` over for `samples`, and the steps they
/// give rows for: the audio followed by d hops of silence. Models with the same feature
/// configuration and temporal shift read the same frames, so an ensemble computes them once.
pub fn feature_frames(
    model: &Model,
    samples: &[f32],
) -> Result<(Vec<f32>, usize), FeatureConfigError> {
    feature_frames_with_tail(model, samples, 0)
}

fn feature_frames_with_tail(
    model: &Model,
    samples: &[f32],
    tail: usize,
) -> Result<(Vec<f32>, usize), FeatureConfigError> {
    let config = &model.metadata().features;
    let steps = samples.len().div_ceil(config.hop) + tail;
    let mut padded = samples.to_vec();
    padded.resize((steps + model.shift()) * config.hop, 0.0);
    Ok((extract_features(config, &padded)?.data, steps))
}

/// The probabilities `model` gives the first `steps` steps of `frames`: raw feature frames of
/// the model's feature configuration (not normalised), at least `steps + d` of them, since the
/// output after frame t is the class of step t − d.
pub fn posteriors_of_frames(model: &Model, mut frames: Vec<f32>, steps: usize) -> Posteriors {
    let dim = model.norm_mean().len();
    let inv_std: Vec<f32> = model.norm_std().iter().map(|s| 1.0 / s).collect();
    for frame in frames.chunks_exact_mut(dim) {
        for ((x, m), s) in frame.iter_mut().zip(model.norm_mean()).zip(&inv_std) {
            *x = (*x - m) * s;
        }
    }
    let lstm = model.lstm();
    let classes = lstm.classes();
    let logits = lstm.run(&frames);
    let mut probs = vec![0.0; steps * classes];
    for (row, logits) in probs
        .chunks_exact_mut(classes)
        .zip(logits.chunks_exact(classes).skip(model.shift()))
    {
        softmax(logits, row);
    }
    Posteriors {
        classes,
        frames: steps,
        step_ms: model.step_ms(),
        probs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{sync_samples, EngineConfig, EngineError};
    use crate::model::ModelOutputs;

    fn noise(n: usize) -> Vec<f32> {
        let mut x = 1u32;
        (0..n)
            .map(|_| {
                x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (x >> 8) as f32 / (1u32 << 24) as f32 - 0.5
            })
            .collect()
    }

    #[test]
    fn one_normalised_row_per_step_of_audio() {
        let model = Model::seeded_with_outputs(ModelOutputs::Phones, 16, 10, 7);
        let p = posteriors(&model, &noise(16_000 + 35)).unwrap();
        assert_eq!((p.frames, p.classes, p.step_ms), (101, 40, 10.0));
        for t in 0..p.frames {
            let sum: f32 = p.row(t).iter().sum();
            assert!((sum - 1.0).abs() < 1e-4, "step {t}: {sum}");
        }
    }

    /// The engine's per-frame probabilities are the same numbers for the same steps: the shift
    /// and the silence after the audio are handled alike.
    #[test]
    fn rows_are_the_engines_probabilities() {
        let model = Model::seeded(16, 6, 7);
        let samples = noise(8_000);
        let p = posteriors(&model, &samples).unwrap();
        let events = sync_samples(&model, EngineConfig::default(), &samples).unwrap();
        for e in &events {
            // Frame k at 24 fps shows step ⌊100 (k + ½) / 24⌋.
            let step = ((e.frame as f64 + 0.5) * 100.0 / 24.0) as usize;
            for (a, b) in p.row(step).iter().zip(&e.probabilities) {
                assert!((a - b).abs() < 1e-6, "frame {}: {a} vs {b}", e.frame);
            }
        }
    }

    #[test]
    fn the_engine_refuses_a_phone_model() {
        let model = Model::seeded_with_outputs(ModelOutputs::Phones, 16, 6, 7);
        let err = sync_samples(&model, EngineConfig::default(), &[0.0; 160]).unwrap_err();
        assert!(matches!(err, EngineError::PhoneModel), "{err}");
    }

    #[test]
    fn empty_audio_has_no_rows() {
        let model = Model::seeded_with_outputs(ModelOutputs::Phones, 16, 6, 7);
        let p = posteriors(&model, &[]).unwrap();
        assert_eq!((p.frames, p.probs.len()), (0, 0));
    }
}
