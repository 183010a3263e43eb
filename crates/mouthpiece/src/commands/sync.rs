//! `mouthpiece sync`: audio files in, Rhubarb-compatible cue files out, in parallel.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use mouthpiece_core::{EngineConfig, LipSync, Model, Viseme, VisemeEvent, VisemeSet};
use mouthpiece_io::audio::stream_audio;
use mouthpiece_io::cues::{write_cues, CueFormat, CueTrack, WriteOptions};
use rayon::prelude::*;

use crate::model_source::load_model;
use crate::progress::progress_bar;

#[derive(Args)]
pub struct SyncArgs {
    /// Audio files: WAV, FLAC, MP3 or OGG/Vorbis, any sample rate and channel count.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Output format: tsv, json, xml or dat (Moho switch), as Rhubarb Lip Sync writes them.
    #[arg(short = 'f', long, default_value = "tsv")]
    format: CueFormat,
    /// Mouth chart of the output: ch12 (12 visemes), rhubarb (A–H, X) or toonboom (A–G, X).
    #[arg(long, default_value = "ch12")]
    set: VisemeSet,
    /// Output frame rate: 24, 25, 30 or 60 (also the Moho DAT frame rate).
    #[arg(long, default_value_t = 24)]
    fps: u32,
    /// Write Moho DAT shapes with Preston Blair names (rest, MBP, etc, …) instead of letters.
    #[arg(long)]
    dat_preston_blair: bool,
    /// Model file (default: the built-in model).
    #[arg(long, short = 'm')]
    model: Option<PathBuf>,
    /// Output file (one input) or directory (created if missing; required for several inputs).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long)]
    force: bool,
    /// Lip-sync truncated or damaged files from the audio that could be decoded (by default
    /// they fail, so a broken file is not mistaken for a finished one).
    #[arg(long)]
    allow_incomplete: bool,
    /// No progress bar and no summary (errors are still printed).
    #[arg(short, long)]
    quiet: bool,
}

/// Where one input's cues go.
enum Target {
    Stdout,
    File(PathBuf),
}

