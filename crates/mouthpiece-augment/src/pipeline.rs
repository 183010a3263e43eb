//! The whole augmentation run: features once per recording, then every planned pair in
//! parallel.

use std::collections::BTreeSet;

use rayon::prelude::*;

use mouthpiece_core::animator::{AnimatorStyle, VisemeTrack};
use mouthpiece_core::FeatureConfig;
use mouthpiece_io::audio::{load_audio, TARGET_RATE};
use mouthpiece_io::corpus::{reference_track, CorpusItem};

use crate::dtw::{dtw, DtwConfig};
use crate::error::AugmentError;
use crate::features::{dtw_frames, DtwFeatures, DtwFrames};
use crate::plan::{plan_pairs, Pair, PlanOptions, ReferenceSpec};
use crate::reject::{Bounds, Rejection};
use crate::transfer::{frame_count, transfer_track};

/// Everything that decides an augmentation run.
#[derive(Clone, Debug, PartialEq)]
pub struct AugmentConfig {
    /// The alignment's band and step pattern.
    pub dtw: DtwConfig,
    /// The features the alignment compares.
    pub features: DtwFeatures,
    /// The bounds past which a pair is rejected.
    pub bounds: Bounds,
    /// Which pairs are aligned.
    pub plan: PlanOptions,
    /// Frame rate of the tracks (the reference tracks' 24 fps).
    pub fps: u32,
    /// Rule-animator style for references that are phone labels.
    pub style: AnimatorStyle,
    /// Also align pairs whose durations are out of bounds (validation: to see what the bound
    /// rejects). They stay rejected.
    pub align_rejected: bool,
}

impl Default for AugmentConfig {
    fn default() -> Self {
        AugmentConfig {
            dtw: DtwConfig::default(),
            features: DtwFeatures::default(),
            bounds: Bounds::default(),
            plan: PlanOptions::default(),
            fps: 24,
            style: AnimatorStyle::Default,
            align_rejected: false,
        }
    }
}

impl AugmentConfig {
    /// Shortest run a transferred track may hold (the style's own rule).
    pub fn min_run(&self) -> usize {
        match self.style {
            AnimatorStyle::Default => 2,
            AnimatorStyle::Smooth => 3,
        }
    }
}

/// A recording as DTW sees it, computed once.
#[derive(Clone, Debug)]
pub struct Recording {
    /// Its DTW features.
    pub frames: DtwFrames,
    /// Its length in samples.
    pub samples: usize,
    /// Its length in seconds.
    pub duration_s: f64,
}

/// What happened to one pair.
#[derive(Clone, Debug)]
pub struct PairResult {
    /// The recordings aligned.
    pub pair: Pair,
    /// The reference's duration, in seconds.
    pub reference_s: f64,
    /// The target's duration, in seconds.
    pub target_s: f64,
    /// Target duration over reference duration.
    pub duration_ratio: f64,
    /// Normalised DTW cost, when an alignment was made.
    pub cost: Option<f64>,
    /// The band half-width, when an alignment was made.
    pub half_width: Option<usize>,
    /// Target frames at `fps`.
    pub target_frames: usize,
    /// Reference and target feature steps (for the linear baseline).
    pub steps: (usize, usize),
    /// The transferred track, when an alignment was made (also for rejected pairs when
    /// `align_rejected`).
    pub track: Option<VisemeTrack>,
    /// Why the pair was rejected, if it was.
    pub rejection: Option<Rejection>,
}

impl PairResult {
    /// Whether the pair passed the bounds.
    pub fn accepted(&self) -> bool {
        self.rejection.is_none()
    }
}

/// A run's results; `recordings[k]` and `references[k]` are indexed like the corpus items.
pub struct Outcome {
    /// Every pair planned, in order.
    pub pairs: Vec<PairResult>,
    /// Each item's DTW recording, where one was needed.
    pub recordings: Vec<Option<Result<Recording, AugmentError>>>,
    /// Each item's reference track, where one was needed.
    pub references: Vec<Option<Result<VisemeTrack, AugmentError>>>,
}

/// Plans the pairs of `items` and aligns them.
pub fn augment(items: &[CorpusItem], spec: &ReferenceSpec, config: &AugmentConfig) -> Outcome {
    let pairs = plan_pairs(items, spec, config.plan);
    run_pairs(items, &pairs, config)
}

