//! A whole training run, as `mouthpiece train` performs it: find and load the data, normalise,
//! initialise or resume, train, export the best epoch's model with its provenance.

use std::path::{Path, PathBuf};
use std::time::Instant;

use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_core::features::FeatureConfig;
use mouthpiece_core::model::LstmWeights;
use mouthpiece_core::{Model, ModelOutputs};
use mouthpiece_io::corpus::{scan_corpora, Corpus, CorpusItem, CorpusOptions};
use sha2::{Digest, Sha256};

use crate::cache::FeatureCache;
use crate::calibrate::{match_priors, PriorMatch};
use crate::checkpoint::{self, RunIdentity};
use crate::copies::add_copies;
use crate::dataset::{
    hold_out, load_corpus, DataSummary, Dataset, LoadOptions, NormStats, TAIL_FRAMES,
};
use crate::error::{Result, TrainError};
use crate::export::{export_model, provenance, RunSummary};
use crate::network::Network;
use crate::recipe::Recipe;
use crate::rng::Rng;
use crate::teacher::Teachers;
use crate::trainer::{
    epoch_mean, train, EpochMean, EpochRecord, Observer, Schedule, StopReason, TrainState,
};

/// Share of the training items held out for validation when no validation data is named.
pub const HOLD_OUT_FRACTION: f64 = 0.1;

/// Everything `mouthpiece train` is asked to do.
#[derive(Debug, Clone)]
pub struct TrainJob {
    /// Training corpus folders (or single audio files).
    pub corpora: Vec<PathBuf>,
    /// Folders (or files) of unlabelled audio for training: each step's target is the
    /// teachers' probabilities alone, so the run needs `teachers`. No speaker filter applies.
    pub unlabelled: Vec<PathBuf>,
    /// Validation corpora; when empty, validation comes from `val_speakers` of the training
    /// corpora, or else from a seeded hold-out of the training items.
    pub val_corpora: Vec<PathBuf>,
    /// Only these training speakers (empty: all).
    pub speakers: Vec<String>,
    /// Only these validation speakers (empty: all).
    pub val_speakers: Vec<String>,
    /// Speaker, gender and sentence per file (see `mouthpiece_io::corpus`).
    pub manifest: Option<PathBuf>,
    /// The recipe (the `--init` model's shape overrides its `hidden`, `bidirectional` and
    /// `layers`).
    pub recipe: Recipe,
    /// Overrides the recipe's `max_epochs`.
    pub epochs: Option<usize>,
    /// Seed of the initialisation, shuffling and dropout.
    pub seed: u64,
    /// The thread count in force (recorded; see [`configure_process`]).
    pub threads: usize,
    /// The model file; its checkpoint goes beside it.
    pub output: PathBuf,
    /// Continue from the checkpoint beside `output`.
    pub resume: bool,
    /// Fine-tune this model: its feature configuration, normalisation and size are kept.
    pub init: Option<PathBuf>,
    /// Teacher models whose mean probabilities become a share (the recipe's `distill`) of
    /// every training target ([`crate::teacher`]).
    pub teachers: Vec<PathBuf>,
    /// Rule-animator style for phone labels.
    pub style: AnimatorStyle,
    /// What the model learns: the 12 visemes (a model the engine runs) or the phone classes of
    /// TextGrid `phones` tiers (the transcript aligner's acoustic model).
    pub outputs: ModelOutputs,
    /// Feature cache folder.
    pub cache: Option<PathBuf>,
    /// Features with past-only deltas (no feature lookahead; see `FeatureConfig`); ignored with
    /// `init`, whose features are kept.
    pub past_only_deltas: bool,
    /// Also write every epoch's model (the weights validation judged), beside `output` at
    /// [`epoch_model_path`], to evaluate or average epochs other than the best.
    pub keep_epochs: bool,
}

