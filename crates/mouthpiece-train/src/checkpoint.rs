//! Checkpoints: the complete [`TrainState`] after an epoch, beside the model being trained.
//!
//! For `-o M.safetensors` they are `M.ckpt.safetensors` (weights, Adam moments, the weight
//! average if any, the recent epochs' weights if the recipe averages epochs, best weights,
//! normalisation, as f32 tensors) and `M.ckpt.json` (epoch, Adam
//! step, early-stopping counters, history, and what the run was: recipe, seed, data
//! fingerprint). Both are replaced atomically
//! (written aside, then renamed); the tensors file carries the epoch too, so a crash between the
//! two renames is detected instead of resuming from mismatched halves.
//!
//! There is no generator state to store: every epoch's shuffling and dropout streams are derived
//! from the seed and the epoch number, so the epoch count is the RNG state.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};
use mouthpiece_core::model::{DirectionWeights, LstmWeights};
use serde::{Deserialize, Serialize};

use crate::adam::Adam;
use crate::average::WeightAverage;
use crate::dataset::NormStats;
use crate::epoch_mean::RecentEpochs;
use crate::error::{Result, TrainError};
use crate::network::{
    parameter_names, Network, PARAMETER_NAMES, REVERSE_PARAMETER_NAMES, UPPER_PARAMETER_NAMES,
};
use crate::recipe::Recipe;
use crate::trainer::{Best, EpochRecord, TrainState};

const FORMAT: &str = "mouthpiece-checkpoint";
const VERSION: u32 = 1;

/// What the run was; a resume must match it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunIdentity {
    /// The recipe the run follows.
    pub recipe: Recipe,
    /// The run's seed.
    pub seed: u64,
    /// SHA-256 of the training and validation data (names, features, targets).
    pub data_fingerprint: String,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct CheckpointJson {
    format: String,
    version: u32,
    run: RunIdentity,
    epochs_done: usize,
    bad_epochs: usize,
    adam_step: u64,
    adam: (f64, f64, f64, f64),
    best_epoch: Option<usize>,
    best_val_accuracy: Option<f64>,
    history: Vec<EpochRecord>,
    /// The epochs whose weights are stored as `recent.EPOCH.*`, oldest first.
    #[serde(default)]
    recent_epochs: Vec<usize>,
    rng: String,
}

/// The two files of the checkpoint for model output `model`.
pub fn checkpoint_paths(model: &Path) -> (PathBuf, PathBuf) {
    (
        model.with_extension("ckpt.safetensors"),
        model.with_extension("ckpt.json"),
    )
}

