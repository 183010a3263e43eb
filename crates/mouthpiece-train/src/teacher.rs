//! Soft targets from teacher models (knowledge distillation, Hinton et al. 2015): every
//! training utterance — perturbed copies included, each seen as the teacher hears it — gets the
//! teachers' mean probabilities (of visemes, or of phones for a phone model) for each of its
//! steps, which [`crate::batch`] mixes into the training targets with the recipe's `distill`
//! weight.
//!
//! A bidirectional (offline) teacher knows what the live student, 60 ms ahead, must guess; its
//! probabilities say which confusions are plausible where a one-hot reference says nothing.
//! Several teachers of the student's own kind (an ensemble of seeds) pass on most of what their
//! mean knows to one model that costs one model's time.

use std::path::{Path, PathBuf};

use mouthpiece_core::features::FeatureConfig;
use mouthpiece_core::posteriors::posteriors_of_frames;
use mouthpiece_core::{Model, ModelOutputs};
use rayon::prelude::*;

use crate::dataset::Dataset;
use crate::error::{Result, TrainError};
use crate::pipeline::{describe_model_file, load_model_file};

/// The loaded teacher models.
pub struct Teachers {
    models: Vec<(PathBuf, Model)>,
    outputs: ModelOutputs,
}

impl Teachers {
    /// Reads `paths`: models with the student's outputs and features (the teachers read the
    /// student's feature frames).
    pub fn load(
        paths: &[PathBuf],
        outputs: ModelOutputs,
        features: &FeatureConfig,
    ) -> Result<Self> {
        let models = paths
            .iter()
            .map(|path| Ok((path.clone(), load_teacher(path, outputs, features)?)))
            .collect::<Result<_>>()?;
        Ok(Teachers { models, outputs })
    }

    /// Sets `soft` of every utterance of `data` (features not yet normalised) to the teachers'
    /// mean probabilities, `steps × classes` values, and the labels of unlabelled ones to
    /// their likeliest class.
    pub fn label(&self, data: &mut Dataset) {
        data.utterances.par_iter_mut().for_each(|u| {
            let steps = u.steps();
            let mut soft = vec![0.0f32; steps * self.outputs.classes()];
            for (_, model) in &self.models {
                // The features hold the silence tail after the audio, so the last d steps come out.
                let probs = posteriors_of_frames(model, u.features.clone(), steps).probs;
                soft.iter_mut().zip(probs).for_each(|(s, p)| *s += p);
            }
            let share = 1.0 / self.models.len() as f32;
            soft.iter_mut().for_each(|p| *p *= share);
            if u.taught_only {
                u.labels = soft
                    .chunks_exact(self.outputs.classes())
                    .map(|row| mouthpiece_core::model::lstm::argmax(row) as u8)
                    .collect();
            }
            u.soft = soft;
        });
    }

    /// How many there are.
    pub fn count(&self) -> usize {
        self.models.len()
    }

    /// The teachers' file names and descriptions, for the provenance.
    pub fn describe(&self) -> Vec<String> {
        self.models
            .iter()
            .map(|(path, model)| describe_model_file(path, Some(model)))
            .collect()
    }
}

fn load_teacher(path: &Path, outputs: ModelOutputs, features: &FeatureConfig) -> Result<Model> {
    let model = load_model_file(path)?;
    let refuse = |why: String| {
        Err(TrainError::Invalid(format!(
            "--teacher {}: {why}",
            path.display()
        )))
    };
    if model.outputs() != outputs {
        return refuse(format!(
            "its outputs are {} where the run trains {}: a teacher gives what the student learns",
            model.metadata().viseme_set,
            outputs.set_id()
        ));
    }
    if &model.metadata().features != features {
        return refuse("its features differ from the run's (past-only deltas?)".into());
    }
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{features_with_tail, Utterance, TAIL_FRAMES};
    use mouthpiece_core::posteriors::posteriors;

    #[test]
    fn soft_targets_are_the_mean_of_what_the_teachers_give_the_recording() {
        let teachers = [Model::seeded(16, 6, 7), Model::seeded(16, 6, 8)];
        let config = teachers[0].metadata().features.clone();
        // Half a second of tone bursts.
        let samples: Vec<f32> = (0..8000)
            .map(|i| 0.3 * (i as f32 * 0.07).sin() * ((i / 800) % 2) as f32)
            .collect();
        let features = features_with_tail(&samples, &config).unwrap();
        let steps = features.frames - TAIL_FRAMES;
        let mut data = Dataset {
            dim: features.dim,
            utterances: vec![Utterance {
                name: "tone".into(),
                speaker: "s".into(),
                source: 0,
                features: features.data,
                labels: vec![0; steps],
                phones: Vec::new(),
                soft: Vec::new(),
                taught_only: false,
            }],
        };
        let models = teachers.iter().map(|m| ("t".into(), m.clone())).collect();
        let outputs = ModelOutputs::Visemes;
        Teachers { models, outputs }.label(&mut data);
        let soft = &data.utterances[0].soft;
        assert_eq!(soft.len(), steps * 12);
        let [a, b] = teachers.map(|m| posteriors(&m, &samples).unwrap());
        assert_eq!(a.frames, steps);
        for t in 0..steps {
            for c in 0..12 {
                let want = (a.row(t)[c] + b.row(t)[c]) / 2.0;
                let got = soft[t * 12 + c];
                assert!(
                    (got - want).abs() < 1e-6,
                    "step {t} class {c}: {got} vs {want}"
                );
            }
        }
    }
}
