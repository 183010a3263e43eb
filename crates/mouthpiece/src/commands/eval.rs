//! `mouthpiece eval`: per-frame accuracy of a model on labelled corpora, by the scoring
//! conventions of `shared/reference/visemes.md` (the same figures as `shared/tools/score.py`),
//! with other systems' cue files scored side by side.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::progress::progress_bar;
use anyhow::{Context, Result};
use clap::Args;
use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_core::{check_fps, EngineConfig, EngineError, Model, Viseme};
use mouthpiece_eval::report::{confusion_text, write_confusion12, write_confusion_class};
use mouthpiece_eval::{evaluate_with_progress, EvalOptions, EvalReport, LipSyncer, System};
use mouthpiece_io::corpus::{scan_corpora, Corpus, CorpusOptions};
use mouthpiece_perturb::Condition;
use mouthpiece_sync::{recognise_frames, Recogniser};

use crate::commands::decision::DecisionArgs;
use crate::exit::usage;
use crate::model_source::{describe_source, load_model, load_phone_models};

#[derive(Args)]
#[command(after_help = crate::help!(
    "mouthpiece eval corpus/ --speakers TF2,SM2               the built-in live model on two speakers",
    "mouthpiece eval corpus/ --speakers TF2,SM2 --recognition phone recognition (sync's default)",
    "mouthpiece eval corpus/ -m my.safetensors --compare rhubarb/ --json"
))]
pub struct EvalArgs {
    /// Corpus folders (or single audio files): audio with a label file of the same name beside
    /// it (.TextGrid with a phones tier, Rhubarb .tsv/.json/.xml, Moho .dat, Papagayo .pgo).
    #[arg(required = true)]
    corpora: Vec<PathBuf>,
    /// Lip-sync model file (default: the built-in live model).
    #[arg(long, short = 'm')]
    model: Option<PathBuf>,
    /// Score phone recognition, what `sync` runs by default, instead of a lip-sync model: the
    /// built-in phone models hear the phones, the rule animator animates them.
    #[arg(long, conflicts_with_all = ["model", "compare_only"])]
    recognition: bool,
    /// The phone model recognition hears with (default: the built-in ones); given more than
    /// once, the mean of the models' probabilities. Implies --recognition.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["model", "compare_only"])]
    phone_model: Vec<PathBuf>,
    #[command(flatten)]
    decision: DecisionArgs,
    /// Only these speakers (comma-separated, e.g. TF2,SM2; case does not matter).
    #[arg(long, value_delimiter = ',')]
    speakers: Vec<String>,
    /// Leave out these speakers (comma-separated).
    #[arg(long, value_delimiter = ',')]
    exclude_speakers: Vec<String>,
    /// TSV with a header naming the columns path, speaker, gender, sentence (path relative to
    /// the manifest); otherwise the parent folder is the speaker and the stem the sentence.
    #[arg(long)]
    manifest: Option<PathBuf>,
    /// Also score another system's cue files, DIR/<speaker>/<id>.tsv (or .json, .xml) by the
    /// corpus's relative paths, on the same frames (repeatable).
    #[arg(long, value_name = "DIR")]
    compare: Vec<PathBuf>,
    /// Score only the --compare folders; no model is run.
    #[arg(long, requires = "compare")]
    compare_only: bool,
    /// Rule-animator style of the reference tracks: default or smooth.
    #[arg(long, default_value = "default")]
    style: AnimatorStyle,
    /// Scoring and output frame rate: 24 (the convention), or 12, 25, 30, 50, 60.
    #[arg(long, default_value = "24", value_parser = crate::fps::parse_whole_fps)]
    fps: u32,
    /// Put the engine's input through a listening condition first: white20 or babble20 (noise at
    /// that SNR in dB; babble is mixed from the other files), reverb0.6 (a room with that RT60
    /// in s), phone (the 300–3400 Hz telephone band), or clean. --compare files are scored as
    /// they are.
    #[arg(long, default_value = "clean", value_name = "CONDITION")]
    degrade: Condition,
    /// Print the report as JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Write confusion heat maps (PNG) and confusion.txt into this folder (created if missing).
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// No progress bar and no notes (warnings are still printed).
    #[arg(short, long)]
    quiet: bool,
}

