//! `mouthpiece train`: labelled audio in, a model file out (see `mouthpiece-train`).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::Args;
use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_core::ModelOutputs;
use mouthpiece_perturb::AugmentSpec;
use mouthpiece_train::checkpoint;
use mouthpiece_train::recipe::{Recipe, RECIPE_NAMES};
use mouthpiece_train::{
    configure_process, epoch_model_path, every_core, StopReason, TrainJob, TrainReport,
};

use crate::train_progress::{format_duration, ProgressObserver};

#[derive(Args)]
#[command(after_help = crate::help!(
    "mouthpiece train corpus/train -o my.safetensors --val-speakers TF2,SM2",
    "mouthpiece train corpus/ -o my.safetensors --resume        continue after an interruption"
))]
pub struct TrainArgs {
    /// Training corpus folders (or single audio files): audio with a label file of the same name
    /// beside it (.TextGrid with a phones tier, Rhubarb .tsv/.json/.xml, Moho .dat, Papagayo .pgo).
    #[arg(required = true)]
    corpora: Vec<PathBuf>,
    /// Unlabelled audio to train on too (a folder or file, repeatable): new voices, say. Each
    /// step's target is the --teacher models' probabilities alone (semi-supervised learning);
    /// no speaker filter applies to it.
    #[arg(long, value_name = "DIR")]
    unlabelled: Vec<PathBuf>,
    /// The model file to write (safetensors). Its checkpoint goes beside it (NAME.ckpt.*).
    #[arg(short = 'o', long)]
    output: PathBuf,
    /// Training recipe: paper (Aneja & Li's), default (the live model) or offline (the bidirectional model for files).
    #[arg(long, default_value = "default", value_parser = RECIPE_NAMES)]
    recipe: String,
    /// Validation corpus (repeatable). Without it, validation is --val-speakers of the training
    /// corpora, or else a seeded 10% of the training files.
    #[arg(long = "val", value_name = "CORPUS")]
    val: Vec<PathBuf>,
    /// Only these training speakers (comma-separated).
    #[arg(long, value_delimiter = ',')]
    speakers: Vec<String>,
    /// Only these validation speakers (comma-separated); without --val they are taken from the
    /// training corpora and left out of training.
    #[arg(long, value_delimiter = ',')]
    val_speakers: Vec<String>,
    /// TSV naming each file's speaker, gender and sentence (columns path, speaker, gender,
    /// sentence); otherwise the parent folder is the speaker.
    #[arg(long)]
    manifest: Option<PathBuf>,
    /// At most this many epochs (overrides the recipe's limit).
    #[arg(long)]
    epochs: Option<usize>,
    /// Seed of the initialisation, shuffling and dropout.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Threads for the LSTM's steps and the matrix products, by default this machine's cores:
    /// they share the work (README, "Performance") and results are identical for any count.
    #[arg(long, default_value_t = every_core())]
    threads: usize,
    /// Continue the run whose checkpoint is beside -o (same recipe, seed and data).
    #[arg(long)]
    resume: bool,
    /// Fine-tune this model instead of starting from random weights; its feature configuration,
    /// normalisation and size are kept.
    #[arg(long, value_name = "MODEL")]
    init: Option<PathBuf>,
    /// Knowledge distillation: this model's probabilities (the mean of several, if repeated)
    /// become a share of every training step's target, with --set distill=W (the share,
    /// 0 < W <= 1). A teacher is of the kind trained (a phone model for --targets phones). An
    /// offline model makes a good teacher: it hears the future.
    #[arg(long, value_name = "MODEL")]
    teacher: Vec<PathBuf>,
    /// Signal augmentation, overriding the recipe's: a comma-separated list of speed, vtlp,
    /// noise, reverb, phone, optionally copies=N (perturbed copies per recording), or none.
    #[arg(long, value_name = "LIST")]
    augment: Option<String>,
    /// Override one recipe field (repeatable), e.g. --set shift=4 --set chunk_steps=100
    /// --set lr_decay=0.95; values are JSON (numbers, null, …). The fields are those
    /// `mouthpiece info` shows under the model's recipe.
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    set: Vec<String>,
    /// Rule-animator style that turns phone labels into target tracks: default or smooth.
    #[arg(long, default_value = "default")]
    style: AnimatorStyle,
    /// What the model learns: visemes (a lip-sync model) or phones (the acoustic model of the
    /// transcript aligner, `sync --dialog`; needs TextGrid labels with a phones tier).
    #[arg(long, default_value = "visemes", value_parser = parse_targets)]
    targets: ModelOutputs,
    /// Past-only feature derivatives: no feature lookahead (12.5 ms instead of 32.5 ms), for
    /// the lowest latencies (with --set shift=0: 42.5 ms in all).
    #[arg(long)]
    past_only_deltas: bool,
    /// Feature cache folder (entries are keyed by the audio's content and the feature code; a
    /// teacher's soft targets are kept there too, keyed by the teacher and the features).
    #[arg(long, value_name = "DIR")]
    cache: Option<PathBuf>,
    /// Also write every epoch's model beside -o (NAME.epochN.safetensors), to evaluate or
    /// average epochs other than the best one, which -o gets.
    #[arg(long)]
    keep_epochs: bool,
    /// Overwrite -o and discard an earlier run's checkpoint (with --keep-epochs, its epoch
    /// models too).
    #[arg(long)]
    force: bool,
    /// No progress bar or per-epoch lines (the summary is still printed).
    #[arg(short, long)]
    quiet: bool,
}

