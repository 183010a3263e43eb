//! Reading and writing model files, with errors that say what does not match.

use std::collections::HashMap;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use super::{
    closed_lips_bias_in_range, layers_problem, DirectionWeights, LstmWeights, Model, ModelMetadata,
    ModelOutputs, MAX_CLOSED_LIPS_BIAS, MODEL_FORMAT, MODEL_FORMAT_VERSION,
};

const METADATA_KEY: &str = "mouthpiece";

/// Why a model file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file is not a safetensors container.
    #[error("not a safetensors file: {0}")]
    Container(String),
    /// The container has no Mouthpiece metadata.
    #[error("no Mouthpiece metadata (the safetensors header has no `{METADATA_KEY}` entry)")]
    MissingMetadata,
    /// The metadata is not valid JSON of a model.
    #[error("invalid metadata JSON: {0}")]
    Metadata(String),
    /// A format or version this build cannot read.
    #[error("unsupported model format {format:?} version {version} (this build reads {MODEL_FORMAT:?} version {MODEL_FORMAT_VERSION})")]
    Version {
        /// The file's format name.
        format: String,
        /// The file's format version.
        version: u32,
    },
    /// A tensor the model needs is absent.
    #[error("missing tensor `{0}`")]
    MissingTensor(String),
    /// A tensor is not 32-bit float.
    #[error("tensor `{name}` has dtype {dtype}, expected F32")]
    Dtype {
        /// The tensor.
        name: String,
        /// Its element type.
        dtype: String,
    },
    /// A tensor has the wrong shape.
    #[error("tensor `{name}` has shape {got:?}, expected {expected:?}")]
    Shape {
        /// The tensor.
        name: String,
        /// Its shape in the file.
        got: Vec<usize>,
        /// The shape the metadata implies.
        expected: Vec<usize>,
    },
    /// A tensor holds NaN or infinite values.
    #[error("tensor `{0}` contains NaN or infinite values")]
    NonFinite(String),
    /// A normalisation standard deviation is not positive.
    #[error("normalisation std must be positive (dimension {0})")]
    BadStd(usize),
    /// The tensors and the metadata disagree.
    #[error("inconsistent model: {0}")]
    Inconsistent(String),
}

