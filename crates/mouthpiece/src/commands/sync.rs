//! `mouthpiece sync`: audio files in, Rhubarb-compatible cue files out, in parallel.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use mouthpiece_core::{EngineConfig, Fps, Model, Viseme, VisemeSet};
use mouthpiece_io::audio::{stream_audio, stream_reader, AudioError, AudioInfo};
use mouthpiece_io::corpus::AUDIO_EXTENSIONS;
use mouthpiece_io::cues::{write_cues, CueFormat, CueTrack, WriteOptions};
use mouthpiece_sync::{
    decode_stream, read_script, sync_recognised, sync_stream, sync_transcript,
    sync_transcript_recognised, warnings, Decoded, Dialog, FileEngine, SyncError, SyncOptions,
    Synced,
};
use rayon::prelude::*;

use crate::commands::decision::DecisionArgs;
use crate::exit::usage;
use crate::fps::parse_fps;
use crate::model_source::{load_file_engine, load_phone_models};
use crate::progress::progress_bar;
use mouthpiece::transcript;
use mouthpiece_align::Alignment;
use mouthpiece_io::labels::{write_phone_table, PhoneFormat};

#[derive(Args)]
#[command(after_help = crate::help!(
    "mouthpiece sync dialogue.wav                       TSV cues on stdout",
    "mouthpiece sync dialogue.wav -o dialogue.json      JSON, from the extension",
    "mouthpiece sync scenes/ -f dat --fps 30 -o cues/   a folder, mirrored into cues/",
    "cat take.flac | mouthpiece sync - --set rhubarb    audio on standard input",
    "mouthpiece sync take.wav --phones take.TextGrid    also the phones recognition heard",
    "mouthpiece sync line.wav --dialog line.txt --phones line.TextGrid   transcript mode",
    "mouthpiece sync scenes/ --dialog-auto -o cues/     each file's same-name .txt as its script"
))]
pub struct SyncArgs {
    /// Audio files (WAV, FLAC, MP3, OGG/Vorbis; any rate and channel count) or folders (searched
    /// recursively for .wav, .flac, .mp3, .ogg); `-` reads one file from standard input.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Output format: tsv, json, xml or dat (Moho switch), as Rhubarb Lip Sync writes them.
    /// Default: the extension of -o FILE (.tsv/.txt, .json, .xml, .dat), else tsv.
    #[arg(short = 'f', long)]
    format: Option<CueFormat>,
    /// Mouth chart of the output: ch12 (12 visemes), rhubarb (A–H, X) or toonboom (A–G, X).
    #[arg(long, default_value = "ch12")]
    set: VisemeSet,
    /// Output frame rate (also the Moho DAT frame rate): 12, 23.976, 24, 25, 29.97, 30, 50,
    /// 59.94 or 60; NTSC rates (also as 30000/1001) are exact.
    #[arg(long, default_value = "24", value_parser = parse_fps)]
    fps: Fps,
    /// Write Moho DAT shapes with Preston Blair names (rest, MBP, etc, …) instead of letters;
    /// needs -f dat and a letter chart (--set rhubarb or toonboom).
    #[arg(long)]
    dat_preston_blair: bool,
    /// Lip-sync model file (default: phone recognition: the built-in phone models hear each
    /// whole file's phones, which the rule animator animates; see --live-model).
    #[arg(long, short = 'm')]
    model: Option<PathBuf>,
    #[command(flatten)]
    decision: DecisionArgs,
    /// Use the built-in live model (the one `live` streams with, 122.5 ms of lookahead: the
    /// cues equal `live --input FILE --fast`'s) instead of phone recognition.
    #[arg(long, conflicts_with = "model")]
    live_model: bool,
    /// Output file (one input; `-` is standard output) or folder (created if missing; needed
    /// for several inputs or a folder, whose tree it mirrors).
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long, conflicts_with = "skip_existing")]
    force: bool,
    /// Leave inputs whose output file exists alone (for re-running a batch).
    #[arg(long)]
    skip_existing: bool,
    /// Lip-sync truncated or damaged files from the audio that could be decoded (by default
    /// they fail, so a broken file is not mistaken for a finished one).
    #[arg(long)]
    allow_incomplete: bool,
    /// No progress bar, summary or warnings (errors are still printed).
    #[arg(short, long)]
    quiet: bool,
    /// Transcript mode: the dialogue's script (plain UTF-8 text; punctuation, numbers and
    /// stage directions in brackets are fine). Mouths follow the script's phones where the
    /// audio fits it and the audio alone elsewhere, with a warning naming each such stretch.
    /// One input; for batches see --dialog-auto.
    #[arg(long, value_name = "SCRIPT.txt", conflicts_with = "dialog_auto")]
    dialog: Option<PathBuf>,
    /// Transcript mode for batches: each audio file's script is the .txt of the same name
    /// beside it (take1.wav → take1.txt); files without one are lip-synced from the audio
    /// alone, with a warning.
    #[arg(long)]
    dialog_auto: bool,
    /// Also write the phones: those aligned to the script (with its words) in transcript mode,
    /// else those phone recognition heard; FILE.tsv or FILE.TextGrid for one input, or `tsv` /
    /// `textgrid` to write NAME.phones.tsv / NAME.TextGrid beside each
    /// cue file.
    #[arg(long, value_name = "FILE|tsv|textgrid")]
    phones: Option<PathBuf>,
    /// The phone model that recognises the phones and aligns scripts (default: the built-in
    /// ones); given more than once, the mean of the models' probabilities.
    #[arg(long, value_name = "FILE")]
    phone_model: Vec<PathBuf>,
}

