//! `mouthpiece info`: what a model is and how much latency it adds.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Args;
use mouthpiece_core::filter::NOISE_FILTER_LOOKAHEAD;
use serde_json::{Map, Value};

use mouthpiece_core::{Model, ModelOutputs};

use crate::model_source::{describe_source, load_model, load_phone_models, read_model_file};

#[derive(Args)]
#[command(after_help = crate::help!(
    "mouthpiece info                      the built-in live model: data, recipe, latency, licence",
    "mouthpiece info --phones             the built-in phone models (sync recognises with them)",
    "mouthpiece info -m my.safetensors --json"
))]
pub struct InfoArgs {
    /// Model file, lip-sync or phones (default: the built-in live model).
    #[arg(long, short = 'm')]
    model: Option<PathBuf>,
    /// The built-in phone models: what `sync` and `rhubarb` recognise phones with unless told
    /// otherwise, and what transcript mode aligns scripts with.
    #[arg(long, conflicts_with = "model")]
    phones: bool,
    /// Print everything as JSON, the provenance as the model file stores it (with --phones, a
    /// list, one entry per model).
    #[arg(long)]
    json: bool,
}

pub fn run(args: InfoArgs) -> Result<ExitCode> {
    if !args.phones {
        let model = match &args.model {
            Some(path) => read_model_file(path)?,
            None => load_model(None)?,
        };
        let source = describe_source(args.model.as_deref());
        return print(&describe(&model, &source, args.json)?);
    }
    let models = load_phone_models(&[])?;
    let sources: Vec<String> = (1..=models.len())
        .map(|k| format!("built-in phone model {k} of {}", models.len()))
        .collect();
    if args.json {
        let list: Vec<Value> = models
            .iter()
            .zip(&sources)
            .map(|(model, source)| json_of(model, source))
            .collect();
        return print(&format!("{}\n", serde_json::to_string_pretty(&list)?));
    }
    let reports: Result<Vec<String>> = models
        .iter()
        .zip(&sources)
        .map(|(model, source)| describe(model, source, false))
        .collect();
    print(&reports?.join("\n"))
}

/// The model as JSON: where it came from, its kind, its metadata, its latency.
fn json_of(model: &Model, source: &str) -> Value {
    let meta = model.metadata();
    let latency = match kind(model) {
        "live" => serde_json::json!({
            "total": model.latency_ms(),
            "feature_lookahead": meta.features.lookahead_ms(),
            "temporal_shift": meta.shift as f64 * model.step_ms(),
            "noise_filter": NOISE_FILTER_LOOKAHEAD as f64 * model.step_ms(),
        }),
        _ => Value::Null,
    };
    serde_json::json!({
        "source": source,
        "kind": kind(model),
        "metadata": meta,
        "latency_ms": latency,
    })
}

/// The report `info` prints about `model` (as JSON with `json`).
fn describe(model: &Model, source: &str, json: bool) -> Result<String> {
    if json {
        return Ok(format!(
            "{}\n",
            serde_json::to_string_pretty(&json_of(model, source))?
        ));
    }
    let meta = model.metadata();
    let features = &meta.features;
    let lookahead = features.lookahead_ms();
    let shift_ms = meta.shift as f64 * model.step_ms();
    let filter_ms = NOISE_FILTER_LOOKAHEAD as f64 * model.step_ms();
    let mut out = String::new();
    writeln!(out, "model:        {source}")?;
    writeln!(out, "kind:         {}", kind_line(model))?;
    writeln!(
        out,
        "format:       {} v{}",
        meta.format, meta.format_version
    )?;
    let classes = match kind(model) {
        "phones" => "phones:",
        _ => "visemes:",
    };
    writeln!(
        out,
        "{classes:<14}{} ({})",
        meta.viseme_set,
        meta.visemes.join(" ")
    )?;
    writeln!(
        out,
        "network:      {}LSTM, {} inputs, {} hidden, shift d = {} steps",
        match (meta.bidirectional, meta.layers) {
            (true, _) => "bidirectional ".to_string(),
            (false, 1) => String::new(),
            (false, n) => format!("{n}-layer "),
        },
        features.dim(),
        meta.hidden,
        meta.shift
    )?;
    if meta.closed_lips_bias != 0.0 {
        writeln!(
            out,
            "decision:     closed lips (M) {:.1}-fold as likely as the network says (bias {})",
            meta.closed_lips_bias.exp(),
            meta.closed_lips_bias
        )?;
    }
    writeln!(
        out,
        "features:     {} Hz, {} ms window, {} ms hop, {} MFCC + log energy + deltas",
        features.sample_rate,
        1000 * features.window / features.sample_rate as usize,
        1000 * features.hop / features.sample_rate as usize,
        features.n_mfcc
    )?;
    if model.is_offline() {
        writeln!(
            out,
            "latency:      none to speak of: it reads each whole file before the first frame"
        )?;
    } else {
        writeln!(
            out,
            "latency:      {:.1} ms algorithmic = {lookahead:.1} feature lookahead + {shift_ms:.1} \
             temporal shift + {filter_ms:.1} noise filter",
            model.latency_ms()
        )?;
        writeln!(out, "              (delay the audio by this much, plus processing and buffering, to keep lips in sync)")?;
    }
    write_provenance(&mut out, &meta.provenance)?;
    Ok(out)
}

