//! Corpus items to training sequences: features from the engine's own code (optionally cached),
//! targets from the items' reference tracks, and the normalisation statistics.
//!
//! An [`Utterance`] holds the features of its audio followed by [`TAIL_FRAMES`] frames of
//! silence, because the engine's `finish` pushes silence after a stream so that the last d
//! steps come out: training sees the same inputs for those steps.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use mouthpiece_core::animator::{AnimatorStyle, PhoneInterval};
use mouthpiece_core::features::{
    extract_warped_features, FeatureConfig, FeatureConfigError, FeatureMatrix, VocalTractWarp,
};
use mouthpiece_core::phones::phone_class;
use mouthpiece_core::ModelOutputs;
use mouthpiece_io::audio::decode_audio;
use mouthpiece_io::corpus::{read_phones, reference_track, Corpus, CorpusItem, LabelKind};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cache::FeatureCache;
use crate::error::LoadError;
use crate::rng::Rng;

/// Labels and features are per 10 ms step.
pub const STEPS_PER_SECOND: u32 = 100;

/// Frames of trailing silence kept after each utterance; the largest usable shift d.
pub const TAIL_FRAMES: usize = 32;

/// The output frame rate of the reference tracks that become training targets (the paper's and
/// the scoring convention's 24 fps).
pub const TARGET_FPS: u32 = 24;

/// One labelled recording, ready for training.
#[derive(Debug, Clone, PartialEq)]
pub struct Utterance {
    /// The item's relative path (`SF1/100001`), for messages.
    pub name: String,
    /// Speaker id (the item's parent folder or manifest entry).
    pub speaker: String,
    /// The index in its dataset of the recording it was made from: its own for a recording, the
    /// original's for a perturbed copy (see [`crate::copies`]). Each epoch trains on one
    /// utterance per source.
    pub source: usize,
    /// `(labels.len() + TAIL_FRAMES) × dim` values, row-major.
    pub features: Vec<f32>,
    /// The 12-set viseme index of each 10 ms step of the audio: the 24 fps reference track
    /// upsampled to 100 Hz.
    pub labels: Vec<u8>,
    /// The phone class of each step, when a recipe's auxiliary phone loss asked for them and
    /// the item has a `phones` tier; otherwise empty.
    pub phones: Vec<u8>,
    /// The teachers' viseme probabilities of each step, `steps × 12` values, when the run has
    /// teachers (`--teacher`, [`crate::teacher`]); otherwise empty.
    pub soft: Vec<f32>,
    /// Unlabelled audio (`--unlabelled`): the teachers' probabilities are its whole target, and
    /// `labels` their likeliest class once they have labelled it (zeros before).
    pub taught_only: bool,
}

impl Utterance {
    /// Number of 10 ms steps of audio (and of targets).
    pub fn steps(&self) -> usize {
        self.labels.len()
    }
}

/// A set of utterances with one feature dimension.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dataset {
    /// Values per feature frame.
    pub dim: usize,
    /// The recordings, in corpus order.
    pub utterances: Vec<Utterance>,
}

impl Dataset {
    /// Total 10 ms steps of audio.
    pub fn steps(&self) -> usize {
        self.utterances.iter().map(Utterance::steps).sum()
    }

    /// Total audio in minutes.
    pub fn minutes(&self) -> f64 {
        self.steps() as f64 / 6000.0
    }

    /// Applies `(x − mean) / std` to every frame.
    pub fn normalise(&mut self, stats: &NormStats) {
        let inv: Vec<f32> = stats.std.iter().map(|s| 1.0 / s).collect();
        for u in &mut self.utterances {
            for row in u.features.chunks_exact_mut(self.dim) {
                for ((x, m), s) in row.iter_mut().zip(&stats.mean).zip(&inv) {
                    *x = (*x - m) * s;
                }
            }
        }
    }
}

