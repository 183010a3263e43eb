//! # mouthpiece-eval
//!
//! Scores lip sync against a labelled corpus by the conventions of
//! `shared/reference/visemes.md`, agreeing with the reference scorer `shared/tools/score.py` to
//! the frame:
//!
//! - [`score`]: per-frame counts of one file ([`score_tracks`]) and their sums.
//! - [`evaluate`]: the full streaming engine (feature extraction, LSTM, output filter) on every
//!   file of a corpus, in parallel, plus any other systems' cue files side by side; or any
//!   other [`LipSyncer`] (phone recognition, which `mouthpiece-sync` has) in its place.
//! - [`report`]: text tables, confusion matrices, JSON and confusion heat maps (PNG, drawn by
//!   `mouthpiece-plot`).

pub mod compare;
pub mod report;
pub mod score;

use std::path::{Path, PathBuf};

use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_core::{
    check_runnable, sync_samples, EngineConfig, EngineError, Fps, Model, Viseme,
};
use mouthpiece_io::audio::load_audio;
use mouthpiece_io::corpus::{reference_track, Corpus, CorpusItem, SkippedFile};
use mouthpiece_io::CueError;
use mouthpiece_perturb::{BabblePool, Condition, PerturbError};
use rayon::prelude::*;

pub use score::{score_tracks, Counts, Prediction, UnknownShape};

/// How a corpus is evaluated.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalOptions {
    /// Scoring and engine output frame rate (the convention: 24).
    pub fps: u32,
    /// Rule-animator style of the reference tracks.
    pub style: AnimatorStyle,
    /// Folders of other systems' cue files (`<dir>/<rel>.tsv` or `.json`) scored on the same
    /// frames.
    pub compare: Vec<PathBuf>,
    /// The listening condition the engine's input is put through (noise, room, telephone
    /// band); cue files of other systems are scored as they are.
    pub condition: Condition,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            fps: 24,
            style: AnimatorStyle::Default,
            compare: Vec::new(),
            condition: Condition::Clean,
        }
    }
}

/// Why an evaluation could not start, or a file of another system could not be scored (the
/// problems of single files are reported in the results, not as errors of the run).
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The engine cannot run with these options (an unsupported frame rate).
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// Another system's cue file could not be read.
    #[error(transparent)]
    Cues(#[from] CueError),
    /// Another system's cue file uses shapes of no known chart.
    #[error(
        "{file}: shape {shape:?} is not a 12-set name or Rhubarb letter (A-H, X), and one file \
         cannot mix the two"
    )]
    UnknownChart {
        /// The cue file.
        file: String,
        /// The first shape name of no chart.
        shape: String,
    },
}

/// A file's audio could not be put through the listening condition (the file fails, the run
/// goes on).
#[derive(Debug, thiserror::Error)]
#[error("{}: {condition} condition: {error}", file.display())]
pub struct ConditionError {
    /// The audio file.
    pub file: PathBuf,
    /// The condition it was to be heard under.
    pub condition: Condition,
    /// Why it could not be.
    pub error: PerturbError,
}

/// What the evaluation runs on each file's audio: a lip-sync model through the streaming
/// engine ([`Model`]'s implementation), or anything else that turns 16 kHz samples into one
/// viseme per frame.
pub trait LipSyncer: Sync {
    /// Fails, before any file is decoded, when it cannot run with `config`.
    fn check(&self, config: EngineConfig) -> Result<(), EngineError>;
    /// The viseme of every frame at `config.fps` that starts within `samples` (at
    /// `config.input_rate`); an error is a sentence without the file's name.
    fn frames(&self, config: EngineConfig, samples: &[f32]) -> Result<Vec<Viseme>, String>;
}

impl LipSyncer for Model {
    fn check(&self, config: EngineConfig) -> Result<(), EngineError> {
        check_runnable(self, config)
    }

    fn frames(&self, config: EngineConfig, samples: &[f32]) -> Result<Vec<Viseme>, String> {
        let events = sync_samples(self, config, samples).map_err(|e| e.to_string())?;
        Ok(events.iter().map(|e| e.viseme).collect())
    }
}

/// A scored system: the engine, or a folder of cue files.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum System {
    /// Mouthpiece's engine: the evaluated model (or other [`LipSyncer`]).
    Engine,
    /// Cue files under this folder.
    CueFiles(PathBuf),
}