/// Where `keep_epochs` writes epoch `epoch`'s model for the run writing `output`:
/// `NAME.epochN.safetensors`.
pub fn epoch_model_path(output: &Path, epoch: usize) -> PathBuf {
    output.with_extension(format!("epoch{epoch}.safetensors"))
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct TrainReport {
    /// What was loaded for training.
    pub train: DataSummary,
    /// What was loaded for validation.
    pub validation: DataSummary,
    /// Every epoch of the run (including those before a resume).
    pub history: Vec<EpochRecord>,
    /// The best epoch (1-based): the one exported unless the recipe averages epochs.
    pub best_epoch: usize,
    /// Its per-step validation accuracy.
    pub best_val_accuracy: f64,
    /// The mean of the last epochs, when the recipe exports that instead.
    pub epoch_mean: Option<EpochMean>,
    /// Why training ended.
    pub stop: StopReason,
    /// Seconds of this process spent training (loading excluded).
    pub training_seconds: f64,
    /// Seconds spent finding, decoding and extracting features.
    pub loading_seconds: f64,
    /// The model written to `output`.
    pub model: Model,
}

/// This machine's cores: what loading uses, and `train`'s thread count unless told otherwise.
pub fn every_core() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Prepares this process for training: sets the number of threads candle's matrix products and
/// the LSTM recurrence use (gemm on the global rayon pool; [`crate::recurrence`]'s workers),
/// keeps candle's element-wise operations on one thread, and keeps freed memory for reuse (see
/// `keep_freed_memory` in this module). Call it once, before any other thread is started, since
/// it sets `RAYON_NUM_THREADS`, which candle reads on every product.
///
/// Element-wise operations on one thread: candle's pool for them spins its workers for a while
/// after each of the hundreds of operations per batch, on the cores the recurrence's workers
/// need (an epoch took a fifth longer with it), and at these sizes they gain nothing from
/// threads.
pub fn configure_process(threads: usize) {
    let threads = threads.max(1);
    std::env::set_var("RAYON_NUM_THREADS", threads.to_string());
    std::env::set_var("CANDLE_NUM_THREADS", "1");
    // Fails only when the pool already exists (then its size stays).
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
    keep_freed_memory();
}

/// Training allocates and frees the same tens of megabytes for every batch; glibc's default of
/// returning large blocks to the kernel made page faults about 15% of the training time.
/// Serving blocks up to 32 MiB (glibc's maximum threshold) from the heap and never trimming it
/// keeps that memory mapped for reuse.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes allocator parameters; it is called before training starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
    }
}

/// Runs `job`, reporting through `observer`; writes the model to `job.output`.
pub fn run(job: &TrainJob, observer: &mut dyn Observer) -> Result<TrainReport> {
    let init = job.init.as_deref().map(load_model_file).transpose()?;
    let recipe = effective_recipe(job, init.as_ref(), observer)?;
    if let Some(dir) = job.output.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(TrainError::io("create", dir))?;
    }
    let features = init.as_ref().map_or_else(
        || FeatureConfig {
            past_only_deltas: job.past_only_deltas,
            ..FeatureConfig::default()
        },
        |m| m.metadata().features.clone(),
    );
    let started = Instant::now();
    let teachers = Teachers::load(&job.teachers, job.outputs, &features)?;
    let data = prepare_data(job, &features, init.as_ref(), &teachers, observer)?;
    let loading_seconds = started.elapsed().as_secs_f64();
    let identity = RunIdentity {
        recipe: recipe.clone(),
        seed: job.seed,
        data_fingerprint: fingerprint(&data.train, &data.val),
    };
    let mut state = initial_state(job, &recipe, &identity, init.as_ref(), data.norm.clone())?;
    if state.epochs_done > 0 {
        observer.info(&format!("resuming after epoch {}", state.epochs_done));
    }
    let schedule = Schedule {
        recipe: &recipe,
        seed: job.seed,
        max_epochs: job.epochs.unwrap_or(recipe.max_epochs),
    };
    let started = Instant::now();
    let mut save = |s: &TrainState| {
        if job.keep_epochs {
            write_epoch_model(job, s, &recipe, &features)?;
        }
        checkpoint::save(&job.output, s, &identity)
    };
    let stop = train(
        &mut state,
        &data.train,
        &data.val,
        schedule,
        observer,
        &mut save,
    )?;
    let training_seconds = started.elapsed().as_secs_f64();
    let best = state
        .best
        .as_ref()
        .ok_or_else(|| TrainError::Invalid("no epoch was run (is --epochs at least 1?)".into()))?;
    let (mean, mean_weights) = epoch_mean(&state, &data.val, &recipe)?.unzip();
    let summary = RunSummary {
        recipe: &recipe,
        seed: job.seed,
        style: job.style,
        outputs: job.outputs,
        train: &data.train_summary,
        validation: &data.val_summary,
        epochs_run: state.epochs_done,
        best_epoch: best.epoch,
        best_val_accuracy: best.val_accuracy,
        epoch_mean: mean,
        stop,
        init: job
            .init
            .as_ref()
            .map(|p| describe_model_file(p, init.as_ref())),
        teachers: teachers.describe(),
    };
    let mut weights = mean_weights.unwrap_or_else(|| best.weights.clone());
    let mut provenance = provenance(&summary);
    if recipe.prior_matching
        && job.outputs == ModelOutputs::Visemes
        && !data.val.utterances.is_empty()
    {
        let found = match_priors(&Network::from_weights(&weights)?, &data.val, recipe.shift)?;
        observer.info(&describe_prior_match(&found));
        for (bias, offset) in weights.output_bias.iter_mut().zip(found.offsets) {
            *bias += offset;
        }
        let rounded: Vec<f64> = found
            .offsets
            .iter()
            .map(|&o| (f64::from(o) * 1e3).round() / 1e3)
            .collect();
        provenance.insert("prior_offsets".into(), rounded.into());
    }
    let model = finished_model(&weights, &state.norm, &features, job, &recipe, provenance)?;
    write_atomically(&job.output, &model.to_bytes())?;
    Ok(TrainReport {
        best_epoch: best.epoch,
        best_val_accuracy: best.val_accuracy,
        epoch_mean: mean,
        train: data.train_summary,
        validation: data.val_summary,
        history: state.history,
        stop,
        training_seconds,
        loading_seconds,
        model,
    })
}