impl SyncArgs {
    /// Transcript mode: `--dialog` or `--dialog-auto`.
    fn transcript(&self) -> bool {
        self.dialog.is_some() || self.dialog_auto
    }

    /// A lip-sync model instead of phone recognition: `--model` or `--live-model`.
    fn lip_sync_model(&self) -> bool {
        self.model.is_some() || self.live_model
    }
}

/// Where one input's audio comes from.
#[derive(Clone)]
pub(crate) enum Source {
    Stdin,
    File(PathBuf),
}

/// One input: its audio and its output path below an output folder, without the extension
/// (its stem, or its path below the folder given as input).
pub(crate) struct Input {
    pub(crate) source: Source,
    pub(crate) relative: PathBuf,
}

/// Where one input's cues go.
enum Target {
    Stdout,
    File(PathBuf),
}

/// The name messages and the cue file's `soundFile` use for standard input.
const STDIN_NAME: &str = "-";

pub fn run(args: SyncArgs) -> Result<ExitCode> {
    let format = output_format(&args)?;
    check_flags(&args, format)?;
    let inputs = expand_inputs(&args.inputs)?;
    check_transcript_inputs(&args, &inputs)?;
    let targets = plan_targets(&args, format, inputs)?;
    let jobs = plan_transcripts(&args, targets)?;
    let engines = load_engines(&args)?;
    let options = SyncOptions {
        fps: args.fps,
        set: args.set,
        allow_incomplete: args.allow_incomplete,
    };
    let started = Instant::now();
    let progress = progress_bar(jobs.len(), args.quiet);
    let audio_seconds = AtomicUsize::new(0);
    let results: Vec<Result<()>> = jobs
        .par_iter()
        .map(|job| {
            let result = sync_one(&args, format, &engines, &options, job).map(|seconds| {
                audio_seconds.fetch_add((seconds * 1000.0) as usize, Ordering::Relaxed);
            });
            progress.inc(1);
            result
        })
        .collect();
    progress.finish_and_clear();
    let failed: Vec<_> = results.iter().filter_map(|r| r.as_ref().err()).collect();
    // Every error names its file.
    for err in &failed {
        eprintln!("error: {}", crate::exit::message(err));
    }
    if !args.quiet && jobs.len() > 1 {
        let audio = audio_seconds.load(Ordering::Relaxed) as f64 / 1000.0;
        let wall = started.elapsed().as_secs_f64();
        eprintln!(
            "{} files: {} ok, {} failed; {audio:.1} s of audio in {wall:.2} s ({:.0}× real time)",
            jobs.len(),
            jobs.len() - failed.len(),
            failed.len(),
            audio / wall.max(1e-9)
        );
    }
    Ok(match failed.is_empty() {
        true => ExitCode::SUCCESS,
        false => ExitCode::from(crate::exit::FAILURE),
    })
}