pub fn run(args: TrainArgs) -> Result<ExitCode> {
    check_output(&args)?;
    configure_process(args.threads);
    let mut recipe = Recipe::named(&args.recipe).expect("clap restricts the names");
    if let Some(list) = &args.augment {
        recipe.augment = AugmentSpec::parse(list).map_err(anyhow::Error::msg)?;
    }
    let recipe = override_fields(recipe, &args.set)?;
    let job = TrainJob {
        corpora: args.corpora.clone(),
        unlabelled: args.unlabelled.clone(),
        val_corpora: args.val.clone(),
        speakers: args.speakers.clone(),
        val_speakers: args.val_speakers.clone(),
        manifest: args.manifest.clone(),
        recipe,
        epochs: args.epochs,
        seed: args.seed,
        threads: args.threads,
        output: args.output.clone(),
        resume: args.resume,
        init: args.init.clone(),
        teachers: args.teacher.clone(),
        style: args.style,
        outputs: args.targets,
        cache: args.cache.clone(),
        past_only_deltas: args.past_only_deltas,
        keep_epochs: args.keep_epochs,
    };
    let mut progress = ProgressObserver::new(args.quiet);
    let report = mouthpiece_train::run(&job, &mut progress);
    progress.finish();
    print_summary(&report?, &args);
    Ok(ExitCode::SUCCESS)
}

/// The recipe with `FIELD=VALUE` overrides applied (through its JSON form, so every field can
/// be set and unknown ones are refused).
fn override_fields(recipe: Recipe, sets: &[String]) -> Result<Recipe> {
    if sets.is_empty() {
        return Ok(recipe);
    }
    let mut value = serde_json::to_value(&recipe)?;
    for set in sets {
        let Some((field, raw)) = set.split_once('=') else {
            bail!("--set {set:?}: expected FIELD=VALUE");
        };
        let Some(slot) = value.get_mut(field.trim()) else {
            bail!("--set {set:?}: the recipe has no field {:?}", field.trim());
        };
        *slot = serde_json::from_str(raw.trim())
            .unwrap_or_else(|_| serde_json::Value::String(raw.trim().into()));
    }
    let mut recipe: Recipe =
        serde_json::from_value(value).map_err(|e| anyhow::anyhow!("--set: {e}"))?;
    recipe.name = format!("{}+{}", recipe.name, sets.join("+"));
    Ok(recipe)
}