/// Per-dimension feature normalisation, stored in the model file.
#[derive(Debug, Clone, PartialEq)]
pub struct NormStats {
    /// Per-dimension mean.
    pub mean: Vec<f32>,
    /// Per-dimension standard deviation (at least 1e-4).
    pub std: Vec<f32>,
}

/// Standard deviations below this are raised to it, so constant dimensions do not explode.
const MIN_STD: f64 = 1e-4;

impl NormStats {
    /// Mean and standard deviation over the audio frames of `data` (not the silence tails),
    /// accumulated in f64 in a fixed order.
    pub fn compute(data: &Dataset) -> Self {
        let d = data.dim;
        let (mut sum, mut sq, mut n) = (vec![0.0f64; d], vec![0.0f64; d], 0usize);
        for u in &data.utterances {
            for row in u.features.chunks_exact(d).take(u.steps()) {
                for (k, &x) in row.iter().enumerate() {
                    sum[k] += f64::from(x);
                    sq[k] += f64::from(x) * f64::from(x);
                }
                n += 1;
            }
        }
        let n = n.max(1) as f64;
        let mean: Vec<f64> = sum.iter().map(|s| s / n).collect();
        let std = sq
            .iter()
            .zip(&mean)
            .map(|(q, m)| ((q / n - m * m).max(0.0).sqrt().max(MIN_STD)) as f32)
            .collect();
        NormStats {
            mean: mean.iter().map(|&m| m as f32).collect(),
            std,
        }
    }
}

/// A file that could not be used, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rejected {
    /// The audio file.
    pub path: PathBuf,
    /// Why it was not used, naming the offending file.
    pub reason: String,
}

/// What a load took in: the figures the trainer reports and the model's provenance records.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DataSummary {
    /// The corpus folders scanned.
    pub roots: Vec<PathBuf>,
    /// Files loaded.
    pub files: usize,
    /// Minutes of audio loaded.
    pub minutes: f64,
    /// 10 ms steps of audio loaded.
    pub steps: usize,
    /// Files per speaker.
    pub speakers: BTreeMap<String, usize>,
    /// Files per label kind (`textgrid`, `rhubarb`, …).
    pub label_kinds: BTreeMap<String, usize>,
    /// Files found but not used: unreadable or inconsistent audio or labels, and audio without
    /// labels.
    pub rejected: Vec<Rejected>,
    /// Non-fatal problems reported while decoding (clipping, near-silence, …).
    pub warnings: Vec<String>,
    /// Files whose features came from the cache.
    pub cache_hits: usize,
    /// The real folders (links followed) of the loaded audio files: where the recordings come
    /// from, whatever folder of links the corpus is (the licence and credit notes read them).
    #[serde(default)]
    pub audio_folders: BTreeSet<PathBuf>,
}

impl DataSummary {
    /// One line: files, minutes, speakers, label kinds.
    pub fn line(&self) -> String {
        let speakers: Vec<String> = self
            .speakers
            .iter()
            .map(|(s, n)| format!("{s} ({n})"))
            .collect();
        let kinds: Vec<String> = self
            .label_kinds
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        format!(
            "{} files, {:.1} min, {} speakers: {}; labels: {}",
            self.files,
            self.minutes,
            self.speakers.len(),
            speakers.join(" "),
            kinds.join(", ")
        )
    }
}

/// How items are turned into utterances.
#[derive(Debug, Clone)]
pub struct LoadOptions<'a> {
    /// The engine's feature configuration (the model's, when fine-tuning).
    pub features: FeatureConfig,
    /// Rule-animator style for phone labels.
    pub style: AnimatorStyle,
    /// The targets: viseme indices of the reference track, or phone classes.
    pub outputs: ModelOutputs,
    /// Where features are cached, if anywhere.
    pub cache: Option<&'a FeatureCache>,
    /// Also read each TextGrid item's phones as auxiliary targets ([`Utterance::phones`]).
    pub aux_phones: bool,
}