/// The model file of `weights`: a lip-sync model carries the recipe's closed-lips bias.
fn finished_model(
    weights: &LstmWeights,
    norm: &NormStats,
    features: &FeatureConfig,
    job: &TrainJob,
    recipe: &Recipe,
    provenance: serde_json::Map<String, serde_json::Value>,
) -> Result<Model> {
    let mut model = export_model(
        weights,
        norm,
        features,
        job.outputs,
        recipe.shift,
        provenance,
    )
    .map_err(TrainError::Export)?;
    if job.outputs == ModelOutputs::Visemes {
        model
            .set_closed_lips_bias(recipe.closed_lips_bias)
            .map_err(TrainError::Export)?;
    }
    Ok(model)
}

/// Writes the judged network after `state`'s last epoch as a model (with the recipe's
/// closed-lips bias, without prior matching): its provenance is the recipe, the seed, the epoch
/// and its validation figures.
fn write_epoch_model(
    job: &TrainJob,
    state: &TrainState,
    recipe: &Recipe,
    features: &FeatureConfig,
) -> Result<()> {
    let record = state.history.last().expect("an epoch has been booked");
    let mut provenance = serde_json::Map::new();
    provenance.insert("recipe".into(), serde_json::to_value(recipe)?);
    provenance.insert("seed".into(), job.seed.into());
    provenance.insert("epoch".into(), serde_json::to_value(record)?);
    let weights = state.judged_network()?.to_weights()?;
    let model = finished_model(&weights, &state.norm, features, job, recipe, provenance)?;
    write_atomically(
        &epoch_model_path(&job.output, record.epoch),
        &model.to_bytes(),
    )
}

/// A line on what prior matching did to closed lips (M) and overall, on the validation steps.
fn describe_prior_match(found: &PriorMatch) -> String {
    let m = mouthpiece_core::Viseme::M.index();
    format!(
        "prior matching on the validation recordings: M decided on {} steps (was {}; the references have {}); offsets {}",
        found.after[m],
        found.before[m],
        found.reference[m],
        found.offsets.iter().map(|o| format!("{o:+.2}")).collect::<Vec<_>>().join(" ")
    )
}