impl System {
    /// A short name for tables: `mouthpiece`, or the folder.
    pub fn name(&self) -> String {
        match self {
            System::Engine => "mouthpiece".into(),
            System::CueFiles(dir) => dir.display().to_string(),
        }
    }
}

/// What one system gave for one file.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The output was scored.
    Scored(Box<Counts>),
    /// The system has no output for the file (a compare folder without `<rel>.tsv`).
    Missing,
    /// The output could not be produced or read; the message names the file.
    Failed(String),
}

/// One evaluated corpus file.
#[derive(Clone, Debug, PartialEq)]
pub struct FileEval {
    /// The item's path relative to its corpus root, without extension.
    pub rel: PathBuf,
    /// The item's speaker.
    pub speaker: String,
    /// The speaker's gender (`F`, `M`) when known.
    pub gender: Option<char>,
    /// Reference frames.
    pub frames: usize,
    /// One outcome per [`EvalReport::systems`] entry.
    pub outcomes: Vec<Outcome>,
    /// Suspicious but usable input (audio warnings, labels not covering the audio).
    pub warnings: Vec<String>,
}

/// The result of an evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalReport {
    /// Scoring frame rate.
    pub fps: u32,
    /// Rule-animator style of the reference tracks.
    pub style: AnimatorStyle,
    /// The scored systems, in column order: the engine first when a model was given.
    pub systems: Vec<System>,
    /// Files with a reference track, in corpus order.
    pub files: Vec<FileEval>,
    /// Audio files the corpus scan left out (no labels).
    pub skipped: Vec<SkippedFile>,
    /// Files whose reference track could not be built (malformed labels, unknown phones).
    pub failed: Vec<SkippedFile>,
}

/// Runs the full engine on every file of `corpus` and scores it, together with the cue files
/// of `opts.compare`.
pub fn evaluate(
    model: &Model,
    corpus: &Corpus,
    opts: &EvalOptions,
) -> Result<EvalReport, EvalError> {
    evaluate_with_progress(Some(model as &dyn LipSyncer), corpus, opts, &|_| {})
}

/// Scores only the cue files of `opts.compare` (no engine): what `score.py` does.
pub fn score_cue_dirs(corpus: &Corpus, opts: &EvalOptions) -> EvalReport {
    evaluate_with_progress(None, corpus, opts, &|_| {}).expect("no engine, no engine error")
}

/// [`evaluate`] (or [`score_cue_dirs`] without a model) calling `progress` after each file.
pub fn evaluate_with_progress(
    model: Option<&dyn LipSyncer>,
    corpus: &Corpus,
    opts: &EvalOptions,
    progress: &(dyn Fn(&CorpusItem) + Sync),
) -> Result<EvalReport, EvalError> {
    let config = EngineConfig {
        fps: Fps::from(opts.fps),
        input_rate: mouthpiece_io::audio::TARGET_RATE,
    };
    if let Some(model) = model {
        // Fails on an unsupported frame rate before any file is decoded.
        model.check(config)?;
    }
    let mut systems: Vec<System> = model.map(|_| System::Engine).into_iter().collect();
    systems.extend(opts.compare.iter().cloned().map(System::CueFiles));
    let input = EngineInput {
        condition: opts.condition,
        babble: babble_pool(model.is_some(), corpus, opts.condition),
    };
    let results: Vec<Result<FileEval, SkippedFile>> = corpus
        .items
        .par_iter()
        .enumerate()
        .map(|(index, item)| {
            let result = evaluate_item(model, (index, item), opts, &systems, &input);
            progress(item);
            result
        })
        .collect();
    let (mut files, mut failed) = (Vec::new(), Vec::new());
    for result in results {
        match result {
            Ok(file) => files.push(file),
            Err(skip) => failed.push(skip),
        }
    }
    Ok(EvalReport {
        fps: opts.fps,
        style: opts.style,
        systems,
        files,
        skipped: corpus.skipped.clone(),
        failed,
    })
}

/// What the engine hears: each file under the evaluation's condition.
struct EngineInput {
    condition: Condition,
    /// Every file's audio when the condition is babble (file i is recording i), else empty.
    babble: BabblePool,
}

