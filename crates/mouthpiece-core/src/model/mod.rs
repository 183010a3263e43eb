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
//! | `output.weight` | `[C, H]` | hidden state to output logits (`[C, 2H]` if bidirectional) |
//! | `output.bias` | `[C]` | |
//! | `lstm_reverse.weight_ih`, `lstm_reverse.weight_hh`, `lstm_reverse.bias_ih`, `lstm_reverse.bias_hh` | as `lstm.*` | the backward direction, only in a bidirectional model |
//! | `lstm.weight_ih_lK`, `lstm.weight_hh_lK`, `lstm.bias_ih_lK`, `lstm.bias_hh_lK` | `[4H, H]`, `[4H, H]`, `[4H]`, `[4H]` | layer K = 1, 2, … stacked above the first (PyTorch's names), only in a model with `layers` > 1 |
//!
//! A *bidirectional* model (`bidirectional: true` in the metadata, shift 0) also reads each
//! recording from its end: it needs the whole file, so it is an offline model for `sync`, which
//! runs it through [`crate::posteriors`]; the streaming engine refuses it.
//!
//! A model's outputs are the 12 visemes (`viseme_set` `ch12`: the engine's models) or the 40
//! phone classes of [`PHONE_CLASSES`] (`viseme_set` [`PHONE_SET_ID`]: the acoustic model of the
//! transcript aligner, read through [`crate::posteriors`]); [`ModelOutputs`] tells them apart.

mod file;
pub mod lstm;

pub use file::ModelError;
pub use lstm::{DirectionWeights, Lstm, LstmState, LstmWeights};

use std::sync::{Arc, OnceLock};

use serde::{Deserialize, Serialize};

use crate::features::FeatureConfig;
use crate::phones::PHONE_CLASSES;
use crate::viseme::{Viseme, VisemeSet, NUM_VISEMES};

/// The value of [`ModelMetadata::format`].
pub const MODEL_FORMAT: &str = "mouthpiece-model";
/// The model-file version this build reads and writes.
pub const MODEL_FORMAT_VERSION: u32 = 1;

/// The most stacked layers a model may have ([`ModelMetadata::layers`]).
pub const MAX_LAYERS: usize = 4;

/// Why the engine cannot run `layers` stacked layers, if it cannot: it runs 1 to
/// [`MAX_LAYERS`], and a bidirectional (offline) model has one. The model file, the training
/// recipe and the trainer's network all ask this.
pub fn layers_problem(layers: usize, bidirectional: bool) -> Option<String> {
    if !(1..=MAX_LAYERS).contains(&layers) {
        return Some(format!("layers {layers} is not within 1 to {MAX_LAYERS}"));
    }
    (bidirectional && layers > 1)
        .then(|| format!("a bidirectional model has one layer, not {layers}"))
}

/// The largest [`ModelMetadata::closed_lips_bias`] a model may carry: e^5 ≈ 150 times M's
/// probability already shows closed lips almost wherever the model gives them a few percent.
pub const MAX_CLOSED_LIPS_BIAS: f32 = 5.0;

/// Whether `bias` may be a [`ModelMetadata::closed_lips_bias`]: within ±[`MAX_CLOSED_LIPS_BIAS`]
/// (not NaN). The model file, the recipes and the command line all ask this.
pub fn closed_lips_bias_in_range(bias: f32) -> bool {
    bias.abs() <= MAX_CLOSED_LIPS_BIAS
}

/// The `viseme_set` of a phone model: silence and CMUdict's 39 phones ([`PHONE_CLASSES`]).
pub const PHONE_SET_ID: &str = "arpabet40";

/// What a model's outputs are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelOutputs {
    /// The 12 visemes, in [`Viseme::ALL`] order: a model the engine runs.
    Visemes,
    /// The phone classes of [`PHONE_CLASSES`]: a model for [`crate::posteriors`].
    Phones,
}