/// The speakers a model's training or validation data held (its provenance), with the evaluated
/// files by them: figures on those are not held-out figures.
struct TrainingOverlap {
    speakers: Vec<String>,
    files: usize,
}

impl TrainingOverlap {
    fn find(models: &[&Model], corpus: &Corpus) -> Option<TrainingOverlap> {
        let seen: BTreeSet<String> = models
            .iter()
            .flat_map(|model| {
                let provenance = &model.metadata().provenance;
                ["data", "validation_data"]
                    .iter()
                    .filter_map(|key| provenance.get(*key)?.get("speakers")?.as_object())
                    .flat_map(|speakers| speakers.keys().map(|s| s.to_lowercase()))
                    .collect::<Vec<_>>()
            })
            .collect();
        let overlapping: Vec<_> = corpus
            .items
            .iter()
            .filter(|item| seen.contains(&item.speaker.to_lowercase()))
            .collect();
        let speakers: BTreeSet<String> = overlapping.iter().map(|i| i.speaker.clone()).collect();
        (!overlapping.is_empty()).then(|| TrainingOverlap {
            speakers: speakers.into_iter().collect(),
            files: overlapping.len(),
        })
    }

    fn warning(&self, total: usize) -> String {
        format!(
            "{} of the {total} files are by speakers the model was trained or validated on ({}, \
             says its metadata): these figures are not held-out ones",
            self.files,
            self.speakers.join(", ")
        )
    }

    fn to_json(&self) -> serde_json::Value {
        serde_json::json!({ "files": self.files, "speakers": self.speakers })
    }
}

/// Exit code 1 when some file failed (the others are scored and reported).
pub fn run(args: EvalArgs) -> Result<ExitCode> {
    for dir in &args.compare {
        if !dir.is_dir() {
            return Err(usage(format!(
                "--compare {}: no such folder",
                dir.display()
            )));
        }
    }
    let corpus_opts = CorpusOptions {
        speakers: args.speakers.clone(),
        exclude_speakers: args.exclude_speakers.clone(),
        manifest: args.manifest.clone(),
        unlabelled: false,
    };
    let corpus = scan_corpora(&args.corpora, &corpus_opts)?;
    let engine = load_engine(&args)?;
    let opts = EvalOptions {
        fps: args.fps,
        style: args.style,
        compare: args.compare.clone(),
        condition: args.degrade,
    };
    let overlap = engine
        .as_ref()
        .and_then(|e| TrainingOverlap::find(&e.models(), &corpus));
    if let Some(overlap) = &overlap {
        eprintln!("warning: {}", overlap.warning(corpus.items.len()));
    }
    let progress = progress_bar(corpus.items.len(), args.quiet);
    let syncer = engine.as_ref().map(Engine::syncer);
    let report = evaluate_with_progress(syncer, &corpus, &opts, &|_| progress.inc(1))?;
    progress.finish_and_clear();
    let source = engine.as_ref().map(|e| e.describe(&args));
    print_report(
        &report,
        source.as_deref(),
        args.degrade,
        overlap.as_ref(),
        args.json,
    )?;
    if let Some(dir) = &args.plots {
        write_plots(&report, dir, args.quiet)?;
    }
    Ok(match report.has_failures() {
        true => ExitCode::FAILURE,
        false => ExitCode::SUCCESS,
    })
}

/// What the evaluation runs: a lip-sync model, or phone recognition.
enum Engine {
    Model(Box<Model>),
    Recognition(Recognition),
}

/// Phone recognition as the evaluation runs it ([`recognise_frames`]).
struct Recognition(Recogniser);