pub fn run(args: SyncArgs) -> Result<ExitCode> {
    let model = load_model(args.model.as_deref())?;
    let engine = EngineConfig {
        fps: args.fps,
        input_rate: mouthpiece_io::audio::TARGET_RATE,
    };
    // Fail on a bad frame rate before any file is decoded.
    mouthpiece_core::LipSync::new(&model, engine)?;
    let targets = plan_targets(&args)?;
    let started = Instant::now();
    let progress = progress_bar(targets.len(), args.quiet);
    let audio_seconds = AtomicUsize::new(0);
    let results: Vec<(PathBuf, Result<()>)> = targets
        .par_iter()
        .map(|(input, target)| {
            let result = sync_one(&args, &model, engine, input, target).map(|seconds| {
                audio_seconds.fetch_add((seconds * 1000.0) as usize, Ordering::Relaxed);
            });
            progress.inc(1);
            (input.clone(), result)
        })
        .collect();
    progress.finish_and_clear();
    let failed: Vec<_> = results.iter().filter(|(_, r)| r.is_err()).collect();
    for (input, result) in &failed {
        if let Err(err) = result {
            eprintln!("error: {}: {err:#}", input.display());
        }
    }
    if !args.quiet && targets.len() > 1 {
        let audio = audio_seconds.load(Ordering::Relaxed) as f64 / 1000.0;
        let wall = started.elapsed().as_secs_f64();
        eprintln!(
            "{} files: {} ok, {} failed; {audio:.1} s of audio in {wall:.2} s ({:.0}× real time)",
            targets.len(),
            targets.len() - failed.len(),
            failed.len(),
            audio / wall.max(1e-9)
        );
    }
    Ok(if failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// Decides every output path before anything is written, so that colliding stems and files
/// that would be overwritten are refused up front.
fn plan_targets(args: &SyncArgs) -> Result<Vec<(PathBuf, Target)>> {
    let ext = args.format.extension();
    let dir = match (&args.output, args.inputs.len()) {
        (None, 1) => return Ok(vec![(args.inputs[0].clone(), Target::Stdout)]),
        (None, _) => bail!("several inputs need an output directory: -o DIR"),
        (Some(out), 1) if !out.is_dir() && !ends_with_separator(out) => {
            check_overwrite(out, args.force)?;
            return Ok(vec![(args.inputs[0].clone(), Target::File(out.clone()))]);
        }
        (Some(out), _) => out,
    };
    if dir.exists() && !dir.is_dir() {
        bail!("{} exists and is not a directory", dir.display());
    }
    let mut seen: HashMap<String, &Path> = HashMap::new();
    let mut targets = Vec::with_capacity(args.inputs.len());
    for input in &args.inputs {
        let stem = input
            .file_stem()
            .with_context(|| format!("{} has no file name", input.display()))?
            .to_string_lossy()
            .into_owned();
        if let Some(other) = seen.insert(stem.clone(), input) {
            bail!(
                "{} and {} would both write {stem}.{ext}; sync them in separate runs",
                other.display(),
                input.display()
            );
        }
        let path = dir.join(format!("{stem}.{ext}"));
        check_overwrite(&path, args.force)?;
        targets.push((input.clone(), Target::File(path)));
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    Ok(targets)
}

fn ends_with_separator(path: &Path) -> bool {
    path.as_os_str()
        .to_string_lossy()
        .ends_with(std::path::MAIN_SEPARATOR)
}

fn check_overwrite(path: &Path, force: bool) -> Result<()> {
    if path.exists() && !force {
        bail!("{} exists; pass --force to overwrite it", path.display());
    }
    Ok(())
}

/// Lip-syncs one file and writes its cues; returns the audio's duration in seconds.
///
/// The audio streams from the decoder into the engine block by block, so memory does not grow
/// with the file's length (only the cue list does, a few bytes per cue). Nothing is written
/// until the whole file has decoded cleanly.
fn sync_one(
    args: &SyncArgs,
    model: &Model,
    engine: EngineConfig,
    input: &Path,
    target: &Target,
) -> Result<f64> {
    let mut lipsync = LipSync::new(model, engine)?;
    let mut cues = CueStarts::new(args.set);
    let mut on_event = |event: &VisemeEvent<'_>| cues.push(event);
    let audio = stream_audio(input, |block| lipsync.push(block, &mut on_event))?;
    if audio.incomplete && !args.allow_incomplete {
        bail!(
            "{}; pass --allow-incomplete to lip-sync what is there",
            audio.warnings.join("; ")
        );
    }
    // Each warning names the file.
    for warning in &audio.warnings {
        if !args.quiet {
            eprintln!("warning: {warning}");
        }
    }
    lipsync.finish(&mut on_event);
    let sound_file = input
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let rest = args.set.shape(Viseme::REST);
    // The silence warning promises a mouth at rest; a model may make shapes of a noise floor.
    let starts = if audio.silent {
        vec![(0.0, rest)]
    } else {
        cues.into_starts()
    };
    let track = CueTrack::from_starts(sound_file, audio.duration_s, starts);
    let options = WriteOptions {
        dat_fps: args.fps,
        dat_preston_blair: args.dat_preston_blair,
        rest_shape: rest,
    };
    let mut bytes = Vec::new();
    write_cues(&track, args.format, &options, &mut bytes)?;
    match target {
        Target::Stdout => std::io::stdout()
            .lock()
            .write_all(&bytes)
            .context("cannot write to standard output")?,
        Target::File(path) => std::fs::write(path, &bytes)
            .with_context(|| format!("cannot write {}", path.display()))?,
    }
    Ok(audio.duration_s)
}

/// Cue starts from frame events, gathered as the events come: a cue wherever the shape, in the
/// output chart, changes. The first cue is at 0 (a clip shorter than one frame is one rest cue).
struct CueStarts {
    set: VisemeSet,
    starts: Vec<(f64, &'static str)>,
}

impl CueStarts {
    fn new(set: VisemeSet) -> CueStarts {
        CueStarts {
            set,
            starts: Vec::new(),
        }
    }

    fn push(&mut self, event: &VisemeEvent<'_>) {
        let shape = self.set.shape(event.viseme);
        if self.starts.last().is_none_or(|&(_, prev)| prev != shape) {
            self.starts.push((event.time, shape));
        }
    }

    fn into_starts(mut self) -> Vec<(f64, &'static str)> {
        if self.starts.is_empty() {
            self.starts.push((0.0, self.set.shape(Viseme::REST)));
        }
        self.starts
    }
}