/// `-f`, or what the output file's extension says; the two must agree.
fn output_format(args: &SyncArgs) -> Result<CueFormat> {
    let from_extension = args
        .output
        .as_deref()
        .filter(|out| is_file_target(out))
        .and_then(CueFormat::from_path);
    match (args.format, from_extension) {
        (Some(flag), Some(ext)) if flag != ext => Err(usage(format!(
            "-f {flag} clashes with the output file {}, whose extension means {ext}; \
             drop -f or name the file .{flag}",
            args.output.as_deref().unwrap_or(Path::new("")).display()
        ))),
        (Some(flag), _) => Ok(flag),
        (None, Some(ext)) => Ok(ext),
        (None, None) => Ok(CueFormat::Tsv),
    }
}

/// An `-o` that names a file rather than a folder: not an existing folder, not ending in `/`.
fn is_file_target(out: &Path) -> bool {
    !out.is_dir()
        && !out
            .as_os_str()
            .to_string_lossy()
            .ends_with(std::path::MAIN_SEPARATOR)
}

/// Refuses flag combinations that cannot work, before any audio is decoded; warns about flags
/// that have no effect.
fn check_flags(args: &SyncArgs, format: CueFormat) -> Result<()> {
    if args.dat_preston_blair && args.set == VisemeSet::Ch12 {
        return Err(usage(
            "--dat-preston-blair renames the letter shapes of a Rhubarb chart: add --set rhubarb \
             (or --set toonboom)",
        ));
    }
    if args.transcript() && args.fps.as_whole().is_none() {
        return Err(usage(format!(
            "transcript mode animates whole frame rates only, not {} fps: use --fps {} (or \
             drop --dialog)",
            args.fps,
            args.fps.as_f64().round()
        )));
    }
    let (lip_sync_model, transcript) = (args.lip_sync_model(), args.transcript());
    if args.phones.is_some() && lip_sync_model && !transcript {
        return Err(usage(
            "--phones writes the phones transcript mode aligns or phone recognition hears, and \
             a lip-sync model hears none: add --dialog SCRIPT.txt (or --dialog-auto), or drop \
             --model/--live-model",
        ));
    }
    if !args.phone_model.is_empty() && lip_sync_model && !transcript && !args.quiet {
        eprintln!(
            "warning: --phone-model has no effect with --model or --live-model unless --dialog \
             or --dialog-auto gives scripts"
        );
    }
    if args.dat_preston_blair && format != CueFormat::Dat && !args.quiet {
        eprintln!(
            "warning: --dat-preston-blair has no effect on {format} output (it names the shapes \
             of Moho DAT files, -f dat)"
        );
    }
    Ok(())
}

/// The inputs, folders replaced by the audio files below them (sorted, so runs are repeatable).
pub(crate) fn expand_inputs(given: &[PathBuf]) -> Result<Vec<Input>> {
    if given.iter().any(|p| p.as_os_str() == STDIN_NAME) {
        if given.len() > 1 {
            return Err(usage(
                "`-` (standard input) must be the only input; sync the files in another run",
            ));
        }
        return Ok(vec![Input {
            source: Source::Stdin,
            relative: PathBuf::from("stdin"),
        }]);
    }
    let mut inputs = Vec::new();
    for path in given {
        if !path.is_dir() {
            let stem = path.file_stem().map(PathBuf::from).unwrap_or_default();
            inputs.push(Input {
                source: Source::File(path.clone()),
                relative: stem,
            });
            continue;
        }
        let before = inputs.len();
        for entry in walkdir::WalkDir::new(path).sort_by_file_name() {
            let entry =
                entry.with_context(|| format!("cannot read the folder {}", path.display()))?;
            if !entry.file_type().is_file() || !is_audio_name(entry.path()) {
                continue;
            }
            let below = entry.path().strip_prefix(path).unwrap_or(entry.path());
            inputs.push(Input {
                source: Source::File(entry.path().to_path_buf()),
                relative: below.with_extension(""),
            });
        }
        if inputs.len() == before {
            bail!(
                "{}: no audio files in this folder or below it (looked for .{})",
                path.display(),
                AUDIO_EXTENSIONS.join(", .")
            );
        }
    }
    Ok(inputs)
}