/// The job's recipe, with the shape (hidden size, directions, layers) of the `--init` model,
/// checked.
fn effective_recipe(
    job: &TrainJob,
    init: Option<&Model>,
    observer: &mut dyn Observer,
) -> Result<Recipe> {
    let mut recipe = job.recipe.clone();
    if let Some(model) = init.filter(|m| m.outputs() != job.outputs) {
        return Err(TrainError::Invalid(format!(
            "--init: the model's outputs are {}, the run trains {}",
            model.metadata().viseme_set,
            job.outputs.set_id()
        )));
    }
    if job.outputs == ModelOutputs::Phones && recipe.mouth_class_loss > 0.0 {
        return Err(TrainError::Invalid(
            "mouth_class_loss needs viseme outputs (a phone model has no mouth classes)".into(),
        ));
    }
    if job.outputs == ModelOutputs::Phones && recipe.closed_lips_weight != 1.0 {
        return Err(TrainError::Invalid(
            "closed_lips_weight needs viseme outputs (a phone model has no closed-lips class)"
                .into(),
        ));
    }
    if !job.unlabelled.is_empty() && job.teachers.is_empty() {
        return Err(TrainError::Invalid(
            "--unlabelled: unlabelled audio learns the teachers' probabilities; name the \
             teacher model(s) with --teacher"
                .into(),
        ));
    }
    if !job.teachers.is_empty() && recipe.distill == 0.0 {
        return Err(TrainError::Invalid(format!(
            "--teacher: recipe {:?} takes no share of the targets from teachers (distill 0); \
             give one with --set distill=W (0 < W <= 1)",
            recipe.name
        )));
    }
    if job.outputs == ModelOutputs::Phones && recipe.phone_loss > 0.0 {
        return Err(TrainError::Invalid(
            "phone_loss needs viseme outputs (a phone model's outputs are the phones already)"
                .into(),
        ));
    }
    if let Some(model) = init {
        let m = model.metadata();
        let mut keep = |what: &str, recipe_says: String, model_has: String| {
            if recipe_says != model_has {
                observer.info(&format!(
                    "--init: keeping the model's {what} {model_has} (the recipe says {recipe_says})"
                ));
            }
        };
        keep(
            "hidden size",
            recipe.hidden.to_string(),
            m.hidden.to_string(),
        );
        keep("layers", recipe.layers.to_string(), m.layers.to_string());
        let directions = |bidirectional: bool| if bidirectional { "2" } else { "1" }.to_string();
        let (said, has) = (recipe.bidirectional, m.bidirectional);
        keep("directions", directions(said), directions(has));
        (recipe.hidden, recipe.layers, recipe.bidirectional) = (m.hidden, m.layers, has);
    }
    recipe.validate()?;
    if recipe.shift > TAIL_FRAMES {
        return Err(TrainError::Invalid(format!(
            "shift {} exceeds the supported maximum of {TAIL_FRAMES} steps",
            recipe.shift
        )));
    }
    Ok(recipe)
}

/// The loaded, normalised training and validation sets.
struct Prepared {
    train: Dataset,
    val: Dataset,
    train_summary: DataSummary,
    val_summary: DataSummary,
    norm: NormStats,
}

/// Loads the data, has the teachers label the training set (as it sounds, before
/// normalisation) and normalises it with the training set's statistics (or the `--init`
/// model's, which the network was trained with).
fn prepare_data(
    job: &TrainJob,
    features: &FeatureConfig,
    init: Option<&Model>,
    teachers: &Teachers,
    observer: &mut dyn Observer,
) -> Result<Prepared> {
    // Loading and labelling are embarrassingly parallel and their results do not depend on the
    // thread count: every core, whatever the training's (which RAYON_NUM_THREADS holds).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(every_core())
        .build()?;
    let (mut train, train_summary, mut val, val_summary) =
        load_data(job, features, teachers, &pool, observer)?;
    let norm = match init {
        Some(m) => NormStats {
            mean: m.norm_mean().to_vec(),
            std: m.norm_std().to_vec(),
        },
        None => NormStats::compute(&train),
    };
    train.normalise(&norm);
    val.normalise(&norm);
    Ok(Prepared {
        train,
        val,
        train_summary,
        val_summary,
        norm,
    })
}