/// Refuses to overwrite a model, or to start over on a checkpoint, unless told to.
fn check_output(args: &TrainArgs) -> Result<()> {
    if args.resume && args.force {
        bail!("--resume continues a run and --force starts over: choose one");
    }
    if args.resume {
        return Ok(());
    }
    if args.output.exists() && !args.force {
        bail!(
            "{} exists: pass --force to overwrite it",
            args.output.display()
        );
    }
    if args.keep_epochs {
        discard_epoch_models(args)?;
    }
    if checkpoint::exists(&args.output) {
        if !args.force {
            bail!(
                "a checkpoint of an earlier run is beside {}: --resume to continue it, --force to \
                 start over",
                args.output.display()
            );
        }
        checkpoint::remove(&args.output)?;
    }
    Ok(())
}

/// Refuses to start over on an earlier run's epoch models, or with --force removes them (from
/// epoch 1 on, as far as they go), so that no epoch model beside -o is of another run.
fn discard_epoch_models(args: &TrainArgs) -> Result<()> {
    let first = epoch_model_path(&args.output, 1);
    if first.exists() && !args.force {
        bail!(
            "{} exists: pass --force to overwrite an earlier run's epoch models",
            first.display()
        );
    }
    let mut epoch = 1;
    loop {
        let path = epoch_model_path(&args.output, epoch);
        match std::fs::remove_file(&path) {
            Ok(()) => epoch += 1,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => bail!("cannot remove {}: {e}", path.display()),
        }
    }
}

fn print_summary(report: &TrainReport, args: &TrainArgs) {
    let epochs = report.history.len().max(1) as f64;
    let mean = |f: fn(&mouthpiece_train::EpochRecord) -> f64| {
        report.history.iter().map(f).sum::<f64>() / epochs
    };
    println!("wrote {}", args.output.display());
    let rejected = report.train.rejected.len() + report.validation.rejected.len();
    if rejected > 0 {
        println!("{rejected} files were not used (listed above with the reasons)");
    }
    let stop = match report.stop {
        StopReason::MaxEpochs => "epoch limit reached",
        StopReason::EarlyStopping => "early stopping",
    };
    println!(
        "best epoch {} of {} ({stop}): validation accuracy {:.2}% (100 Hz steps, network forward pass){}",
        report.best_epoch,
        report.history.len(),
        100.0 * report.best_val_accuracy,
        decided_mouth_class(report)
    );
    if let Some(mean) = &report.epoch_mean {
        println!(
            "exported the mean of epochs {}–{}: validation accuracy {:.2}%{}",
            mean.epochs.0,
            mean.epochs.1,
            100.0 * mean.val_accuracy,
            mouth_class_words(mean.val_mouth_class)
        );
    }
    println!(
        "time: loading {:.1} s, training {} in this process; per epoch {:.1} s of training \
         batches ({} thread(s)) + {:.1} s of validation",
        report.loading_seconds,
        format_duration(report.training_seconds),
        mean(|r| r.train_seconds),
        args.threads,
        mean(|r| r.val_seconds),
    );
    println!(
        "score it with: mouthpiece eval --model {} CORPUS...",
        args.output.display()
    );
}

fn parse_targets(name: &str) -> Result<ModelOutputs, String> {
    match name {
        "visemes" => Ok(ModelOutputs::Visemes),
        "phones" => Ok(ModelOutputs::Phones),
        _ => Err(format!("unknown targets {name:?} (visemes or phones)")),
    }
}

/// The best epoch's mouth class on the decided 24 fps validation tracks (lip-sync models).
fn decided_mouth_class(report: &TrainReport) -> String {
    report
        .history
        .iter()
        .find(|r| r.epoch == report.best_epoch)
        .and_then(|r| r.val_mouth_class)
        .map_or(String::new(), |m| mouth_class_words(Some(m)))
}

/// `; mouth class 76.10% (the decided 24 fps tracks)`, or nothing for a phone model.
fn mouth_class_words(mouth_class: Option<f64>) -> String {
    mouth_class.map_or(String::new(), |m| {
        format!(
            "; mouth class {:.2}% (the decided 24 fps tracks)",
            100.0 * m
        )
    })
}