fn is_audio_name(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| AUDIO_EXTENSIONS.iter().any(|a| a.eq_ignore_ascii_case(e)))
}

/// Decides every output path before anything is written, so that colliding names and files
/// that would be overwritten are refused (or skipped) up front, all of them named.
fn plan_targets(
    args: &SyncArgs,
    format: CueFormat,
    inputs: Vec<Input>,
) -> Result<Vec<(Source, Target)>> {
    let to_stdout = args.output.as_ref().is_some_and(|o| o.as_os_str() == "-");
    let one_file = inputs.len() == 1 && args.inputs.len() == 1 && !args.inputs[0].is_dir();
    if to_stdout && !one_file {
        return Err(usage(
            "-o - (standard output) takes one input file, not several",
        ));
    }
    let dir = match &args.output {
        _ if to_stdout || (one_file && args.output.is_none()) => {
            return Ok(vec![(inputs[0].source.clone(), Target::Stdout)]);
        }
        None => {
            return Err(usage(
                "several inputs or a folder need an output folder: add -o DIR",
            ))
        }
        Some(out) if one_file && is_file_target(out) => {
            let planned = vec![(inputs[0].source.clone(), out.clone())];
            return Ok(keep_or_refuse_existing(args, planned)?
                .into_iter()
                .map(|(source, path)| (source, Target::File(path)))
                .collect());
        }
        Some(out) => out,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(usage(format!(
            "{} exists and is not a folder; several inputs need -o DIR",
            dir.display()
        )));
    }
    let mut seen: HashMap<PathBuf, &Source> = HashMap::new();
    let mut planned = Vec::with_capacity(inputs.len());
    for input in &inputs {
        if input.relative.as_os_str().is_empty() {
            bail!("{} has no file name", source_name(&input.source));
        }
        let path = dir.join(input.relative.with_extension(format.extension()));
        if let Some(other) = seen.insert(path.clone(), &input.source) {
            return Err(usage(format!(
                "{} and {} would both write {}; sync them in separate runs",
                source_name(other),
                source_name(&input.source),
                path.display()
            )));
        }
        planned.push((input.source.clone(), path));
    }
    let planned = keep_or_refuse_existing(args, planned)?;
    let mut targets = Vec::with_capacity(planned.len());
    for (source, path) in planned {
        let parent = path.parent().unwrap_or(dir);
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create the folder {}", parent.display()))?;
        targets.push((source, Target::File(path)));
    }
    Ok(targets)
}

/// Drops the outputs that exist with `--skip-existing`, keeps them with `--force`, and otherwise
/// refuses the run naming every one of them.
fn keep_or_refuse_existing(
    args: &SyncArgs,
    planned: Vec<(Source, PathBuf)>,
) -> Result<Vec<(Source, PathBuf)>> {
    if args.force {
        return Ok(planned);
    }
    let (existing, new): (Vec<_>, Vec<_>) = planned.into_iter().partition(|(_, p)| p.exists());
    if existing.is_empty() {
        return Ok(new);
    }
    if args.skip_existing {
        if !args.quiet {
            eprintln!(
                "note: skipping {} input{} whose output exists (--skip-existing)",
                existing.len(),
                if existing.len() == 1 { "" } else { "s" }
            );
        }
        return Ok(new);
    }
    let names: Vec<String> = existing
        .iter()
        .map(|(_, p)| p.display().to_string())
        .collect();
    Err(usage(format!(
        "{} output file{} exist{}: {}; pass --force to overwrite or --skip-existing to keep them",
        names.len(),
        if names.len() == 1 { "" } else { "s" },
        if names.len() == 1 { "s" } else { "" },
        names.join(", ")
    )))
}

fn source_name(source: &Source) -> String {
    match source {
        Source::Stdin => STDIN_NAME.to_string(),
        Source::File(path) => path.display().to_string(),
    }
}

