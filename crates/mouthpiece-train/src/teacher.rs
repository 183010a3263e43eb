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
//!
//! With a cache folder the soft targets are kept beside the features ([`SoftTargetCache`]):
//! running a bidirectional teacher over every recording and copy took most of a minute of each
//! run's loading, for the same numbers every time.

use std::path::{Path, PathBuf};

use mouthpiece_core::features::{FeatureConfig, FeatureMatrix};
use mouthpiece_core::posteriors::posteriors_of_frames;
use mouthpiece_core::{Model, ModelOutputs};
use rayon::prelude::*;
use sha2::{Digest, Sha256};

use crate::cache::{hex, read_matrix, write_matrix};
use crate::dataset::{Dataset, Utterance};
use crate::error::{Result, TrainError};
use crate::pipeline::{describe_model_file, load_model_file};

/// The loaded teacher models.
pub struct Teachers {
    models: Vec<(PathBuf, Model)>,
    outputs: ModelOutputs,
    /// What the soft targets depend on besides an utterance's features ([`SoftTargetCache`]).
    fingerprint: [u8; 32],
}

impl Teachers {
    /// Reads `paths`: models with the student's outputs and features (the teachers read the
    /// student's feature frames).
    pub fn load(
        paths: &[PathBuf],
        outputs: ModelOutputs,
        features: &FeatureConfig,
    ) -> Result<Self> {
        let models: Vec<(PathBuf, Model)> = paths
            .iter()
            .map(|path| Ok((path.clone(), load_teacher(path, outputs, features)?)))
            .collect::<Result<_>>()?;
        let fingerprint = fingerprint(&models)?;
        Ok(Teachers {
            models,
            outputs,
            fingerprint,
        })
    }

    /// Sets `soft` of every utterance of `data` (features not yet normalised) to the teachers'
    /// mean probabilities, `steps × classes` values, and the labels of unlabelled ones to
    /// their likeliest class; with `cache`, those of an earlier run where it has them. Returns
    /// how many came from the cache.
    pub fn label(&self, data: &mut Dataset, cache: Option<&Path>) -> usize {
        let cache = cache.map(|dir| SoftTargetCache {
            dir,
            fingerprint: &self.fingerprint,
            classes: self.outputs.classes(),
        });
        let hits = data.utterances.par_iter_mut().map(|u| {
            let key = cache.as_ref().map(|c| c.key(u));
            let cached = cache
                .as_ref()
                .zip(key.as_deref())
                .and_then(|(c, k)| c.get(k, u.steps()));
            let hit = cached.is_some();
            let soft = cached.unwrap_or_else(|| {
                let soft = self.mean_probabilities(u);
                if let (Some(cache), Some(key)) = (&cache, &key) {
                    // A cache that cannot be written only costs time.
                    let _ = cache.put(key, &soft);
                }
                soft
            });
            if u.taught_only {
                u.labels = soft
                    .chunks_exact(self.outputs.classes())
                    .map(|row| mouthpiece_core::model::lstm::argmax(row) as u8)
                    .collect();
            }
            u.soft = soft;
            usize::from(hit)
        });
        hits.sum()
    }

    /// The teachers' mean probabilities for `u`'s steps.
    fn mean_probabilities(&self, u: &Utterance) -> Vec<f32> {
        let steps = u.steps();
        let mut soft = vec![0.0f32; steps * self.outputs.classes()];
        for (_, model) in &self.models {
            // The features hold the silence tail after the audio, so the last d steps come out.
            let probs = posteriors_of_frames(model, u.features.clone(), steps).probs;
            soft.iter_mut().zip(probs).for_each(|(s, p)| *s += p);
        }
        let share = 1.0 / self.models.len() as f32;
        soft.iter_mut().for_each(|p| *p *= share);
        soft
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

/// Bumped when the entry layout or the meaning of a key changes.
const SOFT_CACHE_VERSION: &str = "mouthpiece-soft-targets-1";

/// Soft targets of earlier runs, `{key}.soft` in the feature cache's folder. The key hashes the
/// teachers' [`fingerprint`] and the utterance's feature frames: the features already stand
/// for the audio, its perturbation and the feature code ([`crate::cache`]), so a change to any
/// of those, to a teacher or to the engine's code misses.
struct SoftTargetCache<'a> {
    dir: &'a Path,
    fingerprint: &'a [u8; 32],
    classes: usize,
}

impl SoftTargetCache<'_> {
    fn key(&self, u: &Utterance) -> String {
        let mut h = Sha256::new();
        h.update(self.fingerprint);
        h.update((u.steps() as u64).to_le_bytes());
        u.features.iter().for_each(|v| h.update(v.to_le_bytes()));
        hex(&h.finalize())
    }

    /// The entry for `key`, if intact and of `steps` rows.
    fn get(&self, key: &str, steps: usize) -> Option<Vec<f32>> {
        let m = read_matrix(&self.path(key))?;
        ((m.frames, m.dim) == (steps, self.classes)).then_some(m.data)
    }

    fn put(&self, key: &str, soft: &[f32]) -> std::io::Result<()> {
        let matrix = FeatureMatrix {
            frames: soft.len() / self.classes,
            dim: self.classes,
            data: soft.to_vec(),
        };
        write_matrix(&self.path(key), &matrix)
    }

    fn path(&self, key: &str) -> PathBuf {
        self.dir.join(format!("{key}.soft"))
    }
}

/// A hash of the teachers, in order — each file's bytes and what the engine's code makes of a
/// fixed input with it.
fn fingerprint(models: &[(PathBuf, Model)]) -> Result<[u8; 32]> {
    let mut h = Sha256::new();
    h.update(SOFT_CACHE_VERSION.as_bytes());
    for (path, model) in models {
        let bytes = std::fs::read(path).map_err(TrainError::io("read the teacher", path))?;
        h.update(Sha256::digest(&bytes));
        let dim = model.norm_mean().len();
        let probe: Vec<f32> = (0..40 * dim).map(|i| (i as f32 * 0.37).sin()).collect();
        let steps = 40usize.saturating_sub(model.shift());
        for p in posteriors_of_frames(model, probe, steps).probs {
            h.update(p.to_le_bytes());
        }
    }
    Ok(h.finalize().into())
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
        let both = Teachers {
            models,
            outputs,
            fingerprint: [0; 32],
        };
        assert_eq!(both.label(&mut data, None), 0);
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