impl Model {
    /// Parses a model file's bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ModelError> {
        let tensors =
            SafeTensors::deserialize(bytes).map_err(|e| ModelError::Container(e.to_string()))?;
        let (_, header) =
            SafeTensors::read_metadata(bytes).map_err(|e| ModelError::Container(e.to_string()))?;
        let json = header
            .metadata()
            .as_ref()
            .and_then(|m| m.get(METADATA_KEY))
            .ok_or(ModelError::MissingMetadata)?;
        let metadata = parse_metadata(json)?;
        let outputs = check_outputs(&metadata)?;
        check_layers(&metadata)?;
        let (f, h, c) = (metadata.features.dim(), metadata.hidden, outputs.classes());
        let read = |name: &str, shape: &[usize]| read_tensor(&tensors, name, shape);
        let directions = 1 + usize::from(metadata.bidirectional);
        let direction =
            |names: [String; 4], input: usize| -> Result<DirectionWeights, ModelError> {
                let [ih, hh, b_ih, b_hh] = names;
                Ok(DirectionWeights {
                    weight_ih: read(&ih, &[4 * h, input])?,
                    weight_hh: read(&hh, &[4 * h, h])?,
                    bias_ih: read(&b_ih, &[4 * h])?,
                    bias_hh: read(&b_hh, &[4 * h])?,
                })
            };
        let forward = direction(tensor_names("lstm", ""), f)?;
        let reverse = match metadata.bidirectional {
            true => Some(direction(tensor_names("lstm_reverse", ""), f)?),
            false => None,
        };
        let upper_layers = (1..metadata.layers)
            .map(|k| direction(tensor_names("lstm", &format!("_l{k}")), h))
            .collect::<Result<_, _>>()?;
        let weights = LstmWeights {
            input: f,
            hidden: h,
            classes: c,
            weight_ih: forward.weight_ih,
            weight_hh: forward.weight_hh,
            bias_ih: forward.bias_ih,
            bias_hh: forward.bias_hh,
            output_weight: read("output.weight", &[c, directions * h])?,
            output_bias: read("output.bias", &[c])?,
            reverse,
            upper_layers,
        };
        let norm_mean = read("norm.mean", &[f])?;
        let norm_std = read("norm.std", &[f])?;
        Model::new(metadata, norm_mean, norm_std, weights)
    }

    /// Serialises the model to safetensors bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let bytes: Vec<(String, Vec<u8>, Vec<usize>)> = self
            .tensors()
            .into_iter()
            .map(|(name, data, shape)| {
                (
                    name,
                    data.iter().flat_map(|x| x.to_le_bytes()).collect(),
                    shape,
                )
            })
            .collect();
        let views = bytes.iter().map(|(name, data, shape)| {
            let view = TensorView::new(Dtype::F32, shape.clone(), data)
                .expect("tensor sizes match their shapes by construction");
            (name.as_str(), view)
        });
        let json = serde_json::to_string(&self.metadata).expect("metadata serialises");
        let info = HashMap::from([(METADATA_KEY.to_string(), json)]);
        safetensors::serialize(views, Some(info)).expect("in-memory serialisation cannot fail")
    }

    /// The file's tensors: name, values and shape (the shape the metadata implies).
    fn tensors(&self) -> Vec<(String, &[f32], Vec<usize>)> {
        let w = &self.weights;
        let (f, h, c) = (w.input, w.hidden, w.classes);
        let mut parts = vec![
            ("norm.mean".to_string(), &self.norm_mean[..], vec![f]),
            ("norm.std".to_string(), &self.norm_std[..], vec![f]),
        ];
        let forward = [&w.weight_ih, &w.weight_hh, &w.bias_ih, &w.bias_hh];
        let mut layers = vec![(tensor_names("lstm", ""), forward, f)];
        if let Some(r) = &w.reverse {
            let reverse = [&r.weight_ih, &r.weight_hh, &r.bias_ih, &r.bias_hh];
            layers.push((tensor_names("lstm_reverse", ""), reverse, f));
        }
        for (k, l) in w.upper_layers.iter().enumerate() {
            let layer = [&l.weight_ih, &l.weight_hh, &l.bias_ih, &l.bias_hh];
            layers.push((tensor_names("lstm", &format!("_l{}", k + 1)), layer, h));
        }
        for (names, [ih, hh, b_ih, b_hh], input) in layers {
            let shapes = [vec![4 * h, input], vec![4 * h, h], vec![4 * h], vec![4 * h]];
            let values: [&[f32]; 4] = [ih, hh, b_ih, b_hh];
            parts.extend(
                names
                    .into_iter()
                    .zip(values)
                    .zip(shapes)
                    .map(|((n, v), s)| (n, v, s)),
            );
        }
        parts.push((
            "output.weight".to_string(),
            &w.output_weight,
            vec![c, w.directions() * h],
        ));
        parts.push(("output.bias".to_string(), &w.output_bias, vec![c]));
        parts
    }

    /// Checks the invariants the engine relies on.
    pub(super) fn validate(&self) -> Result<(), ModelError> {
        let m = &self.metadata;
        m.features
            .validate()
            .map_err(|e| ModelError::Inconsistent(format!("feature configuration: {e}")))?;
        let classes = check_outputs(m)?.classes();
        let w = &self.weights;
        if w.input != m.features.dim() || w.hidden != m.hidden || w.classes != classes {
            return Err(ModelError::Inconsistent(format!(
                "weights are for input {}, hidden {}, classes {}; metadata says {}, {}, {}",
                w.input,
                w.hidden,
                w.classes,
                m.features.dim(),
                m.hidden,
                classes
            )));
        }
        if m.bidirectional != w.reverse.is_some() {
            return Err(ModelError::Inconsistent(format!(
                "metadata says bidirectional: {}, the weights have {} direction(s)",
                m.bidirectional,
                w.directions()
            )));
        }
        check_layers(m)?;
        if w.layers() != m.layers {
            return Err(ModelError::Inconsistent(format!(
                "metadata says {} layer(s), the weights have {}",
                m.layers,
                w.layers()
            )));
        }
        check_closed_lips_bias(m.closed_lips_bias, m)?;
        check_lengths(self)?;
        if let Some(d) = self.norm_std.iter().position(|&s| s <= 0.0) {
            return Err(ModelError::BadStd(d));
        }
        Ok(())
    }
}