impl EngineInput {
    /// The decoded samples of file `index` under the condition; the noise and room are seeded by
    /// the file's relative path, so a file's degradation is the same in every run and order.
    fn prepare(
        &self,
        index: usize,
        item: &CorpusItem,
        samples: Vec<f32>,
    ) -> Result<Vec<f32>, ConditionError> {
        if self.condition == Condition::Clean {
            return Ok(samples);
        }
        let seed = item
            .rel
            .to_string_lossy()
            .bytes()
            .fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
                (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
            });
        self.condition
            .apply(&samples, &self.babble, Some(index), seed)
            .map_err(|error| ConditionError {
                file: item.audio.clone(),
                condition: self.condition,
                error,
            })
    }
}

/// The corpus's audio as a babble pool, when the engine runs under babble (files that cannot
/// be decoded are silent recordings there, never mixed in).
fn babble_pool(engine: bool, corpus: &Corpus, condition: Condition) -> BabblePool {
    if !engine || !condition.needs_babble() {
        return BabblePool::default();
    }
    let signals = corpus
        .items
        .par_iter()
        .map(|item| load_audio(&item.audio).map_or_else(|_| Vec::new(), |a| a.samples))
        .collect();
    BabblePool::new(signals)
}

fn evaluate_item(
    model: Option<&dyn LipSyncer>,
    (index, item): (usize, &CorpusItem),
    opts: &EvalOptions,
    systems: &[System],
    input: &EngineInput,
) -> Result<FileEval, SkippedFile> {
    let reference = reference_track(item, opts.fps, opts.style).map_err(|e| SkippedFile {
        path: item.labels.clone(),
        reason: e.to_string(),
    })?;
    let mut warnings = Vec::new();
    let outcomes = systems
        .iter()
        .map(|system| match system {
            System::Engine => {
                let model = model.expect("the engine is a system only with a model");
                let file = (index, item);
                engine_outcome(
                    model,
                    file,
                    input,
                    opts.fps,
                    &reference.frames,
                    &mut warnings,
                )
            }
            System::CueFiles(dir) => cue_file_outcome(dir, item, opts.fps, &reference.frames),
        })
        .collect();
    Ok(FileEval {
        rel: item.rel.clone(),
        speaker: item.speaker.clone(),
        gender: item.gender,
        frames: reference.frames.len(),
        outcomes,
        warnings,
    })
}

/// Decodes the audio, applies the condition, runs the engine over it and scores the frames it
/// gives.
fn engine_outcome(
    model: &dyn LipSyncer,
    (index, item): (usize, &CorpusItem),
    input: &EngineInput,
    fps: u32,
    reference: &[Viseme],
    warnings: &mut Vec<String>,
) -> Outcome {
    let audio = match load_audio(&item.audio) {
        Ok(audio) => audio,
        Err(e) => return Outcome::Failed(e.to_string()),
    };
    warnings.extend(audio.warnings.iter().cloned());
    let config = EngineConfig {
        fps: Fps::from(fps),
        input_rate: audio.sample_rate,
    };
    let samples = match input.prepare(index, item, audio.samples) {
        Ok(samples) => samples,
        Err(e) => return Outcome::Failed(e.to_string()),
    };
    let predicted = match model.frames(config, &samples) {
        Ok(frames) => frames,
        Err(e) => return Outcome::Failed(format!("{}: {e}", item.audio.display())),
    };
    if predicted.len().abs_diff(reference.len()) > 1 {
        warnings.push(coverage_warning(
            item,
            fps,
            predicted.len(),
            reference.len(),
        ));
    }
    Outcome::Scored(Box::new(score_tracks(
        reference,
        &Prediction::Visemes(predicted),
    )))
}

fn coverage_warning(
    item: &CorpusItem,
    fps: u32,
    audio_frames: usize,
    label_frames: usize,
) -> String {
    let secs = |n: usize| n as f64 / f64::from(fps);
    format!(
        "{}: the labels cover {:.2} s and the audio {:.2} s; the labels' frames are scored",
        item.labels.display(),
        secs(label_frames),
        secs(audio_frames)
    )
}

fn cue_file_outcome(dir: &Path, item: &CorpusItem, fps: u32, reference: &[Viseme]) -> Outcome {
    let Some(path) = compare::find_output(dir, item) else {
        return Outcome::Missing;
    };
    match compare::load_prediction(&path, fps, reference.len()) {
        Ok(prediction) => Outcome::Scored(Box::new(score_tracks(reference, &prediction))),
        Err(e) => Outcome::Failed(e.to_string()),
    }
}