impl ModelOutputs {
    /// The output names, in order.
    pub fn names(self) -> Vec<&'static str> {
        match self {
            ModelOutputs::Visemes => Viseme::ALL.iter().map(|v| v.name()).collect(),
            ModelOutputs::Phones => PHONE_CLASSES.to_vec(),
        }
    }

    /// Number of outputs.
    pub fn classes(self) -> usize {
        match self {
            ModelOutputs::Visemes => NUM_VISEMES,
            ModelOutputs::Phones => PHONE_CLASSES.len(),
        }
    }

    /// The `viseme_set` id that marks these outputs in a model file.
    pub fn set_id(self) -> &'static str {
        match self {
            ModelOutputs::Visemes => VisemeSet::Ch12.id(),
            ModelOutputs::Phones => PHONE_SET_ID,
        }
    }
}

/// Everything about a model except its tensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelMetadata {
    /// The format name, [`MODEL_FORMAT`].
    pub format: String,
    /// The format version, [`MODEL_FORMAT_VERSION`].
    pub format_version: u32,
    /// The feature pipeline the model was trained on; the engine runs exactly this.
    pub features: FeatureConfig,
    /// The output set (`ch12`, or [`PHONE_SET_ID`] for a phone model) and the output names in
    /// order.
    pub viseme_set: String,
    /// The output names, in output order.
    pub visemes: Vec<String>,
    /// LSTM hidden size (the paper: 200).
    pub hidden: usize,
    /// Temporal shift d in 10 ms steps: after feature frame t the model outputs the viseme of
    /// step t − d (the paper: 6).
    pub shift: usize,
    /// Whether the LSTM also runs backwards over the recording (an offline model); absent in
    /// the files of unidirectional models.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub bidirectional: bool,
    /// Stacked LSTM layers, 1 to [`MAX_LAYERS`] (the paper: 1); only a unidirectional model
    /// stacks. Absent in the files of single-layer models.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub layers: usize,
    /// Added to the log-probability of closed lips (M) in the engine's decision, never to the
    /// probabilities the model reports: e^b times M's probability competes with the other
    /// classes (see [`crate::decision::Decision`]). A viseme model's recipe chooses it; absent
    /// (0) in the files of models without one and of phone models.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub closed_lips_bias: f32,
    /// Where the model came from: recipe, data, seed, licences of the data.
    #[serde(default)]
    pub provenance: serde_json::Map<String, serde_json::Value>,
}

impl ModelMetadata {
    /// Metadata for a native 12-viseme model with the default feature pipeline.
    pub fn new(hidden: usize, shift: usize) -> Self {
        Self::with_outputs(ModelOutputs::Visemes, hidden, shift)
    }

    /// Metadata for a model with `outputs` and the default feature pipeline.
    pub fn with_outputs(outputs: ModelOutputs, hidden: usize, shift: usize) -> Self {
        ModelMetadata {
            format: MODEL_FORMAT.to_string(),
            format_version: MODEL_FORMAT_VERSION,
            features: FeatureConfig::default(),
            viseme_set: outputs.set_id().to_string(),
            visemes: outputs.names().iter().map(|n| n.to_string()).collect(),
            hidden,
            shift,
            bidirectional: false,
            layers: 1,
            closed_lips_bias: 0.0,
            provenance: Default::default(),
        }
    }

    /// What the outputs are, by `viseme_set`; `None` for a set this build does not know.
    pub fn outputs(&self) -> Option<ModelOutputs> {
        [ModelOutputs::Visemes, ModelOutputs::Phones]
            .into_iter()
            .find(|o| o.set_id() == self.viseme_set)
    }
}

fn is_zero(x: &f32) -> bool {
    *x == 0.0
}