impl LipSyncer for Recognition {
    /// The rule animator animates any rate, but the engine's are what every command offers.
    fn check(&self, config: EngineConfig) -> Result<(), EngineError> {
        check_fps(config)
    }

    fn frames(&self, config: EngineConfig, samples: &[f32]) -> Result<Vec<Viseme>, String> {
        // The evaluation names the file before the message.
        recognise_frames(&self.0, samples, "recognition", config.fps).map_err(|e| e.to_string())
    }
}

impl Engine {
    fn syncer(&self) -> &dyn LipSyncer {
        match self {
            Engine::Model(model) => model.as_ref(),
            Engine::Recognition(recognition) => recognition,
        }
    }

    /// The models whose training data the evaluated speakers may overlap.
    fn models(&self) -> Vec<&Model> {
        match self {
            Engine::Model(model) => vec![model],
            Engine::Recognition(recognition) => recognition.0.phone_models.iter().collect(),
        }
    }

    fn describe(&self, args: &EvalArgs) -> String {
        match self {
            Engine::Model(_) => describe_source(args.model.as_deref()),
            Engine::Recognition(_) if args.phone_model.is_empty() => {
                "phone recognition with the built-in phone models".to_string()
            }
            Engine::Recognition(_) => format!(
                "phone recognition with {}",
                args.phone_model
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" + ")
            ),
        }
    }
}

/// The engine the arguments ask for; none with --compare-only.
fn load_engine(args: &EvalArgs) -> Result<Option<Engine>> {
    if args.compare_only {
        return Ok(None);
    }
    if args.recognition || !args.phone_model.is_empty() {
        let recogniser = Recogniser::new(load_phone_models(&args.phone_model)?);
        let recogniser = args.decision.apply_to_recogniser(recogniser);
        return Ok(Some(Engine::Recognition(Recognition(recogniser))));
    }
    let model = args.decision.apply(load_model(args.model.as_deref())?)?;
    Ok(Some(Engine::Model(Box::new(model))))
}

fn print_report(
    report: &EvalReport,
    model: Option<&str>,
    condition: Condition,
    overlap: Option<&TrainingOverlap>,
    json: bool,
) -> Result<()> {
    if json {
        let mut value = report.to_json();
        value["model"] = model.into();
        value["condition"] = condition.to_string().into();
        value["training_overlap"] = overlap.map(TrainingOverlap::to_json).into();
        println!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        if let Some(model) = model {
            println!("model: {model}");
        }
        if condition != Condition::Clean {
            println!("condition: {condition} (the engine's input; --compare files as they are)");
        }
        print!("{}", report.to_text());
    }
    Ok(())
}

/// Per system: the 12-set heat map (when it predicts 12-set visemes) and the mouth-class one;
/// `confusion.txt` holds every matrix as text.
fn write_plots(report: &EvalReport, dir: &Path, quiet: bool) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut text = String::new();
    let mut compare = 0;
    for (i, system) in report.systems.iter().enumerate() {
        let (prefix, label) = match system {
            System::Engine => (String::new(), "mouthpiece".to_string()),
            System::CueFiles(_) => {
                compare += 1;
                (format!("compare{compare}-"), format!("compare{compare}"))
            }
        };
        let counts = report.totals(i).overall;
        if counts.frames12 > 0 {
            let title = format!("{label}: 12-set confusion, % of reference row");
            write_confusion12(&dir.join(format!("{prefix}confusion.png")), &title, &counts)?;
        }
        let title = format!("{label}: mouth classes, % of reference row");
        write_confusion_class(
            &dir.join(format!("{prefix}confusion-mouth.png")),
            &title,
            &counts,
        )?;
        text.push_str(&format!("{label}: {}\n", system.name()));
        text.push_str(&confusion_text(&label, &counts));
        text.push('\n');
    }
    let txt = dir.join("confusion.txt");
    std::fs::write(&txt, text).with_context(|| format!("cannot write {}", txt.display()))?;
    if !quiet {
        eprintln!("plots written to {}", dir.display());
    }
    Ok(())
}