/// Decodes the source block by block into `on_block`.
fn stream_source(
    source: &Source,
    on_block: &mut dyn FnMut(&[f32]),
) -> Result<AudioInfo, AudioError> {
    match source {
        Source::File(path) => stream_audio(path, on_block),
        // Stdin is not seekable; symphonia reads it through a buffer.
        Source::Stdin => stream_reader(
            std::io::BufReader::new(std::io::stdin()),
            None,
            STDIN_NAME,
            on_block,
        ),
    }
}

/// What lip-syncs the inputs: the file engine, and in transcript mode with a lip-sync model the
/// phone models that align the scripts (recognition aligns with its own).
struct Engines {
    file: FileEngine,
    script_phones: Vec<Model>,
}

/// Loads the engines once, before any file is decoded: a model that cannot be had, or a
/// lip-sync model the engine cannot run at `--fps`, fails here.
fn load_engines(args: &SyncArgs) -> Result<Engines> {
    let transcript = args.transcript();
    let file = match load_file_engine(args.model.as_deref(), args.live_model, &args.phone_model)? {
        FileEngine::Recognition(recogniser) => {
            FileEngine::Recognition(args.decision.apply_to_recogniser(recogniser))
        }
        FileEngine::Visemes(model) => FileEngine::Visemes(Box::new(args.decision.apply(*model)?)),
    };
    file.check_runnable(EngineConfig {
        fps: args.fps,
        input_rate: mouthpiece_io::audio::TARGET_RATE,
    })?;
    let script_phones = match (&file, transcript) {
        (FileEngine::Visemes(_), true) => load_phone_models(&args.phone_model)?,
        _ => Vec::new(),
    };
    Ok(Engines {
        file,
        script_phones,
    })
}

/// Lip-syncs one file (the pipeline of `mouthpiece_sync`, which the bindings run too), in
/// transcript mode re-animated from the script where it fits, and writes its cues; returns the
/// audio's duration in seconds. Nothing is written until the whole file has decoded cleanly.
fn sync_one(
    args: &SyncArgs,
    format: CueFormat,
    engines: &Engines,
    options: &SyncOptions,
    job: &Job,
) -> Result<f64> {
    let (source, target) = (&job.source, &job.target);
    let sound_file = match source {
        Source::Stdin => STDIN_NAME.to_string(),
        Source::File(path) => path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
    };
    let decode = |on_block: &mut dyn FnMut(&[f32])| stream_source(source, on_block);
    let transcript = args.transcript();
    if transcript && job.script.is_none() && !args.quiet {
        let script = source_script(source).unwrap_or_default();
        eprintln!(
            "warning: {}",
            transcript::no_script_note(&source_name(source), &script)
        );
    }
    let decoded = || -> Result<Decoded> {
        let decoded = complete(decode_stream(options, sound_file.clone(), decode))?;
        print_warnings(args, &decoded.audio.warnings);
        Ok(decoded)
    };
    let synced = match (&engines.file, &job.script) {
        (FileEngine::Visemes(model), None) => {
            let synced = complete(sync_stream(model, options, sound_file.clone(), decode))?;
            print_warnings(args, &synced.audio.warnings);
            synced
        }
        (FileEngine::Recognition(recogniser), None) => {
            let decoded = decoded()?;
            let heard = sync_recognised(recogniser, &decoded, options)?;
            write_phones(job.phones.as_ref(), &heard.alignment, &decoded)?;
            Synced {
                track: heard.track,
                audio: decoded.audio,
            }
        }
        (_, Some(script)) => {
            let decoded = decoded()?;
            let scripts = (script.as_path(), job.phones.as_ref());
            Synced {
                track: transcribe(args, engines, scripts, source, &decoded, options)?,
                audio: decoded.audio,
            }
        }
    };
    write_synced(args, format, target, synced)
}