/// Loads every item of `corpus` (in parallel, in the current rayon pool), keeping the order.
/// Bad files are listed in the summary's `rejected` and left out.
pub fn load_corpus(corpus: &Corpus, opts: &LoadOptions<'_>) -> (Dataset, DataSummary) {
    let results: Vec<Result<Loaded, LoadError>> = corpus
        .items
        .par_iter()
        .map(|item| load_item(item, opts))
        .collect();
    let mut data = Dataset {
        dim: opts.features.dim(),
        utterances: Vec::new(),
    };
    let mut summary = DataSummary {
        roots: corpus.roots.clone(),
        ..DataSummary::default()
    };
    summary
        .rejected
        .extend(corpus.skipped.iter().map(|s| Rejected {
            path: s.path.clone(),
            reason: s.reason.clone(),
        }));
    for (item, result) in corpus.items.iter().zip(results) {
        match result {
            Ok(mut loaded) => {
                loaded.utterance.source = data.utterances.len();
                *summary.speakers.entry(item.speaker.clone()).or_default() += 1;
                *summary
                    .label_kinds
                    .entry(item.label_kind.id().into())
                    .or_default() += 1;
                summary.cache_hits += usize::from(loaded.cache_hit);
                summary.audio_folders.insert(real_folder(&item.audio));
                summary.warnings.extend(loaded.warnings);
                data.utterances.push(loaded.utterance);
            }
            Err(reason) => summary.rejected.push(Rejected {
                path: item.audio.clone(),
                reason: reason.to_string(),
            }),
        }
    }
    let without_phones = data
        .utterances
        .iter()
        .filter(|u| u.phones.is_empty())
        .count();
    if opts.aux_phones && without_phones > 0 {
        summary.warnings.push(format!(
            "{without_phones} of {} files have no phones tier (only TextGrid labels do); the \
             auxiliary phone loss leaves them out",
            data.utterances.len()
        ));
    }
    summary.files = data.utterances.len();
    summary.steps = data.steps();
    summary.minutes = data.minutes();
    (data, summary)
}

/// The folder `audio` really is in, links followed (as given where it cannot be resolved).
fn real_folder(audio: &Path) -> PathBuf {
    let real = audio.canonicalize().unwrap_or_else(|_| audio.to_path_buf());
    real.parent().map(Path::to_path_buf).unwrap_or_default()
}

struct Loaded {
    utterance: Utterance,
    cache_hit: bool,
    warnings: Vec<String>,
}

fn load_item(item: &CorpusItem, opts: &LoadOptions<'_>) -> Result<Loaded, LoadError> {
    let taught_only = item.label_kind == LabelKind::Unlabelled;
    let track = match taught_only {
        true => None,
        false => Some(reference_track(item, TARGET_FPS, opts.style)?),
    };
    let bytes = std::fs::read(&item.audio).map_err(LoadError::Read)?;
    let key = opts.cache.map(|c| c.key(&bytes));
    let cached = opts.cache.zip(key.as_deref()).and_then(|(c, k)| c.get(k));
    let cache_hit = cached.is_some();
    let (features, warnings) = match cached {
        Some(m) => (m, Vec::new()),
        None => {
            let (m, warnings) = compute_features(&bytes, &item.audio, &opts.features)?;
            if let (Some(cache), Some(key)) = (opts.cache, &key) {
                // A cache that cannot be written only costs time.
                let _ = cache.put(key, &m);
            }
            (m, warnings)
        }
    };
    let steps = features.frames.saturating_sub(TAIL_FRAMES);
    let labels = match (&track, opts.outputs) {
        (None, _) if steps == 0 => return Err(LoadError::NoAudio),
        // The teachers label it (`crate::teacher`).
        (None, _) => vec![0; steps],
        (Some(track), ModelOutputs::Visemes) => {
            check_durations(steps, track.frames.len(), item)?;
            track
                .upsample_to_steps(steps)
                .iter()
                .map(|v| v.index() as u8)
                .collect()
        }
        (Some(track), ModelOutputs::Phones) => {
            check_durations(steps, track.frames.len(), item)?;
            phone_labels(item, steps)?
        }
    };
    // Items without phones (labels other than TextGrids) are left out of the auxiliary loss;
    // load_corpus says how many.
    let phones = match opts.aux_phones && item.label_kind == LabelKind::TextGrid {
        true => phone_labels(item, steps)?,
        false => Vec::new(),
    };
    let utterance = Utterance {
        name: item.rel.display().to_string(),
        speaker: item.speaker.clone(),
        source: 0,
        features: features.data,
        labels,
        phones,
        soft: Vec::new(),
        taught_only,
    };
    Ok(Loaded {
        utterance,
        cache_hit,
        warnings,
    })
}