/// `live`, `offline` or `phones`, as `--json` reports it.
fn kind(model: &Model) -> &'static str {
    match (model.outputs(), model.is_offline()) {
        (ModelOutputs::Phones, _) => "phones",
        (ModelOutputs::Visemes, true) => "offline",
        (ModelOutputs::Visemes, false) => "live",
    }
}

/// What a model of this kind is for.
fn kind_line(model: &Model) -> &'static str {
    match kind(model) {
        "phones" => {
            "phones: hears the phones of whole files (sync and rhubarb by default, which \
             animate them by rule; transcript mode's aligner)"
        }
        "offline" => {
            "offline lip-sync model: reads whole files, both ways (sync -m); cannot stream"
        }
        _ => "live: streams (live, sync --live-model, the Python and C streaming interfaces)",
    }
}

/// The provenance as a summary: the data, the recipe, the training run, the licence. Fields
/// this version does not know are listed as they are.
fn write_provenance(out: &mut String, provenance: &Map<String, Value>) -> std::fmt::Result {
    for (key, value) in provenance {
        let label = match key.as_str() {
            "data" => "data",
            "validation_data" => "validation",
            "recipe" => "recipe",
            "training" => "training",
            "licence" => "licence",
            "labels" => "labels",
            "seed" => "seed",
            "description" => "trained by",
            "animator_style" => "animator",
            other => other,
        };
        let text = match key.as_str() {
            "data" | "validation_data" => data_summary(value),
            "recipe" => recipe_summary(value),
            "training" => training_summary(value),
            _ => words(value),
        };
        writeln!(out, "{:<14}{text}", format!("{label}:"))?;
    }
    Ok(())
}

/// `1555 files, 88.8 min; speakers SF1 (195), …; from vcc2016`.
fn data_summary(data: &Value) -> String {
    let mut parts = vec![format!(
        "{} files, {} min",
        words(&data["files"]),
        words(&data["minutes"])
    )];
    if let Some(speakers) = data["speakers"].as_object() {
        let list: Vec<String> = speakers
            .iter()
            .map(|(name, n)| format!("{name} ({})", words(n)))
            .collect();
        parts.push(format!("{} speakers: {}", list.len(), list.join(", ")));
    }
    if let Some(roots) = data["roots"].as_array() {
        let names: Vec<String> = roots.iter().map(words).collect();
        parts.push(format!("from {}", names.join(", ")));
    }
    parts.join("; ")
}

/// `default: hidden 256, shift 6, …; augmentation: copies 3, …`.
fn recipe_summary(recipe: &Value) -> String {
    let Some(fields) = recipe.as_object() else {
        return words(recipe);
    };
    let mut settings = Vec::new();
    let mut augment = None;
    for (key, value) in fields {
        match key.as_str() {
            "name" => {}
            "augment" => augment = Some(words(value)),
            _ => settings.push(format!("{} {}", key.replace('_', " "), words(value))),
        }
    }
    let mut text = format!("{}: {}", words(&recipe["name"]), settings.join(", "));
    if let Some(augment) = augment {
        text.push_str(&format!("; augmentation: {augment}"));
    }
    text
}

/// `22 epochs, the best epoch 14 (validation accuracy 73.1% at 100 Hz); stopped: early stopping`.
fn training_summary(training: &Value) -> String {
    let accuracy_of = |field: &str| {
        training[field].as_f64().map_or(String::new(), |a| {
            format!(" (validation accuracy {:.1}% at 100 Hz)", 100.0 * a)
        })
    };
    let exported = training
        .get("exported_mean_of_epochs")
        .map_or(String::new(), |epochs| {
            format!(
                "; exported: the mean of epochs {}{}",
                words(epochs),
                accuracy_of("mean_validation_accuracy_100hz")
            )
        });
    let accuracy = accuracy_of("best_validation_accuracy_100hz");
    format!(
        "{} epochs, the best epoch {}{accuracy}; stopped: {}{exported}",
        words(&training["epochs"]),
        words(&training["best_epoch"]),
        words(&training["stopped"]).replace('_', " ")
    )
}

/// A value in words: strings bare, numbers as they were written before their single-precision
/// storage added digits (0.2, not 0.20000000298023224), lists and objects flattened.
fn words(value: &Value) -> String {
    match value {
        Value::Null => "none".into(),
        Value::String(s) => s.clone(),
        Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => i.to_string(),
            (None, Some(f)) => (f as f32).to_string(),
            _ => n.to_string(),
        },
        Value::Bool(b) => b.to_string(),
        Value::Array(items) => items.iter().map(words).collect::<Vec<_>>().join("–"),
        Value::Object(fields) => fields
            .iter()
            .map(|(k, v)| format!("{} {}", k.replace('_', " "), words(v)))
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// Writes to standard output, as an error rather than a panic when it is closed (`| head`).
fn print(text: &str) -> Result<ExitCode> {
    std::io::stdout()
        .lock()
        .write_all(text.as_bytes())
        .context("cannot write to standard output")?;
    Ok(ExitCode::SUCCESS)
}
