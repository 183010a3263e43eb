//! `mouthpiece label`: pseudo-labels for voices nobody labelled. The phone model reads each
//! recording's phones with no script (`mouthpiece_sync::recognise_phones`), and the phones go
//! out as a TextGrid beside a link to the audio, so `mouthpiece train OUT_DIR` takes the folder
//! as a corpus: a phone model learns the phones, a lip-sync model the rule animator's visemes
//! of them, as from a forced alignment. Machine-read phones are neither a forced alignment of
//! a transcript nor hand labels: the TextGrids have no `words` tier.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use mouthpiece::transcript::phone_grid;
use mouthpiece_augment::output::{existing, link_audio, replace_file};
use mouthpiece_io::labels::write_textgrid;
use mouthpiece_sync::{decode_file, recognise_phones, SyncOptions};
use rayon::prelude::*;

use crate::commands::sync::{expand_inputs, Input, Source};
use crate::exit::usage;
use crate::model_source::load_phone_models;
use crate::progress::progress_bar;

#[derive(Args)]
#[command(after_help = crate::help!(
    "mouthpiece label voices/ -o voices-labelled/                  the built-in phone models' reading",
    "mouthpiece label voices/ --phone-model a.safetensors --phone-model b.safetensors -o out/",
    "mouthpiece train corpus/ out/ -o my.safetensors               then train on both"
))]
pub struct LabelArgs {
    /// Audio files or folders of them (walked; the layout below a folder is kept).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Output folder: `<rel>.TextGrid` (one tier, `phones`) and a link to the audio,
    /// `<rel>.<ext>`, for each input.
    #[arg(long, short = 'o', value_name = "OUT_DIR")]
    output: PathBuf,
    /// The phone model that reads the phones (default: the built-in ones); given more than
    /// once, the mean of the models' probabilities.
    #[arg(long, value_name = "FILE")]
    phone_model: Vec<PathBuf>,
    /// Replace existing output files.
    #[arg(long)]
    force: bool,
    /// No progress bar or summary.
    #[arg(short, long)]
    quiet: bool,
}

/// One input's output files.
struct Planned<'a> {
    audio: &'a Path,
    grid: PathBuf,
    link: PathBuf,
}

pub fn run(args: LabelArgs) -> Result<ExitCode> {
    let inputs = expand_inputs(&args.inputs)?;
    let planned = plan(&args, &inputs)?;
    let phone_models = load_phone_models(&args.phone_model)?;
    let started = Instant::now();
    let progress = progress_bar(planned.len(), args.quiet);
    let results: Vec<Result<f64>> = planned
        .par_iter()
        .map(|p| {
            let result = label_one(p, &phone_models, args.force);
            progress.inc(1);
            result
        })
        .collect();
    progress.finish_and_clear();
    let failed: Vec<&anyhow::Error> = results.iter().filter_map(|r| r.as_ref().err()).collect();
    for err in &failed {
        eprintln!("error: {}", crate::exit::message(err));
    }
    if !args.quiet {
        let audio: f64 = results.iter().filter_map(|r| r.as_ref().ok()).sum();
        eprintln!(
            "{} files: {} labelled, {} failed; {audio:.1} s of audio in {:.2} s; corpus in {}",
            planned.len(),
            planned.len() - failed.len(),
            failed.len(),
            started.elapsed().as_secs_f64(),
            args.output.display()
        );
    }
    Ok(match failed.is_empty() {
        true => ExitCode::SUCCESS,
        false => ExitCode::from(crate::exit::FAILURE),
    })
}

/// Each input's TextGrid and link, refusing standard input, two inputs with one output and
/// (without `--force`) files that exist.
fn plan<'a>(args: &LabelArgs, inputs: &'a [Input]) -> Result<Vec<Planned<'a>>> {
    let mut planned = Vec::with_capacity(inputs.len());
    let mut seen = std::collections::HashSet::new();
    for input in inputs {
        let Source::File(audio) = &input.source else {
            return Err(usage(
                "label writes a link to each audio file beside its labels: name files or \
                 folders, not standard input",
            ));
        };
        if !seen.insert(input.relative.clone()) {
            return Err(usage(format!(
                "two inputs would both be labelled as {}: label them in separate runs",
                args.output.join(&input.relative).display()
            )));
        }
        let ext = audio.extension().and_then(|e| e.to_str()).unwrap_or("wav");
        planned.push(Planned {
            audio,
            grid: args.output.join(input.relative.with_extension("TextGrid")),
            link: args.output.join(input.relative.with_extension(ext)),
        });
    }
    if !args.force {
        let existing = existing(
            planned
                .iter()
                .flat_map(|p| [p.grid.as_path(), p.link.as_path()]),
        );
        if let Some(first) = existing.first().map(|p| p.display()) {
            return Err(usage(format!(
                "{} output file{} exist{} ({first}{}); pass --force to overwrite",
                existing.len(),
                if existing.len() == 1 { "" } else { "s" },
                if existing.len() == 1 { "s" } else { "" },
                if existing.len() > 1 { ", …" } else { "" }
            )));
        }
    }
    Ok(planned)
}

/// Reads one file's phones and writes its TextGrid and link; returns its seconds of audio.
fn label_one(p: &Planned<'_>, phone_models: &[mouthpiece_core::Model], force: bool) -> Result<f64> {
    let decoded = decode_file(p.audio, &SyncOptions::default())?;
    let alignment = recognise_phones(phone_models, &decoded)?;
    let mut grid = phone_grid(&alignment, decoded.audio.duration_s);
    // No script, no words.
    grid.tiers.retain(|t| t.name == "phones");
    if let Some(dir) = p.grid.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let mut bytes = Vec::new();
    write_textgrid(&grid, &mut bytes)?;
    replace_file(&p.grid, &bytes, force)
        .with_context(|| format!("cannot write {}", p.grid.display()))?;
    link_audio(&p.link, p.audio, force)
        .with_context(|| format!("cannot link {} to {}", p.link.display(), p.audio.display()))?;
    Ok(decoded.audio.duration_s)
}