/// Writes `state` as the checkpoint of `model`.
pub fn save(model: &Path, state: &TrainState, run: &RunIdentity) -> Result<()> {
    let (tensor_path, json_path) = checkpoint_paths(model);
    let mut tensors: HashMap<String, Tensor> = HashMap::new();
    let params = state.network.parameters();
    let names = state.network.parameter_names();
    for (i, name) in names.iter().enumerate() {
        let shape = params[i].shape();
        tensors.insert(format!("param.{name}"), params[i].as_tensor().clone());
        tensors.insert(
            format!("adam.m.{name}"),
            Tensor::from_slice(&state.adam.m[i], shape, &Device::Cpu)?,
        );
        tensors.insert(
            format!("adam.v.{name}"),
            Tensor::from_slice(&state.adam.v[i], shape, &Device::Cpu)?,
        );
    }
    if let Some(average) = &state.average {
        for (i, name) in names.iter().enumerate() {
            let values = Tensor::from_slice(&average.sums[i], params[i].shape(), &Device::Cpu)?;
            tensors.insert(format!("average.{name}"), values);
        }
    }
    for (epoch, values) in state.recent.iter().flat_map(|r| &r.epochs) {
        for (i, name) in names.iter().enumerate() {
            let values = Tensor::from_slice(&values[i], params[i].shape(), &Device::Cpu)?;
            tensors.insert(format!("recent.{epoch}.{name}"), values);
        }
    }
    if let Some(best) = &state.best {
        let best_net = Network::from_weights(&best.weights)?;
        for (var, name) in best_net.parameters().iter().zip(&names) {
            tensors.insert(format!("best.{name}"), var.as_tensor().clone());
        }
    }
    tensors.insert(
        "norm.mean".into(),
        Tensor::new(state.norm.mean.as_slice(), &Device::Cpu)?,
    );
    tensors.insert(
        "norm.std".into(),
        Tensor::new(state.norm.std.as_slice(), &Device::Cpu)?,
    );
    tensors.insert(
        "epochs_done".into(),
        Tensor::new(&[state.epochs_done as u32], &Device::Cpu)?,
    );
    let json = CheckpointJson {
        format: FORMAT.into(),
        version: VERSION,
        run: run.clone(),
        epochs_done: state.epochs_done,
        bad_epochs: state.bad_epochs,
        adam_step: state.adam.step,
        adam: (
            state.adam.learning_rate,
            state.adam.beta1,
            state.adam.beta2,
            state.adam.epsilon,
        ),
        best_epoch: state.best.as_ref().map(|b| b.epoch),
        best_val_accuracy: state.best.as_ref().map(|b| b.val_accuracy),
        history: state.history.clone(),
        recent_epochs: state
            .recent
            .iter()
            .flat_map(|r| r.epochs.iter().map(|(epoch, _)| *epoch))
            .collect(),
        rng: "per-epoch streams derived from the seed and the epoch number".into(),
    };
    let tmp = tensor_path.with_extension("tmp");
    candle_core::safetensors::save(&tensors, &tmp)?;
    std::fs::rename(&tmp, &tensor_path).map_err(TrainError::io("write", &tensor_path))?;
    let tmp = json_path.with_extension("tmp");
    std::fs::write(&tmp, serde_json::to_vec_pretty(&json)?)
        .map_err(TrainError::io("write", &tmp))?;
    std::fs::rename(&tmp, &json_path).map_err(TrainError::io("write", &json_path))
}

/// Whether `model` has a checkpoint.
pub fn exists(model: &Path) -> bool {
    let (t, j) = checkpoint_paths(model);
    t.is_file() && j.is_file()
}

/// Deletes the checkpoint of `model`, if any.
pub fn remove(model: &Path) -> std::io::Result<()> {
    let (t, j) = checkpoint_paths(model);
    for p in [t, j] {
        if p.exists() {
            std::fs::remove_file(p)?;
        }
    }
    Ok(())
}

