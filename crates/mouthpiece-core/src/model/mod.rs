//! Model files: metadata, normalisation statistics and LSTM weights.
//!
//! A model file is a [safetensors](https://github.com/huggingface/safetensors) file. Its header's
//! `__metadata__` holds one key, `mouthpiece`, whose value is the JSON of [`ModelMetadata`]. The
//! tensors (all `F32`, little-endian):
//!
//! | name | shape | meaning |
//! |---|---|---|
//! | `norm.mean`, `norm.std` | `[F]` | per-dimension feature normalisation, `(x − mean) / std` |
//! | `lstm.weight_ih` | `[4H, F]` | input weights, gates i, f, g, o (PyTorch order) |
//! | `lstm.weight_hh` | `[4H, H]` | recurrent weights |
//! | `lstm.bias_ih`, `lstm.bias_hh` | `[4H]` | biases |
//! | `output.weight` | `[C, H]` | hidden state to viseme logits |
//! | `output.bias` | `[C]` | |

mod file;
pub mod lstm;

pub use file::ModelError;
pub use lstm::{Lstm, LstmState, LstmWeights};

use serde::{Deserialize, Serialize};

use crate::features::FeatureConfig;
use crate::viseme::{Viseme, VisemeSet, NUM_VISEMES};

/// The value of [`ModelMetadata::format`].
pub const MODEL_FORMAT: &str = "mouthpiece-model";
/// The model-file version this build reads and writes.
pub const MODEL_FORMAT_VERSION: u32 = 1;

/// Everything about a model except its tensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelMetadata {
    /// The format name, [`MODEL_FORMAT`].
    pub format: String,
    /// The format version, [`MODEL_FORMAT_VERSION`].
    pub format_version: u32,
    /// The feature pipeline the model was trained on; the engine runs exactly this.
    pub features: FeatureConfig,
    /// The viseme set of the outputs (`ch12`) and the output names in order.
    pub viseme_set: String,
    /// The output names, in output order.
    pub visemes: Vec<String>,
    /// LSTM hidden size (the paper: 200).
    pub hidden: usize,
    /// Temporal shift d in 10 ms steps: after feature frame t the model outputs the viseme of
    /// step t − d (the paper: 6).
    pub shift: usize,
    /// Where the model came from: recipe, data, seed, licences of the data.
    #[serde(default)]
    pub provenance: serde_json::Map<String, serde_json::Value>,
}

impl ModelMetadata {
    /// Metadata for a native 12-viseme model with the default feature pipeline.
    pub fn new(hidden: usize, shift: usize) -> Self {
        ModelMetadata {
            format: MODEL_FORMAT.to_string(),
            format_version: MODEL_FORMAT_VERSION,
            features: FeatureConfig::default(),
            viseme_set: VisemeSet::Ch12.id().to_string(),
            visemes: Viseme::ALL.iter().map(|v| v.name().to_string()).collect(),
            hidden,
            shift,
            provenance: Default::default(),
        }
    }
}

/// A loaded, validated model.
#[derive(Debug, Clone)]
pub struct Model {
    metadata: ModelMetadata,
    norm_mean: Vec<f32>,
    norm_std: Vec<f32>,
    weights: LstmWeights,
}

impl Model {
    /// Assembles and validates a model from its parts.
    pub fn new(
        metadata: ModelMetadata,
        norm_mean: Vec<f32>,
        norm_std: Vec<f32>,
        weights: LstmWeights,
    ) -> Result<Self, ModelError> {
        let model = Model {
            metadata,
            norm_mean,
            norm_std,
            weights,
        };
        model.validate()?;
        Ok(model)
    }

    /// A model with seeded random weights and identity normalisation: it runs, but predicts
    /// nothing meaningful. Tests use it; the binary never presents it as a real model.
    pub fn seeded(hidden: usize, shift: usize, seed: u64) -> Self {
        let metadata = ModelMetadata::new(hidden, shift);
        let dim = metadata.features.dim();
        let weights = LstmWeights::seeded(dim, hidden, NUM_VISEMES, seed);
        let mut model = Model::new(metadata, vec![0.0; dim], vec![1.0; dim], weights)
            .expect("seeded model is valid by construction");
        model.metadata.provenance.insert(
            "description".into(),
            format!("untrained, seeded random weights (seed {seed})").into(),
        );
        model
    }

    /// Everything about the model but its tensors.
    pub fn metadata(&self) -> &ModelMetadata {
        &self.metadata
    }

    /// The metadata, to amend (provenance, when exporting).
    pub fn metadata_mut(&mut self) -> &mut ModelMetadata {
        &mut self.metadata
    }

    /// The LSTM and output layer.
    pub fn weights(&self) -> &LstmWeights {
        &self.weights
    }

    /// Feature normalisation means, one per dimension.
    pub fn norm_mean(&self) -> &[f32] {
        &self.norm_mean
    }

    /// Feature normalisation standard deviations, one per dimension.
    pub fn norm_std(&self) -> &[f32] {
        &self.norm_std
    }

    /// Temporal shift d in 10 ms steps.
    pub fn shift(&self) -> usize {
        self.metadata.shift
    }

    /// Algorithmic latency in milliseconds: feature lookahead + temporal shift + the 100 Hz
    /// noise filter's lookahead (the paper: 33 + 60 + 30 ≈ 123 ms).
    pub fn latency_ms(&self) -> f64 {
        let step_ms = self.step_ms();
        self.metadata.features.lookahead_ms()
            + (self.shift() + crate::filter::NOISE_FILTER_LOOKAHEAD) as f64 * step_ms
    }

    /// Duration of one model step (the feature hop), in milliseconds.
    pub fn step_ms(&self) -> f64 {
        let f = &self.metadata.features;
        1000.0 * f.hop as f64 / f.sample_rate as f64
    }
}