/// The phone class of each 10 ms step: the class of the `phones` interval containing the step's
/// centre (silence past the last interval). Only TextGrid items have phones.
fn phone_labels(item: &CorpusItem, steps: usize) -> Result<Vec<u8>, LoadError> {
    if item.label_kind != LabelKind::TextGrid {
        return Err(LoadError::NoPhones {
            labels: item.labels.clone(),
            kind: item.label_kind.id(),
        });
    }
    let phones = read_phones(&item.labels)?;
    let classes = phones
        .iter()
        .map(|p| phone_class(&p.label).map(|c| c as u8))
        .collect::<Result<Vec<u8>, _>>()
        .map_err(|error| LoadError::UnknownPhone {
            labels: item.labels.clone(),
            error,
        })?;
    Ok(step_classes(&phones, &classes, steps))
}

/// Samples interval classes at step centres in one pass over both (intervals are in order).
fn step_classes(intervals: &[PhoneInterval], classes: &[u8], steps: usize) -> Vec<u8> {
    let mut next = 0;
    (0..steps)
        .map(|s| {
            let centre = (s as f64 + 0.5) / f64::from(STEPS_PER_SECOND);
            while next < intervals.len() && intervals[next].end <= centre {
                next += 1;
            }
            match intervals.get(next) {
                Some(i) if i.start <= centre => classes[next],
                _ => 0,
            }
        })
        .collect()
}

/// Decodes `bytes` and extracts features of the audio followed by [`TAIL_FRAMES`] of silence.
pub fn compute_features(
    bytes: &[u8],
    path: &Path,
    config: &FeatureConfig,
) -> Result<(FeatureMatrix, Vec<String>), LoadError> {
    let (samples, warnings) = decode_samples(bytes, path, config)?;
    Ok((features_with_tail(&samples, config)?, warnings))
}

/// Decodes `bytes` (the file at `path`) to samples at the features' rate, with the decoder's
/// warnings.
pub fn decode_samples(
    bytes: &[u8],
    path: &Path,
    config: &FeatureConfig,
) -> Result<(Vec<f32>, Vec<String>), LoadError> {
    let ext = path.extension().and_then(|e| e.to_str());
    let audio = decode_audio(bytes, ext, &path.display().to_string())?;
    if audio.sample_rate != config.sample_rate {
        return Err(LoadError::Rate {
            found: audio.sample_rate,
            wanted: config.sample_rate,
        });
    }
    Ok((audio.samples, audio.warnings))
}

/// Features of `samples` followed by [`TAIL_FRAMES`] hops of silence.
pub fn features_with_tail(
    samples: &[f32],
    config: &FeatureConfig,
) -> Result<FeatureMatrix, FeatureConfigError> {
    warped_features_with_tail(samples, config, VocalTractWarp::NONE)
}

/// [`features_with_tail`] through a warped filterbank (augmentation).
pub fn warped_features_with_tail(
    samples: &[f32],
    config: &FeatureConfig,
    warp: VocalTractWarp,
) -> Result<FeatureMatrix, FeatureConfigError> {
    let steps = samples.len().div_ceil(config.hop);
    let mut padded = samples.to_vec();
    padded.resize((steps + TAIL_FRAMES) * config.hop, 0.0);
    extract_warped_features(config, &padded, warp)
}