/// Writes one input's cues to its target; returns the audio's duration in seconds.
fn write_synced(
    args: &SyncArgs,
    format: CueFormat,
    target: &Target,
    synced: Synced,
) -> Result<f64> {
    let options = WriteOptions {
        dat_fps: args.fps,
        dat_preston_blair: args.dat_preston_blair,
        rest_shape: args.set.shape(Viseme::REST),
    };
    let mut bytes = Vec::new();
    write_cues(&synced.track, format, &options, &mut bytes)?;
    match target {
        Target::Stdout => std::io::stdout()
            .lock()
            .write_all(&bytes)
            .context("cannot write to standard output")?,
        Target::File(path) => std::fs::write(path, &bytes)
            .with_context(|| format!("cannot write {}", path.display()))?,
    }
    Ok(synced.audio.duration_s)
}

/// One input's work: its audio, its cues' target, and in transcript mode its script (if it
/// has one) and where its aligned phones go.
struct Job {
    source: Source,
    target: Target,
    script: Option<PathBuf>,
    phones: Option<(PathBuf, PhoneFormat)>,
}

/// Refuses transcript-mode options that cannot work for these inputs, and reads `--dialog`'s
/// script, before any folder is made or audio decoded.
fn check_transcript_inputs(args: &SyncArgs, inputs: &[Input]) -> Result<()> {
    if args.dialog.is_some() && (inputs.len() > 1 || args.inputs.iter().any(|p| p.is_dir())) {
        return Err(usage(
            "--dialog names the script of one input; for several, put each script beside its \
             audio file (same name, .txt) and pass --dialog-auto",
        ));
    }
    if args.dialog_auto && inputs.iter().any(|i| matches!(i.source, Source::Stdin)) {
        return Err(usage(
            "--dialog-auto finds each script beside its audio file; standard input has none: \
             pass --dialog SCRIPT.txt",
        ));
    }
    phones_request(args)?;
    if let Some(script) = &args.dialog {
        read_script(script)?;
    }
    Ok(())
}

/// Each target's script and phones file, decided (and checked against overwriting) before
/// anything is decoded.
fn plan_transcripts(args: &SyncArgs, targets: Vec<(Source, Target)>) -> Result<Vec<Job>> {
    let phones = phones_request(args)?;
    let lip_sync_model = args.lip_sync_model();
    let mut jobs = Vec::with_capacity(targets.len());
    for (source, target) in targets {
        let script = match (&args.dialog, args.dialog_auto) {
            (Some(script), _) => Some(script.clone()),
            (None, true) => source_script(&source).filter(|s| s.is_file()),
            (None, false) => None,
        };
        let phones =
            match (&phones, &target) {
                (None, _) => None,
                (Some(PhonesRequest::File(path, format)), _) => Some((path.clone(), *format)),
                (Some(PhonesRequest::Beside(format)), Target::File(cues)) => {
                    Some((phones_beside(cues, *format), *format))
                }
                (Some(PhonesRequest::Beside(_)), Target::Stdout) => return Err(usage(
                    "--phones tsv|textgrid writes the phones beside the cue file, and the cues \
                     go to standard output: name the file, --phones FILE.tsv or FILE.TextGrid",
                )),
            };
        jobs.push(Job {
            source,
            target,
            // Without a script, only recognition hears phones.
            phones: phones.filter(|_| script.is_some() || !lip_sync_model),
            script,
        });
    }
    refuse_existing_phones(args, &jobs)?;
    Ok(jobs)
}

/// What `--phones` asks for.
enum PhonesRequest {
    File(PathBuf, PhoneFormat),
    Beside(PhoneFormat),
}

fn phones_request(args: &SyncArgs) -> Result<Option<PhonesRequest>> {
    let Some(value) = &args.phones else {
        return Ok(None);
    };
    let word = value.to_string_lossy().to_ascii_lowercase();
    let request = match word.as_str() {
        "tsv" => PhonesRequest::Beside(PhoneFormat::Tsv),
        "textgrid" => PhonesRequest::Beside(PhoneFormat::TextGrid),
        _ => match PhoneFormat::from_path(value) {
            Some(format) if one_input(args) => PhonesRequest::File(value.clone(), format),
            Some(_) => {
                return Err(usage(
                    "--phones FILE takes one input; for batches pass --phones tsv or --phones \
                     textgrid to write each file's phones beside its cues",
                ))
            }
            None => {
                return Err(usage(format!(
                    "--phones {}: name a .tsv or .TextGrid file, or pass tsv or textgrid",
                    value.display()
                )))
            }
        },
    };
    Ok(Some(request))
}

