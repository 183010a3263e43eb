//! Trained weights to an engine [`Model`], with provenance: what recipe, data, seed and epochs
//! made it, how well it validated, and the caveats of its labels and licences.

use std::collections::HashSet;
use std::path::{Component, Path, PathBuf};

use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_core::features::FeatureConfig;
use mouthpiece_core::model::LstmWeights;
use mouthpiece_core::{Model, ModelError, ModelMetadata, ModelOutputs};
use serde_json::{json, Map, Value};

use crate::dataset::{DataSummary, NormStats};
use crate::recipe::Recipe;
use crate::trainer::{EpochMean, StopReason};

/// The note on models whose targets were made by the rule animator.
pub const RULE_LABELS_NOTE: &str = "labels are rule-animated from forced-aligned phones \
    (the rules of shared/reference/visemes.md), not hand animation";

/// The note on models that saw VCC2016 recordings.
pub const VCC2016_NOTE: &str = "trained on VCC2016 recordings, which their organisers released \
    for research (Edinburgh DataShare; no licence file came with the copy used): check those \
    terms before using or redistributing this model beyond research";

/// The credit LibriSpeech's licence (CC BY 4.0) asks of every model trained on it.
pub const LIBRISPEECH_CREDIT: &str = "trained on LibriSpeech recordings (Panayotov et al. 2015, \
    read audiobooks from LibriVox), CC BY 4.0: LibriSpeech (c) 2014 by Vassil Panayotov";

/// Everything about a finished run that goes into the model's metadata. Timings and thread
/// counts are left out on purpose: the same seed and data must give the same model bytes.
#[derive(Debug, Clone)]
pub struct RunSummary<'a> {
    /// The recipe trained with.
    pub recipe: &'a Recipe,
    /// The seed trained with.
    pub seed: u64,
    /// Rule-animator style of the phone labels.
    pub style: AnimatorStyle,
    /// What the model learned.
    pub outputs: ModelOutputs,
    /// The training data.
    pub train: &'a DataSummary,
    /// The validation data (chose the epoch).
    pub validation: &'a DataSummary,
    /// Epochs trained in all.
    pub epochs_run: usize,
    /// The best epoch: the one exported unless the recipe averages epochs.
    pub best_epoch: usize,
    /// Best per-step (100 Hz) validation accuracy of the network's forward pass.
    pub best_val_accuracy: f64,
    /// The mean of the last epochs, exported instead of the best epoch when the recipe says so.
    pub epoch_mean: Option<EpochMean>,
    /// Why training ended.
    pub stop: StopReason,
    /// The model fine-tuned from (`--init`), described.
    pub init: Option<String>,
    /// The teacher models of the soft targets (`--teacher`), described.
    pub teachers: Vec<String>,
}

/// The provenance map of a run.
pub fn provenance(run: &RunSummary<'_>) -> Map<String, Value> {
    let mut p = Map::new();
    p.insert(
        "description".into(),
        format!(
            "{} trained by mouthpiece-train {}",
            match run.outputs {
                ModelOutputs::Visemes => "LSTM lip-sync model",
                ModelOutputs::Phones => "LSTM phone model (the transcript aligner's acoustics)",
            },
            env!("CARGO_PKG_VERSION")
        )
        .into(),
    );
    p.insert(
        "recipe".into(),
        serde_json::to_value(run.recipe).expect("recipe serialises"),
    );
    p.insert("seed".into(), run.seed.into());
    p.insert("animator_style".into(), run.style.id().into());
    p.insert("data".into(), data_value(run.train));
    p.insert("validation_data".into(), data_value(run.validation));
    let accuracy = |a: f64| (a * 1e4).round() / 1e4;
    let mut training = json!({
        "epochs": run.epochs_run,
        "best_epoch": run.best_epoch,
        "best_validation_accuracy_100hz": accuracy(run.best_val_accuracy),
        "stopped": run.stop,
    });
    if let Some(mean) = &run.epoch_mean {
        training["exported_mean_of_epochs"] = json!([mean.epochs.0, mean.epochs.1]);
        training["mean_validation_accuracy_100hz"] = accuracy(mean.val_accuracy).into();
    }
    p.insert("training".into(), training);
    if let Some(init) = &run.init {
        p.insert("fine_tuned_from".into(), init.clone().into());
    }
    if !run.teachers.is_empty() {
        p.insert("teachers".into(), run.teachers.clone().into());
    }
    if let Some(note) = labels_note(run.train, run.validation) {
        p.insert("labels".into(), note.into());
    }
    let uses = |corpus: &str| {
        [run.train, run.validation]
            .iter()
            .any(|d| uses_corpus(d, corpus))
    };
    if uses("vcc2016") {
        p.insert("licence".into(), VCC2016_NOTE.into());
    }
    if uses("librispeech") {
        p.insert("credit".into(), LIBRISPEECH_CREDIT.into());
    }
    p
}

/// The summary of a data set without the per-file lists.
fn data_value(d: &DataSummary) -> Value {
    json!({
        "roots": corpus_names(&d.roots),
        "files": d.files,
        "minutes": (d.minutes * 100.0).round() / 100.0,
        "speakers": d.speakers,
        "label_kinds": d.label_kinds,
        "rejected_files": d.rejected.len(),
    })
}