/// Reads a model file (`--init`, `--teacher`).
pub(crate) fn load_model_file(path: &Path) -> Result<Model> {
    let bytes = std::fs::read(path).map_err(TrainError::io("read", path))?;
    Model::from_bytes(&bytes).map_err(|error| TrainError::ModelFile {
        path: path.to_path_buf(),
        error,
    })
}

/// A model file named by its file name and its provenance's description.
pub(crate) fn describe_model_file(path: &Path, model: Option<&Model>) -> String {
    let desc = model
        .and_then(|m| m.metadata().provenance.get("description"))
        .and_then(|v| v.as_str())
        .unwrap_or("no description");
    // The file's name only: its folder is a path of the machine that trained the model.
    let name = path.file_name().unwrap_or(path.as_os_str());
    format!("{} ({desc})", name.to_string_lossy())
}

/// A fresh, fine-tuning or resumed state.
fn initial_state(
    job: &TrainJob,
    recipe: &Recipe,
    identity: &RunIdentity,
    init: Option<&Model>,
    norm: NormStats,
) -> Result<TrainState> {
    if job.resume && checkpoint::exists(&job.output) {
        return checkpoint::load(&job.output, identity);
    }
    if job.resume {
        return Err(TrainError::Checkpoint(format!(
            "--resume: no checkpoint for {} (expected {})",
            job.output.display(),
            checkpoint::checkpoint_paths(&job.output).1.display()
        )));
    }
    let network = match init {
        Some(model) => Network::from_weights(model.weights())?,
        None => Network::init(
            norm.mean.len(),
            recipe.hidden,
            job.outputs.classes(),
            recipe.bidirectional,
            recipe.layers,
            &mut Rng::derive(job.seed, "init", 0),
        )?,
    };
    let network = match recipe.aux_classes() {
        0 => network,
        a => network.with_aux_head(a, &mut Rng::derive(job.seed, "aux head", 0))?,
    };
    Ok(TrainState::new(network, norm, recipe))
}

/// Scans and loads the training and validation data, reporting both and every rejected file,
/// with the perturbed copies and the teachers' soft targets.
fn load_data(
    job: &TrainJob,
    features: &FeatureConfig,
    teachers: &Teachers,
    pool: &rayon::ThreadPool,
    observer: &mut dyn Observer,
) -> Result<(Dataset, DataSummary, Dataset, DataSummary)> {
    let (train_corpus, val_corpus) = select_items(job)?;
    let cache = job
        .cache
        .as_deref()
        .map(|dir| {
            FeatureCache::new(dir, features, TAIL_FRAMES)
                .map_err(TrainError::io("use the feature cache folder", dir))
        })
        .transpose()?;
    let opts = LoadOptions {
        features: features.clone(),
        style: job.style,
        outputs: job.outputs,
        cache: cache.as_ref(),
        aux_phones: job.recipe.aux_classes() > 0,
    };
    let (mut train_set, train_summary) = pool.install(|| load_corpus(&train_corpus, &opts));
    let (val_set, val_summary) = pool.install(|| load_corpus(&val_corpus, &opts));
    // Taught from the clean recordings, the copies take their originals' soft targets.
    let taught = teachers.count() > 0;
    let teach_first = taught && job.recipe.teach_from_clean;
    let soft_cache = job.cache.as_deref();
    let mut soft_hits = 0;
    if teach_first {
        soft_hits = pool.install(|| teachers.label(&mut train_set, soft_cache));
    }
    if let Some(spec) = &job.recipe.augment {
        let copies =
            pool.install(|| add_copies(&mut train_set, &train_corpus, &opts, spec, job.seed))?;
        observer.info(&format!(
            "augmentation: {} perturbed copies ({} from the feature cache); each epoch trains \
             on one version of every recording",
            copies.added, copies.cache_hits
        ));
    }
    if taught && !teach_first {
        soft_hits = pool.install(|| teachers.label(&mut train_set, soft_cache));
    }
    if taught {
        observer.info(&format!(
            "soft targets: {} teacher model(s) labelled the {} training recordings{} ({} from \
             the cache)",
            teachers.count(),
            train_set.utterances.len(),
            match teach_first {
                true => " (each copy as its clean recording)",
                false => " and copies",
            },
            soft_hits
        ));
    }
    for (what, summary) in [("training", &train_summary), ("validation", &val_summary)] {
        observer.info(&format!("{what}: {}", summary.line()));
        if summary.cache_hits > 0 {
            observer.info(&format!(
                "  {} of them from the feature cache",
                summary.cache_hits
            ));
        }
        for r in &summary.rejected {
            observer.info(&format!("  rejected {}: {}", r.path.display(), r.reason));
        }
        for w in &summary.warnings {
            observer.info(&format!("  warning: {w}"));
        }
    }
    if train_set.utterances.is_empty() || val_set.utterances.is_empty() {
        return Err(TrainError::Invalid(
            "no usable training or validation files (see the rejected files above)".into(),
        ));
    }
    Ok((train_set, train_summary, val_set, val_summary))
}

