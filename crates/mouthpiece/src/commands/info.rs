//! `mouthpiece info`: what a model is and how much latency it adds.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Args;
use mouthpiece_core::filter::NOISE_FILTER_LOOKAHEAD;

use crate::model_source::{describe_source, load_model};

#[derive(Args)]
pub struct InfoArgs {
    /// Model file (default: the built-in model).
    #[arg(long, short = 'm')]
    model: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(args: InfoArgs) -> Result<ExitCode> {
    let model = load_model(args.model.as_deref())?;
    let meta = model.metadata();
    let features = &meta.features;
    let lookahead = features.lookahead_ms();
    let shift_ms = meta.shift as f64 * model.step_ms();
    let filter_ms = NOISE_FILTER_LOOKAHEAD as f64 * model.step_ms();
    if args.json {
        let value = serde_json::json!({
            "source": describe_source(args.model.as_deref()),
            "metadata": meta,
            "latency_ms": {
                "total": model.latency_ms(),
                "feature_lookahead": lookahead,
                "temporal_shift": shift_ms,
                "noise_filter": filter_ms,
            },
        });
        return print(&format!("{}\n", serde_json::to_string_pretty(&value)?));
    }
    let mut out = String::new();
    writeln!(
        out,
        "model:        {}",
        describe_source(args.model.as_deref())
    )?;
    writeln!(
        out,
        "format:       {} v{}",
        meta.format, meta.format_version
    )?;
    writeln!(
        out,
        "visemes:      {} ({})",
        meta.viseme_set,
        meta.visemes.join(" ")
    )?;
    writeln!(
        out,
        "network:      LSTM, {} inputs, {} hidden, shift d = {} steps",
        features.dim(),
        meta.hidden,
        meta.shift
    )?;
    writeln!(
        out,
        "features:     {} Hz, {} ms window, {} ms hop, {} MFCC + log energy + deltas",
        features.sample_rate,
        1000 * features.window / features.sample_rate as usize,
        1000 * features.hop / features.sample_rate as usize,
        features.n_mfcc
    )?;
    writeln!(
        out,
        "latency:      {:.1} ms algorithmic = {lookahead:.1} feature lookahead + {shift_ms:.1} \
         temporal shift + {filter_ms:.1} noise filter",
        model.latency_ms()
    )?;
    writeln!(out, "              (delay the audio by this much, plus processing and buffering, to keep lips in sync)")?;
    for (key, value) in &meta.provenance {
        writeln!(
            out,
            "provenance:   {key}: {}",
            value
                .as_str()
                .map_or_else(|| value.to_string(), str::to_string)
        )?;
    }
    print(&out)
}

/// Writes to standard output, as an error rather than a panic when it is closed (`| head`).
fn print(text: &str) -> Result<ExitCode> {
    std::io::stdout()
        .lock()
        .write_all(text.as_bytes())
        .context("cannot write to standard output")?;
    Ok(ExitCode::SUCCESS)
}