/// One input, not a folder.
fn one_input(args: &SyncArgs) -> bool {
    matches!(args.inputs.as_slice(), [input] if !input.is_dir())
}

/// `cues/take1.tsv` → `cues/take1.phones.tsv` or `cues/take1.TextGrid`.
fn phones_beside(cues: &Path, format: PhoneFormat) -> PathBuf {
    match format {
        PhoneFormat::Tsv => cues.with_extension("phones.tsv"),
        PhoneFormat::TextGrid => cues.with_extension("TextGrid"),
    }
}

fn refuse_existing_phones(args: &SyncArgs, jobs: &[Job]) -> Result<()> {
    if args.force {
        return Ok(());
    }
    let existing: Vec<String> = jobs
        .iter()
        .filter_map(|j| j.phones.as_ref())
        .filter(|(p, _)| p.exists())
        .map(|(p, _)| p.display().to_string())
        .collect();
    if existing.is_empty() {
        return Ok(());
    }
    Err(usage(format!(
        "phones file{} exist{}: {}; pass --force to overwrite",
        if existing.len() == 1 { "" } else { "s" },
        if existing.len() == 1 { "s" } else { "" },
        existing.join(", ")
    )))
}

/// The script `--dialog-auto` looks for: the audio file's path with `.txt`.
fn source_script(source: &Source) -> Option<PathBuf> {
    match source {
        Source::File(path) => Some(path.with_extension("txt")),
        Source::Stdin => None,
    }
}

/// `result`, with a truncated or damaged file's refusal saying what to do about it.
fn complete<T>(result: Result<T, SyncError>) -> Result<T> {
    match result {
        Err(SyncError::Incomplete { reasons }) => bail!(
            "{reasons}; nothing was written: pass --allow-incomplete to lip-sync the part that \
             decodes"
        ),
        other => Ok(other?),
    }
}

/// The decoder's warnings (each names the file), unless `--quiet`.
fn print_warnings(args: &SyncArgs, warnings: &[String]) {
    if !args.quiet {
        for warning in warnings {
            eprintln!("warning: {warning}");
        }
    }
}

/// Transcript mode for one decoded file ([`sync_transcript_recognised`], or with a lip-sync
/// model [`sync_transcript`]): prints the notes as warnings, writes the phones if asked, and
/// returns the track.
fn transcribe(
    args: &SyncArgs,
    engines: &Engines,
    (script_path, phones): (&Path, Option<&(PathBuf, PhoneFormat)>),
    source: &Source,
    decoded: &Decoded,
    options: &SyncOptions,
) -> Result<CueTrack> {
    let script = read_script(script_path)?;
    let transcribed = match &engines.file {
        FileEngine::Recognition(recogniser) => {
            sync_transcript_recognised(recogniser, &script, decoded, options)?
        }
        FileEngine::Visemes(model) => {
            let dialog = Dialog {
                script: &script,
                phone_models: &engines.script_phones,
            };
            sync_transcript(model, dialog, decoded, options)?
        }
    };
    let alignment = &transcribed.alignment;
    if !args.quiet {
        let script_name = script_path.display().to_string();
        for warning in warnings(alignment, &script_name, &source_name(source)) {
            eprintln!("warning: {warning}");
        }
    }
    write_phones(phones, alignment, decoded)?;
    Ok(transcribed.track)
}

/// Writes the alignment's words and phones where `--phones` asked for them.
fn write_phones(
    phones: Option<&(PathBuf, PhoneFormat)>,
    alignment: &Alignment,
    decoded: &Decoded,
) -> Result<()> {
    let Some((path, format)) = phones else {
        return Ok(());
    };
    let mut bytes = Vec::new();
    let grid = transcript::phone_grid(alignment, decoded.audio.duration_s);
    write_phone_table(&grid, *format, &mut bytes)?;
    std::fs::write(path, &bytes).with_context(|| format!("cannot write {}", path.display()))
}