/// The training and validation items, by the rules of [`TrainJob::val_corpora`], and
/// [`TrainJob::unlabelled`]'s audio for training.
fn select_items(job: &TrainJob) -> Result<(Corpus, Corpus)> {
    let (mut train, val) = select_labelled_items(job)?;
    if job.unlabelled.is_empty() {
        return Ok((train, val));
    }
    let opts = CorpusOptions {
        manifest: job.manifest.clone(),
        unlabelled: true,
        ..CorpusOptions::default()
    };
    let unlabelled = scan_corpora(&job.unlabelled, &opts)?;
    train.roots.extend(unlabelled.roots);
    train.items.extend(unlabelled.items);
    train.skipped.extend(unlabelled.skipped);
    // Perturbed copies find their recording by name.
    let mut names = std::collections::HashSet::new();
    if let Some(twice) = train.items.iter().find(|i| !names.insert(&i.rel)) {
        return Err(TrainError::Invalid(format!(
            "two training files are both named {} (below different folders given): give each \
             folder once, or rename one",
            twice.rel.display()
        )));
    }
    Ok((train, val))
}

fn select_labelled_items(job: &TrainJob) -> Result<(Corpus, Corpus)> {
    let scan = |roots: &[PathBuf], speakers: &[String], exclude: &[String]| {
        let opts = CorpusOptions {
            speakers: speakers.to_vec(),
            exclude_speakers: exclude.to_vec(),
            manifest: job.manifest.clone(),
            unlabelled: false,
        };
        scan_corpora(roots, &opts).map_err(TrainError::from)
    };
    if !job.val_corpora.is_empty() {
        return Ok((
            scan(&job.corpora, &job.speakers, &[])?,
            scan(&job.val_corpora, &job.val_speakers, &[])?,
        ));
    }
    if !job.val_speakers.is_empty() {
        let train = scan(&job.corpora, &job.speakers, &job.val_speakers)?;
        let val = scan(&job.corpora, &job.val_speakers, &[])?;
        return Ok((train, val));
    }
    let all = scan(&job.corpora, &job.speakers, &[])?;
    if all.items.len() < 2 {
        return Err(TrainError::Invalid(
            "one file cannot be split into training and validation: add files or --val".into(),
        ));
    }
    let (train_items, val_items) = hold_out(all.items.clone(), HOLD_OUT_FRACTION, job.seed);
    let with = |items: Vec<CorpusItem>, skipped| Corpus {
        roots: all.roots.clone(),
        items,
        skipped,
        filtered_out: 0,
    };
    Ok((
        with(train_items, all.skipped.clone()),
        with(val_items, Vec::new()),
    ))
}

/// SHA-256 over the normalised data, so a resume can tell whether it sees the same run.
pub fn fingerprint(train_set: &Dataset, val_set: &Dataset) -> String {
    let mut h = Sha256::new();
    for (tag, data) in [(b'T', train_set), (b'V', val_set)] {
        h.update([tag]);
        for u in &data.utterances {
            h.update(u.name.as_bytes());
            h.update((u.steps() as u64).to_le_bytes());
            h.update(&u.labels);
            h.update(&u.phones);
            for x in &u.soft {
                h.update(x.to_le_bytes());
            }
            for x in &u.features {
                h.update(x.to_le_bytes());
            }
        }
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(TrainError::io("create", dir))?;
    }
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(TrainError::io("write", &tmp))?;
    std::fs::rename(&tmp, path).map_err(TrainError::io("write", path))
}