/// How the metadata names corpus folders: by their own names (`vcc2016`), with as many parent
/// folders as tell two of them apart, never by a path of the machine that trained the model.
pub fn corpus_names(roots: &[PathBuf]) -> Vec<String> {
    let parts: Vec<Vec<String>> = roots.iter().map(|root| path_parts(root)).collect();
    let name = |p: &[String], k: usize| p[p.len().saturating_sub(k)..].join("/");
    let distinct = |k: usize| -> usize {
        let names: HashSet<String> = parts.iter().map(|p| name(p, k)).collect();
        names.len()
    };
    let wanted = parts.iter().collect::<HashSet<_>>().len();
    let deepest = parts.iter().map(Vec::len).max().unwrap_or(0);
    let k = (1..deepest)
        .find(|&k| distinct(k) == wanted)
        .unwrap_or(deepest);
    parts.iter().map(|p| name(p, k)).collect()
}

/// The folder names of `path`, made absolute (so that `.` has a name) where it exists.
fn path_parts(path: &Path) -> Vec<String> {
    let full = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    full.components()
        .filter_map(|c| match c {
            Component::Normal(part) => Some(part.to_string_lossy().into_owned()),
            _ => None,
        })
        .collect()
}

fn labels_note(train: &DataSummary, val: &DataSummary) -> Option<String> {
    let count = |kind: &str| {
        [train, val]
            .iter()
            .map(|d| d.label_kinds.get(kind).copied().unwrap_or(0))
            .sum::<usize>()
    };
    let rule = count("textgrid");
    let total: usize = [train, val]
        .iter()
        .map(|d| d.label_kinds.values().sum::<usize>())
        .sum();
    match (rule, total - rule) {
        (0, _) => None,
        (_, 0) => Some(RULE_LABELS_NOTE.to_string()),
        (r, h) => Some(format!(
            "{r} files' {RULE_LABELS_NOTE}; {h} files are viseme tracks made by hand or by other tools"
        )),
    }
}

/// Whether a corpus folder or a loaded recording's real folder names `corpus` (lower case): a
/// folder of links (`mouthpiece label`, `augment`) still credits the corpus its audio is from.
fn uses_corpus(d: &DataSummary, corpus: &str) -> bool {
    d.roots
        .iter()
        .chain(&d.audio_folders)
        .any(|r| r.to_string_lossy().to_ascii_lowercase().contains(corpus))
}

/// The engine model of trained weights: `features` is the configuration the features were
/// computed with (the default, or the `--init` model's).
pub fn export_model(
    weights: &LstmWeights,
    norm: &NormStats,
    features: &FeatureConfig,
    outputs: ModelOutputs,
    shift: usize,
    provenance: Map<String, Value>,
) -> Result<Model, ModelError> {
    let mut metadata = ModelMetadata::with_outputs(outputs, weights.hidden, shift);
    metadata.features = features.clone();
    metadata.bidirectional = weights.reverse.is_some();
    metadata.layers = weights.layers();
    metadata.provenance = provenance;
    Model::new(
        metadata,
        norm.mean.clone(),
        norm.std.clone(),
        weights.clone(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(roots: &[&str]) -> Vec<String> {
        corpus_names(&roots.iter().map(PathBuf::from).collect::<Vec<_>>())
    }

    fn provenance_of(train: &DataSummary) -> Map<String, Value> {
        provenance(&RunSummary {
            recipe: &Recipe::default_recipe(),
            seed: 1,
            style: AnimatorStyle::Default,
            outputs: ModelOutputs::Visemes,
            train,
            validation: &DataSummary::default(),
            epochs_run: 1,
            best_epoch: 1,
            best_val_accuracy: 0.5,
            epoch_mean: None,
            stop: StopReason::MaxEpochs,
            init: None,
            teachers: Vec::new(),
        })
    }

    #[test]
    fn the_corpora_the_audio_is_from_are_credited_through_folders_of_links() {
        let mut train = DataSummary {
            roots: vec!["/no/such/libri-phones".into()],
            ..DataSummary::default()
        };
        let p = provenance_of(&train);
        assert!(p.get("credit").is_none() && p.get("licence").is_none());
        // `mouthpiece label`'s folder links to the recordings of both corpora.
        train
            .audio_folders
            .insert("/no/such/LibriSpeech-voices/test-other/1688".into());
        train
            .audio_folders
            .insert("/no/such/vcc2016/train/SF1".into());
        let p = provenance_of(&train);
        assert_eq!(p["credit"], LIBRISPEECH_CREDIT);
        assert!(LIBRISPEECH_CREDIT.contains("LibriSpeech (c) 2014 by Vassil Panayotov"));
        assert_eq!(p["licence"], VCC2016_NOTE);
    }

    #[test]
    fn corpora_are_named_by_their_folders_not_by_machine_paths() {
        assert_eq!(names(&["/no/such/corpora/vcc2016"]), ["vcc2016"]);
        assert_eq!(
            names(&["/no/such/a/train", "/no/such/b/train", "/no/such/b/extra"]),
            ["a/train", "b/train", "b/extra"]
        );
        assert_eq!(names(&["/x/same", "/x/same"]), ["same", "same"]);
        let here = std::env::current_dir().unwrap();
        let own = here.file_name().unwrap().to_string_lossy().into_owned();
        assert_eq!(names(&["."]), [own]);
    }
}