/// Reads the checkpoint of `model`; refuses one made by a different run (recipe, seed or data).
/// The epoch limit may differ, so a finished run can be continued for more epochs.
pub fn load(model: &Path, run: &RunIdentity) -> Result<TrainState> {
    let (tensor_path, json_path) = checkpoint_paths(model);
    let text = std::fs::read(&json_path).map_err(TrainError::io("read", &json_path))?;
    let json: CheckpointJson = serde_json::from_slice(&text).map_err(|e| {
        TrainError::Checkpoint(format!("{} is not a checkpoint: {e}", json_path.display()))
    })?;
    if json.format != FORMAT || json.version != VERSION {
        return Err(TrainError::Checkpoint(format!(
            "{}: unsupported checkpoint format",
            json_path.display()
        )));
    }
    check_identity(&json.run, run, &json_path)?;
    let tensors = candle_core::safetensors::load(&tensor_path, &Device::Cpu).map_err(|e| {
        TrainError::Checkpoint(format!("cannot read {}: {e}", tensor_path.display()))
    })?;
    let get = |name: &str| -> Result<&Tensor> {
        tensors.get(name).ok_or_else(|| {
            TrainError::Checkpoint(format!("{}: missing tensor {name}", tensor_path.display()))
        })
    };
    let epochs: Vec<u32> = get("epochs_done")?.to_vec1()?;
    if epochs != [json.epochs_done as u32] {
        return Err(TrainError::Checkpoint(format!(
            "{} and {} are from different epochs (an interrupted save?): delete both or train without --resume",
            tensor_path.display(),
            json_path.display()
        )));
    }
    let flat = |name: &str| -> Result<Vec<f32>> { Ok(get(name)?.flatten_all()?.to_vec1()?) };
    let weights = weights_from(&flat, "param", run)?;
    let network = Network::from_weights_with_aux(&weights, run.recipe.aux_classes())?;
    let (lr, beta1, beta2, epsilon) = json.adam;
    let mut adam = Adam::new(lr, &[]);
    (adam.beta1, adam.beta2, adam.epsilon, adam.step) = (beta1, beta2, epsilon, json.adam_step);
    let names = parameter_names(run.recipe.bidirectional, run.recipe.layers);
    for name in &names {
        adam.m.push(flat(&format!("adam.m.{name}"))?);
        adam.v.push(flat(&format!("adam.v.{name}"))?);
    }
    let average = match run.recipe.weight_average {
        Some(decay) => {
            let sums = names
                .iter()
                .map(|name| flat(&format!("average.{name}")))
                .collect::<Result<_>>()?;
            Some(WeightAverage { decay, sums })
        }
        None => None,
    };
    let recent = match run.recipe.epoch_average {
        Some(capacity) if json.recent_epochs.len() <= capacity => {
            let mut recent = RecentEpochs::new(capacity);
            for &epoch in &json.recent_epochs {
                let values = names
                    .iter()
                    .map(|name| flat(&format!("recent.{epoch}.{name}")))
                    .collect::<Result<_>>()?;
                recent.push(epoch, values);
            }
            Some(recent)
        }
        Some(_) => {
            return Err(TrainError::Checkpoint(format!(
                "{}: more recent epochs than the recipe averages",
                json_path.display()
            )))
        }
        None => None,
    };
    let best = match (json.best_epoch, json.best_val_accuracy) {
        (Some(epoch), Some(val_accuracy)) => Some(Best {
            epoch,
            val_accuracy,
            weights: weights_from(&flat, "best", run)?,
        }),
        _ => None,
    };
    Ok(TrainState {
        network,
        adam,
        average,
        recent,
        norm: NormStats {
            mean: flat("norm.mean")?,
            std: flat("norm.std")?,
        },
        epochs_done: json.epochs_done,
        bad_epochs: json.bad_epochs,
        best,
        history: json.history,
    })
}

fn check_identity(saved: &RunIdentity, now: &RunIdentity, path: &Path) -> Result<()> {
    let what = if saved.recipe != now.recipe {
        "recipe"
    } else if saved.seed != now.seed {
        "seed"
    } else if saved.data_fingerprint != now.data_fingerprint {
        "training or validation data"
    } else {
        return Ok(());
    };
    Err(TrainError::Checkpoint(format!(
        "{} was made by a run with a different {what}; --resume continues only the same run \
         (same options and data), or train with --force to start over",
        path.display()
    )))
}

/// Engine-layout weights from the `prefix.*` tensors (five, and three more for a bidirectional
/// run or for each stacked layer above the first).
fn weights_from(
    flat: &dyn Fn(&str) -> Result<Vec<f32>>,
    prefix: &str,
    run: &RunIdentity,
) -> Result<LstmWeights> {
    let get = |name: &str| flat(&format!("{prefix}.{name}"));
    let weight_ih = get(PARAMETER_NAMES[0])?;
    let hidden = run.recipe.hidden;
    let output_bias = get(PARAMETER_NAMES[4])?;
    let direction = |[ih, hh, bias]: [&str; 3]| -> Result<DirectionWeights> {
        Ok(DirectionWeights {
            weight_ih: get(ih)?,
            weight_hh: get(hh)?,
            bias_ih: get(bias)?,
            bias_hh: vec![0.0; 4 * hidden],
        })
    };
    let reverse = match run.recipe.bidirectional {
        true => Some(direction(REVERSE_PARAMETER_NAMES)?),
        false => None,
    };
    let upper_layers = UPPER_PARAMETER_NAMES[..run.recipe.layers - 1]
        .iter()
        .map(|&names| direction(names))
        .collect::<Result<_>>()?;
    Ok(LstmWeights {
        input: weight_ih.len() / (4 * hidden),
        hidden,
        classes: output_bias.len(),
        weight_ih,
        weight_hh: get(PARAMETER_NAMES[1])?,
        bias_ih: get(PARAMETER_NAMES[2])?,
        bias_hh: vec![0.0; 4 * hidden],
        output_weight: get(PARAMETER_NAMES[3])?,
        output_bias,
        reverse,
        upper_layers,
    })
}