fn one() -> usize {
    1
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

/// A loaded, validated model.
#[derive(Debug, Clone)]
pub struct Model {
    metadata: ModelMetadata,
    norm_mean: Vec<f32>,
    norm_std: Vec<f32>,
    weights: LstmWeights,
    /// The weights fused for inference, once, on first use; shared by every stream and file
    /// the model runs.
    lstm: OnceLock<Arc<Lstm>>,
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
            lstm: OnceLock::new(),
        };
        model.validate()?;
        Ok(model)
    }

    /// A model with seeded random weights and identity normalisation: it runs, but predicts
    /// nothing meaningful. Tests use it; the binary never presents it as a real model.
    pub fn seeded(hidden: usize, shift: usize, seed: u64) -> Self {
        Self::seeded_with_outputs(ModelOutputs::Visemes, hidden, shift, seed)
    }

    /// [`Model::seeded`] with other outputs.
    pub fn seeded_with_outputs(
        outputs: ModelOutputs,
        hidden: usize,
        shift: usize,
        seed: u64,
    ) -> Self {
        let metadata = ModelMetadata::with_outputs(outputs, hidden, shift);
        let dim = metadata.features.dim();
        let weights = LstmWeights::seeded(dim, hidden, outputs.classes(), seed);
        let mut model = Model::new(metadata, vec![0.0; dim], vec![1.0; dim], weights)
            .expect("seeded model is valid by construction");
        model.metadata.provenance.insert(
            "description".into(),
            format!("untrained, seeded random weights (seed {seed})").into(),
        );
        model
    }

    /// [`Model::seeded`] with `layers` stacked LSTM layers.
    pub fn seeded_layers(hidden: usize, shift: usize, layers: usize, seed: u64) -> Self {
        let mut model = Self::seeded(hidden, shift, seed);
        let input = model.weights.input;
        model.weights = LstmWeights::seeded_layers(input, hidden, NUM_VISEMES, layers, seed);
        model.metadata.layers = layers;
        model
            .validate()
            .expect("seeded model is valid by construction");
        model
    }

    /// A bidirectional (offline) 12-viseme model with seeded random weights, for tests.
    pub fn seeded_offline(hidden: usize, seed: u64) -> Self {
        let mut metadata = ModelMetadata::new(hidden, 0);
        metadata.bidirectional = true;
        let dim = metadata.features.dim();
        let weights = LstmWeights::seeded_bidirectional(dim, hidden, NUM_VISEMES, seed);
        Model::new(metadata, vec![0.0; dim], vec![1.0; dim], weights)
            .expect("seeded model is valid by construction")
    }

    /// Everything about the model but its tensors.
    pub fn metadata(&self) -> &ModelMetadata {
        &self.metadata
    }

    /// Decides with `bias` as the closed-lips bias instead of the file's, or says why not (not
    /// within ±[`MAX_CLOSED_LIPS_BIAS`], or not a viseme model).
    pub fn set_closed_lips_bias(&mut self, bias: f32) -> Result<(), ModelError> {
        file::check_closed_lips_bias(bias, &self.metadata)?;
        self.metadata.closed_lips_bias = bias;
        Ok(())
    }

    /// The metadata, to amend (provenance, when exporting).
    pub fn metadata_mut(&mut self) -> &mut ModelMetadata {
        &mut self.metadata
    }

    /// The LSTM and output layer.
    pub fn weights(&self) -> &LstmWeights {
        &self.weights
    }

    /// The inference form of [`Model::weights`].
    pub fn lstm(&self) -> &Arc<Lstm> {
        self.lstm.get_or_init(|| Arc::new(Lstm::new(&self.weights)))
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

    /// Whether this is an offline (bidirectional) model, which needs the whole recording: the
    /// streaming engine cannot run it; [`crate::sync_samples`] and [`crate::posteriors`] can.
    pub fn is_offline(&self) -> bool {
        self.metadata.bidirectional
    }

    /// What the outputs are (validated when the model was built).
    pub fn outputs(&self) -> ModelOutputs {
        self.metadata
            .outputs()
            .expect("validated models have a known output set")
    }

    /// Algorithmic latency in milliseconds: feature lookahead + temporal shift + the 100 Hz
    /// noise filter's lookahead (the paper: 33 + 60 + 30 ≈ 123 ms). Meaningless for an offline
    /// model, which waits for the end of the recording.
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