/// The four tensor names of a layer: `PREFIX.weight_ih SUFFIX`, `weight_hh`, `bias_ih`,
/// `bias_hh` (suffix `_lK` for stacked layer K, as PyTorch names them).
fn tensor_names(prefix: &str, suffix: &str) -> [String; 4] {
    ["weight_ih", "weight_hh", "bias_ih", "bias_hh"].map(|t| format!("{prefix}.{t}{suffix}"))
}

/// The layer count is one the engine runs ([`layers_problem`]).
/// Checked before any tensor is read, so a file cannot ask for a million layers.
fn check_layers(m: &ModelMetadata) -> Result<(), ModelError> {
    match layers_problem(m.layers, m.bidirectional) {
        Some(why) => Err(ModelError::Inconsistent(why)),
        None => Ok(()),
    }
}

/// Whether `bias` may be the closed-lips bias of the model `m` describes.
pub(super) fn check_closed_lips_bias(bias: f32, m: &ModelMetadata) -> Result<(), ModelError> {
    if !closed_lips_bias_in_range(bias) {
        return Err(ModelError::Inconsistent(format!(
            "closed_lips_bias {bias} is not within ±{MAX_CLOSED_LIPS_BIAS}"
        )));
    }
    if bias != 0.0 && m.outputs() != Some(ModelOutputs::Visemes) {
        return Err(ModelError::Inconsistent(format!(
            "closed_lips_bias {bias} on a model whose outputs are not visemes ({})",
            m.viseme_set
        )));
    }
    Ok(())
}

fn parse_metadata(json: &str) -> Result<ModelMetadata, ModelError> {
    #[derive(serde::Deserialize)]
    struct Header {
        format: String,
        format_version: u32,
    }
    let header: Header =
        serde_json::from_str(json).map_err(|e| ModelError::Metadata(e.to_string()))?;
    if header.format != MODEL_FORMAT || header.format_version != MODEL_FORMAT_VERSION {
        return Err(ModelError::Version {
            format: header.format,
            version: header.format_version,
        });
    }
    serde_json::from_str(json).map_err(|e| ModelError::Metadata(e.to_string()))
}

/// The outputs the metadata declares, checked against their names.
fn check_outputs(m: &ModelMetadata) -> Result<ModelOutputs, ModelError> {
    let Some(outputs) = m.outputs() else {
        return Err(ModelError::Inconsistent(format!(
            "unknown output set {:?} (this build reads {:?} and {:?})",
            m.viseme_set,
            ModelOutputs::Visemes.set_id(),
            ModelOutputs::Phones.set_id()
        )));
    };
    let expected = outputs.names();
    if m.visemes != expected {
        return Err(ModelError::Inconsistent(format!(
            "outputs of a {} model must be {expected:?}, the model has {:?}",
            m.viseme_set, m.visemes
        )));
    }
    Ok(outputs)
}

fn check_lengths(model: &Model) -> Result<(), ModelError> {
    for (name, data, shape) in model.tensors() {
        let len: usize = shape.iter().product();
        if data.len() != len {
            return Err(ModelError::Inconsistent(format!(
                "tensor `{name}` has {} values, expected {len}",
                data.len()
            )));
        }
        if data.iter().any(|x| !x.is_finite()) {
            return Err(ModelError::NonFinite(name.to_string()));
        }
    }
    Ok(())
}