/// Aligns the given pairs: features and reference tracks are computed once per recording (in
/// parallel), then the pairs in parallel.
pub fn run_pairs(items: &[CorpusItem], pairs: &[Pair], config: &AugmentConfig) -> Outcome {
    let used: BTreeSet<usize> = pairs.iter().flat_map(|p| [p.reference, p.target]).collect();
    let refs: BTreeSet<usize> = pairs.iter().map(|p| p.reference).collect();
    let feature_config = FeatureConfig::default();
    let recordings = compute(items.len(), &used, |k| {
        load_recording(&items[k], &feature_config, config.features)
    });
    let references = compute(items.len(), &refs, |k| {
        reference_track(&items[k], config.fps, config.style).map_err(AugmentError::from)
    });
    let pairs = pairs
        .par_iter()
        .map(|p| run_pair(*p, &recordings, &references, config))
        .collect();
    Outcome {
        pairs,
        recordings,
        references,
    }
}

/// `f(k)` for each k in `which`, in parallel, into a vector indexed by k.
fn compute<T: Send>(
    len: usize,
    which: &BTreeSet<usize>,
    f: impl Fn(usize) -> Result<T, AugmentError> + Sync,
) -> Vec<Option<Result<T, AugmentError>>> {
    let done: Vec<_> = which.par_iter().map(|&k| (k, f(k))).collect();
    let mut out: Vec<Option<Result<T, AugmentError>>> = (0..len).map(|_| None).collect();
    for (k, r) in done {
        out[k] = Some(r);
    }
    out
}

fn load_recording(
    item: &CorpusItem,
    config: &FeatureConfig,
    which: DtwFeatures,
) -> Result<Recording, AugmentError> {
    let audio = load_audio(&item.audio)?;
    let frames =
        dtw_frames(config, &audio.samples, which).map_err(|error| AugmentError::Features {
            file: item.audio.display().to_string(),
            error,
        })?;
    Ok(Recording {
        frames,
        samples: audio.samples.len(),
        duration_s: audio.duration_s,
    })
}

fn get<T>(v: &[Option<Result<T, AugmentError>>], k: usize) -> Result<&T, Rejection> {
    match &v[k] {
        Some(Ok(t)) => Ok(t),
        Some(Err(e)) => Err(Rejection::Error(e.to_string())),
        None => Err(Rejection::Error("not computed".into())),
    }
}

fn run_pair(
    pair: Pair,
    recordings: &[Option<Result<Recording, AugmentError>>],
    references: &[Option<Result<VisemeTrack, AugmentError>>],
    config: &AugmentConfig,
) -> PairResult {
    let mut result = PairResult {
        pair,
        reference_s: 0.0,
        target_s: 0.0,
        duration_ratio: f64::NAN,
        cost: None,
        half_width: None,
        target_frames: 0,
        steps: (0, 0),
        track: None,
        rejection: None,
    };
    if let Err(rejection) = align_pair(&mut result, recordings, references, config) {
        result.rejection = Some(rejection);
    }
    result
}

/// Fills `result` in; `Err` is the first reason the pair is rejected.
fn align_pair(
    result: &mut PairResult,
    recordings: &[Option<Result<Recording, AugmentError>>],
    references: &[Option<Result<VisemeTrack, AugmentError>>],
    config: &AugmentConfig,
) -> Result<(), Rejection> {
    let x = get(recordings, result.pair.reference)?;
    let y = get(recordings, result.pair.target)?;
    let reference = get(references, result.pair.reference)?;
    result.reference_s = x.duration_s;
    result.target_s = y.duration_s;
    result.target_frames = frame_count(y.samples, TARGET_RATE, config.fps);
    result.steps = (x.frames.frames, y.frames.frames);
    let duration = config.bounds.check_durations(x.duration_s, y.duration_s);
    result.duration_ratio = match &duration {
        Ok(r) => *r,
        Err(Rejection::DurationRatio { ratio, .. }) => *ratio,
        Err(_) => f64::NAN,
    };
    if duration.is_err() && !config.align_rejected {
        return duration.map(|_| ());
    }
    let alignment = dtw(&x.frames.data, &y.frames.data, x.frames.dim, &config.dtw)
        .map_err(|e| Rejection::NoPath(e.to_string()))?;
    result.cost = Some(alignment.normalised_cost);
    result.half_width = Some(alignment.half_width);
    let warp = alignment.target_to_reference();
    result.track = Some(transfer_track(
        reference,
        &warp,
        result.target_frames,
        config.min_run(),
    ));
    duration?;
    config.bounds.check_cost(alignment.normalised_cost)
}