/// Refuses label files that cannot belong to the audio: empty audio, or a track that ends well
/// before or after it.
fn check_durations(steps: usize, frames: usize, item: &CorpusItem) -> Result<(), LoadError> {
    let audio_s = steps as f64 / f64::from(STEPS_PER_SECOND);
    let labels_s = frames as f64 / f64::from(TARGET_FPS);
    if steps == 0 {
        return Err(LoadError::NoAudio);
    }
    if labels_s > audio_s + 0.5 || labels_s < 0.5 * audio_s {
        return Err(LoadError::Durations {
            labels: item.labels.clone(),
            labels_s,
            audio_s,
        });
    }
    Ok(())
}

/// Splits `items` into (train, validation) by holding out about `fraction` of them, chosen by
/// `seed` (for runs given no validation set).
pub fn hold_out(
    items: Vec<CorpusItem>,
    fraction: f64,
    seed: u64,
) -> (Vec<CorpusItem>, Vec<CorpusItem>) {
    let n_val = ((items.len() as f64 * fraction).round() as usize).clamp(1, items.len().max(2) - 1);
    let mut order: Vec<usize> = (0..items.len()).collect();
    Rng::derive(seed, "hold-out", 0).shuffle(&mut order);
    let mut is_val = vec![false; items.len()];
    for &i in &order[..n_val.min(items.len())] {
        is_val[i] = true;
    }
    let (val, train): (Vec<_>, Vec<_>) = items.into_iter().zip(is_val).partition(|(_, v)| *v);
    (
        train.into_iter().map(|(i, _)| i).collect(),
        val.into_iter().map(|(i, _)| i).collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use mouthpiece_core::features::extract_features;

    #[test]
    fn step_classes_sample_interval_centres_and_pad_with_silence() {
        let iv = |start: f64, end: f64| PhoneInterval {
            start,
            end,
            label: String::new(),
        };
        // 0–12 ms class 5, 12–31 ms class 7, then nothing: centres 5, 15, 25, 35, 45 ms.
        let intervals = [iv(0.0, 0.012), iv(0.012, 0.031)];
        assert_eq!(step_classes(&intervals, &[5, 7], 5), [5, 7, 7, 0, 0]);
        assert_eq!(step_classes(&[], &[], 2), [0, 0]);
    }

    #[test]
    fn norm_stats_ignore_the_tail_and_floor_the_std() {
        let u = Utterance {
            name: "a".into(),
            speaker: "s".into(),
            source: 0,
            // Two audio frames of dim 2, then a tail frame that must not count.
            features: vec![1.0, 5.0, 3.0, 5.0, 100.0, 100.0],
            labels: vec![0, 0],
            phones: Vec::new(),
            soft: Vec::new(),
            taught_only: false,
        };
        let data = Dataset {
            dim: 2,
            utterances: vec![u],
        };
        let stats = NormStats::compute(&data);
        assert_eq!(stats.mean, [2.0, 5.0]);
        assert_eq!(stats.std[0], 1.0);
        assert!((f64::from(stats.std[1]) - MIN_STD).abs() < 1e-9);
        let mut normed = data.clone();
        normed.normalise(&stats);
        assert_eq!(normed.utterances[0].features[..2], [-1.0, 0.0]);
    }

    #[test]
    fn features_have_a_silence_tail() {
        let config = FeatureConfig::default();
        let x = mouthpiece_core::features::synth::speech_like(16_000, 0.5, 1);
        let m = features_with_tail(&x, &config).unwrap();
        assert_eq!(m.frames, 50 + TAIL_FRAMES);
        // The audio frames are exactly the engine's (which also pads with silence).
        let plain = extract_features(&config, &x).unwrap();
        assert_eq!(m.data[..50 * 28], plain.data[..]);
    }
}