fn read_tensor(
    tensors: &SafeTensors<'_>,
    name: &str,
    expected: &[usize],
) -> Result<Vec<f32>, ModelError> {
    let view = tensors
        .tensor(name)
        .map_err(|_| ModelError::MissingTensor(name.to_string()))?;
    if view.dtype() != Dtype::F32 {
        return Err(ModelError::Dtype {
            name: name.to_string(),
            dtype: format!("{:?}", view.dtype()),
        });
    }
    if view.shape() != expected {
        return Err(ModelError::Shape {
            name: name.to_string(),
            got: view.shape().to_vec(),
            expected: expected.to_vec(),
        });
    }
    Ok(view
        .data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::MAX_LAYERS;

    fn with_tensor(model: &Model, name: &str, data: Vec<f32>, shape: Vec<usize>) -> Vec<u8> {
        let original = model.to_bytes();
        let parsed = SafeTensors::deserialize(&original).unwrap();
        let bytes: Vec<(String, Vec<u8>, Vec<usize>)> = parsed
            .tensors()
            .into_iter()
            .map(|(n, v)| {
                if n == name {
                    let raw = data.iter().flat_map(|x| x.to_le_bytes()).collect();
                    (n, raw, shape.clone())
                } else {
                    (n, v.data().to_vec(), v.shape().to_vec())
                }
            })
            .collect();
        let views = bytes.iter().map(|(n, d, s)| {
            (
                n.clone(),
                TensorView::new(Dtype::F32, s.clone(), d).unwrap(),
            )
        });
        let json = serde_json::to_string(model.metadata()).unwrap();
        let info = HashMap::from([(METADATA_KEY.to_string(), json)]);
        safetensors::serialize(views, Some(info)).unwrap()
    }

    /// The message `model`'s file is refused with when it is read back after `edit` of its
    /// metadata.
    fn refusal(mut model: Model, edit: impl FnOnce(&mut ModelMetadata)) -> String {
        edit(model.metadata_mut());
        match Model::from_bytes(&model.to_bytes()) {
            Ok(_) => panic!("a model that should be refused was read back"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn round_trip_preserves_everything() {
        let model = Model::seeded(16, 6, 3);
        let back = Model::from_bytes(&model.to_bytes()).unwrap();
        assert_eq!(back.metadata(), model.metadata());
        assert_eq!(back.weights(), model.weights());
        assert_eq!(back.norm_std(), model.norm_std());
    }

    #[test]
    fn bidirectional_models_round_trip_and_say_so() {
        let model = Model::seeded_offline(16, 3);
        let bytes = model.to_bytes();
        let back = Model::from_bytes(&bytes).unwrap();
        assert!(back.is_offline());
        assert_eq!(back.weights(), model.weights());
        // Unidirectional files do not mention the field, so older files read the same.
        assert!(
            !String::from_utf8_lossy(&Model::seeded(16, 6, 3).to_bytes()).contains("bidirectional")
        );
        // A file that claims two directions but lacks the second is refused by name.
        let mut meta = Model::seeded(16, 0, 3).metadata().clone();
        meta.bidirectional = true;
        let seeded = Model::seeded(16, 0, 3);
        let err = Model::new(
            meta,
            seeded.norm_mean().to_vec(),
            seeded.norm_std().to_vec(),
            seeded.weights().clone(),
        )
        .unwrap_err();
        assert!(err.to_string().contains("bidirectional"), "{err}");
    }

    fn stacked(layers: usize) -> Model {
        Model::seeded_layers(16, 6, layers, 3)
    }

    #[test]
    fn stacked_layers_round_trip_and_are_checked() {
        let model = stacked(3);
        let back = Model::from_bytes(&model.to_bytes()).unwrap();
        assert_eq!(back.metadata().layers, 3);
        assert_eq!(back.weights(), model.weights());
        // Single-layer files do not mention the field, so older files read the same.
        assert!(!String::from_utf8_lossy(&Model::seeded(16, 6, 3).to_bytes()).contains("layers"));
        for bad in [0, MAX_LAYERS + 1, usize::MAX] {
            let err = refusal(stacked(2), |m| m.layers = bad);
            assert!(
                err.contains(&format!("layers {bad} is not within")),
                "{err}"
            );
        }
        // More layers claimed than stored: the first missing tensor is named.
        let err = refusal(stacked(2), |m| m.layers = 3);
        assert!(err.contains("lstm.weight_ih_l2"), "{err}");
        // A layer's input is the hidden state below it, and its shape is checked as such.
        let model = stacked(2);
        let bytes = with_tensor(
            &model,
            "lstm.weight_ih_l1",
            vec![0.0; 64 * 28],
            vec![64, 28],
        );
        let err = Model::from_bytes(&bytes).unwrap_err().to_string();
        assert!(
            err.contains("lstm.weight_ih_l1") && err.contains("[64, 16]"),
            "{err}"
        );
        let err = refusal(Model::seeded_offline(16, 3), |m| m.layers = 2);
        assert!(err.contains("bidirectional model has one layer"), "{err}");
        let single = Model::seeded(16, 6, 3);
        let mut meta = single.metadata().clone();
        meta.layers = 2;
        let parts = (single.norm_mean().to_vec(), single.norm_std().to_vec());
        let err = Model::new(meta, parts.0, parts.1, single.weights().clone()).unwrap_err();
        assert!(
            err.to_string().contains("2 layer(s), the weights have 1"),
            "{err}"
        );
    }

    #[test]
    fn phone_models_round_trip_with_their_classes() {
        let model = Model::seeded_with_outputs(ModelOutputs::Phones, 16, 10, 3);
        let back = Model::from_bytes(&model.to_bytes()).unwrap();
        assert_eq!(back.outputs(), ModelOutputs::Phones);
        assert_eq!(back.weights().classes, crate::phones::PHONE_CLASSES.len());
        assert_eq!(back.metadata(), model.metadata());
    }

    #[test]
    fn a_closed_lips_bias_round_trips_and_is_checked() {
        let mut model = Model::seeded(16, 6, 3);
        assert!(!String::from_utf8_lossy(&model.to_bytes()).contains("closed_lips_bias"));
        model.metadata_mut().closed_lips_bias = 1.0;
        let back = Model::from_bytes(&model.to_bytes()).unwrap();
        assert_eq!(back.metadata().closed_lips_bias, 1.0);
        for bad in [6.0, -6.0] {
            let err = refusal(Model::seeded(16, 6, 3), |m| m.closed_lips_bias = bad);
            assert!(err.contains("closed_lips_bias"), "{err}");
        }
        let seeded = Model::seeded(16, 6, 3);
        let mut meta = seeded.metadata().clone();
        meta.closed_lips_bias = f32::NAN;
        let parts = (seeded.norm_mean().to_vec(), seeded.norm_std().to_vec());
        let err = Model::new(meta, parts.0, parts.1, seeded.weights().clone()).unwrap_err();
        assert!(err.to_string().contains("closed_lips_bias"), "{err}");
        let phones = Model::seeded_with_outputs(ModelOutputs::Phones, 16, 6, 3);
        let err = refusal(phones.clone(), |m| m.closed_lips_bias = 1.0);
        assert!(err.contains("not visemes"), "{err}");
        let mut phones = phones;
        assert!(phones.set_closed_lips_bias(1.0).is_err());
        assert!(model.set_closed_lips_bias(f32::INFINITY).is_err());
        model.set_closed_lips_bias(-0.5).unwrap();
        assert_eq!(model.metadata().closed_lips_bias, -0.5);
    }

    #[test]
    fn unknown_output_sets_and_names_are_refused() {
        let err = refusal(Model::seeded(16, 6, 3), |m| m.viseme_set = "ipa".into());
        assert!(
            err.contains("\"ipa\"") && err.contains("arpabet40"),
            "{err}"
        );
        let phones = Model::seeded_with_outputs(ModelOutputs::Phones, 16, 6, 3);
        let err = refusal(phones, |m| m.visemes[1] = "AX".into());
        assert!(err.contains("AX"), "{err}");
    }

    #[test]
    fn garbage_is_not_a_model() {
        let err = Model::from_bytes(b"RIFF....WAVEfmt ").unwrap_err();
        assert!(matches!(err, ModelError::Container(_)), "{err}");
    }

    #[test]
    fn wrong_shape_is_named() {
        let model = Model::seeded(16, 6, 3);
        let bytes = with_tensor(&model, "output.bias", vec![0.0; 9], vec![9]);
        let err = Model::from_bytes(&bytes).unwrap_err().to_string();
        assert!(
            err.contains("output.bias") && err.contains("[9]") && err.contains("[12]"),
            "{err}"
        );
    }

    #[test]
    fn non_finite_weights_are_refused() {
        let model = Model::seeded(16, 6, 3);
        let mut bias = model.weights().output_bias.clone();
        bias[3] = f32::NAN;
        let err =
            Model::from_bytes(&with_tensor(&model, "output.bias", bias, vec![12])).unwrap_err();
        assert!(
            matches!(err, ModelError::NonFinite(ref n) if n == "output.bias"),
            "{err}"
        );
    }

    #[test]
    fn other_versions_are_refused() {
        let err = refusal(Model::seeded(16, 6, 3), |m| m.format_version = 99);
        assert!(err.contains("version 99"), "{err}");
    }

    #[test]
    fn metadata_that_disagrees_with_weights_is_refused() {
        let err = refusal(Model::seeded(16, 6, 3), |m| m.hidden = 17);
        assert!(err.contains("lstm.weight_ih"), "{err}");
    }

    #[test]
    fn safetensors_without_our_metadata_is_refused() {
        let data = [0u8; 4];
        let view = TensorView::new(Dtype::F32, vec![1], &data).unwrap();
        let bytes = safetensors::serialize([("x", view)], None).unwrap();
        assert!(matches!(
            Model::from_bytes(&bytes),
            Err(ModelError::MissingMetadata)
        ));
    }
}
