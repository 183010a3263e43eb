//! Perturbed copies of the training recordings (signal-level augmentation, see
//! `mouthpiece_perturb`), and the per-epoch choice among a recording and its copies.
//!
//! Copy k of recording j is drawn from the recipe's [`AugmentSpec`] by the stream
//! `Rng::derive(seed, "augment", 16·j + k)`, so a run's copies depend only on its seed, data
//! and spec. Their features are cached like the originals', keyed by the draw's exact name.
//! Speed changes the length: the copy's target at step s is the original's at step
//! ⌊(s + ½)·factor⌋, so every label keeps its place in the speech.

use std::collections::HashMap;

use mouthpiece_core::features::VocalTractWarp;
use mouthpiece_io::corpus::Corpus;
use mouthpiece_perturb::{AugmentSpec, BabblePool, Draw, Rng};
use rayon::prelude::*;
use sha2::{Digest, Sha256};

use crate::batch::Segment;
use crate::dataset::{decode_samples, warped_features_with_tail, Dataset, LoadOptions, Utterance};
use crate::error::{CopyError, LoadError};

/// Largest number of copies per recording (the draw streams are numbered 16·j + k).
pub const MAX_COPIES: usize = 16;

/// What [`add_copies`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CopiesSummary {
    /// Copies added.
    pub added: usize,
    /// Of them, served by the feature cache.
    pub cache_hits: usize,
}

/// Appends `spec.copies` perturbed copies of every utterance of `data` (loaded from `corpus`
/// with `opts`). Babble is mixed from the other training recordings.
pub fn add_copies(
    data: &mut Dataset,
    corpus: &Corpus,
    opts: &LoadOptions<'_>,
    spec: &AugmentSpec,
    seed: u64,
) -> Result<CopiesSummary, LoadError> {
    let copies = spec.copies.min(MAX_COPIES);
    let plan: Vec<(usize, usize, Draw)> = (0..data.utterances.len())
        .flat_map(|j| (0..copies).map(move |k| (j, k)))
        .map(|(j, k)| {
            let mut rng = Rng::derive(seed, "augment", (MAX_COPIES * j + k) as u64);
            (j, k, spec.draw(&mut rng))
        })
        .collect();
    let sources = Sources::read(data, corpus)?;
    // Hashed only for the cache's keys.
    let babble_sources = opts
        .cache
        .map(|_| sources.fingerprint())
        .unwrap_or_default();
    let keys: Vec<Option<String>> = plan
        .iter()
        .map(|(j, _, d)| {
            let mixed = mixed_from(d, &babble_sources);
            opts.cache
                .map(|c| c.key_variant(&sources.bytes[*j], &d.id(), mixed))
        })
        .collect();
    let cached: Vec<Option<_>> = plan
        .par_iter()
        .zip(&keys)
        .map(|(_, key)| opts.cache.zip(key.as_deref()).and_then(|(c, k)| c.get(k)))
        .collect();
    let cache_hits = cached.iter().filter(|c| c.is_some()).count();
    let pool = match cache_hits < plan.len() {
        true => sources.decode(corpus, opts)?,
        false => BabblePool::default(),
    };
    let made: Vec<Utterance> = plan
        .par_iter()
        .zip(cached)
        .zip(&keys)
        .map(|(((j, _, draw), hit), key)| {
            let original = &data.utterances[*j];
            let features = match hit {
                Some(m) => m,
                None => {
                    let m = perturbed_features(&pool, *j, draw, opts).map_err(|error| {
                        LoadError::Copy {
                            name: original.name.clone(),
                            draw: draw.id(),
                            error,
                        }
                    })?;
                    if let (Some(cache), Some(key)) = (opts.cache, key) {
                        let _ = cache.put(key, &m);
                    }
                    m
                }
            };
            Ok(copy_of(original, *j, draw, features.data, data.dim))
        })
        .collect::<Result<_, LoadError>>()?;
    let added = made.len();
    data.utterances.extend(made);
    Ok(CopiesSummary { added, cache_hits })
}

/// The raw bytes of each utterance's audio file, in dataset order.
struct Sources {
    bytes: Vec<Vec<u8>>,
    items: Vec<usize>,
}

impl Sources {
    fn read(data: &Dataset, corpus: &Corpus) -> Result<Self, LoadError> {
        let by_name: HashMap<String, usize> = corpus
            .items
            .iter()
            .enumerate()
            .map(|(i, item)| (item.rel.display().to_string(), i))
            .collect();
        let items: Vec<usize> = data
            .utterances
            .iter()
            .map(|u| {
                by_name
                    .get(&u.name)
                    .copied()
                    .ok_or_else(|| LoadError::NotInCorpus(u.name.clone()))
            })
            .collect::<Result<_, _>>()?;
        let bytes = items
            .par_iter()
            .map(|&i| {
                let path = &corpus.items[i].audio;
                std::fs::read(path).map_err(|error| LoadError::ReadSource {
                    path: path.clone(),
                    error,
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Sources { bytes, items })
    }

    /// The recordings' bytes in order, hashed: what babble is mixed from.
    fn fingerprint(&self) -> [u8; 32] {
        let mut h = Sha256::new();
        for bytes in &self.bytes {
            h.update(Sha256::digest(bytes));
        }
        h.finalize().into()
    }

    /// Every recording decoded: the babble pool, whose recording j is utterance j's audio.
    fn decode(&self, corpus: &Corpus, opts: &LoadOptions<'_>) -> Result<BabblePool, LoadError> {
        let signals = self
            .items
            .par_iter()
            .zip(&self.bytes)
            .map(|(&i, bytes)| {
                decode_samples(bytes, &corpus.items[i].audio, &opts.features).map(|(s, _)| s)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(BabblePool::new(signals))
    }
}

/// What a copy is made of besides its own recording: the babble pool's recordings for babble.
fn mixed_from<'a>(draw: &Draw, babble_sources: &'a [u8; 32]) -> &'a [u8] {
    match draw.noise.is_some_and(|n| n.babble) {
        true => babble_sources,
        false => &[],
    }
}

fn perturbed_features(
    pool: &BabblePool,
    j: usize,
    draw: &Draw,
    opts: &LoadOptions<'_>,
) -> Result<mouthpiece_core::features::FeatureMatrix, CopyError> {
    let clean = pool.signal(j).ok_or(CopyError::Silent)?;
    let samples = draw.apply(clean, pool, Some(j))?;
    let warp = VocalTractWarp::new(f64::from(draw.vtlp)).ok_or(CopyError::Warp)?;
    Ok(warped_features_with_tail(&samples, &opts.features, warp)?)
}

/// The copy's utterance: its features, and the original's labels, phones and soft targets (if
/// the teachers labelled the original first: `Recipe::teach_from_clean`) moved by the speed
/// change.
fn copy_of(
    original: &Utterance,
    j: usize,
    draw: &Draw,
    features: Vec<f32>,
    dim: usize,
) -> Utterance {
    let steps = features.len() / dim - crate::dataset::TAIL_FRAMES;
    let factor = draw.speed_factor();
    let soft_width = original.soft.len() / original.steps().max(1);
    Utterance {
        name: format!("{} ({})", original.name, draw.id()),
        speaker: original.speaker.clone(),
        source: j,
        features,
        labels: moved_rows(&original.labels, 1, steps, factor),
        phones: moved_rows(&original.phones, 1, steps, factor),
        soft: moved_rows(&original.soft, soft_width, steps, factor),
        taught_only: original.taught_only,
    }
}

/// `steps` rows of `width` values for a copy `factor` times faster than `rows`: copy step s
/// shows original step ⌊(s + ½)·factor⌋ (the last one past the end). Empty `rows` stay empty.
fn moved_rows<T: Copy>(rows: &[T], width: usize, steps: usize, factor: f64) -> Vec<T> {
    let Some(last) = (rows.len() / width.max(1)).checked_sub(1) else {
        return Vec::new();
    };
    (0..steps)
        .flat_map(|s| {
            let from = (((s as f64 + 0.5) * factor) as usize).min(last);
            rows[from * width..(from + 1) * width].iter().copied()
        })
        .collect()
}

/// The segments of one utterance per source — the recording or one of its copies, chosen by
/// `rng` — for one epoch. Without copies, all of `segs`.
pub fn choose_copies(data: &Dataset, segs: &[Segment], rng: &mut Rng) -> Vec<Segment> {
    let mut members: Vec<Vec<usize>> = Vec::new();
    for (i, u) in data.utterances.iter().enumerate() {
        if members.len() <= u.source {
            members.resize(u.source + 1, Vec::new());
        }
        members[u.source].push(i);
    }
    if members.iter().all(|m| m.len() <= 1) {
        return segs.to_vec();
    }
    let mut chosen = vec![false; data.utterances.len()];
    for m in members.iter().filter(|m| !m.is_empty()) {
        chosen[m[rng.below(m.len())]] = true;
    }
    segs.iter().copied().filter(|s| chosen[s.utt]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::segments;

    fn utt(name: &str, source: usize, labels: Vec<u8>) -> Utterance {
        Utterance {
            name: name.into(),
            speaker: "s".into(),
            source,
            features: vec![0.0; labels.len() + crate::dataset::TAIL_FRAMES],
            labels,
            phones: Vec::new(),
            soft: Vec::new(),
            taught_only: false,
        }
    }

    #[test]
    fn each_epoch_trains_on_one_version_of_every_recording() {
        let data = Dataset {
            dim: 1,
            utterances: vec![
                utt("a", 0, vec![1; 4]),
                utt("b", 1, vec![2; 3]),
                utt("a copy", 0, vec![1; 5]),
                utt("b copy", 1, vec![2; 2]),
            ],
        };
        let segs = segments(&data, Some(2));
        let mut seen = [false; 4];
        for epoch in 0..20 {
            let chosen = choose_copies(&data, &segs, &mut Rng::derive(1, "copies", epoch));
            let utts: std::collections::BTreeSet<usize> = chosen.iter().map(|s| s.utt).collect();
            assert_eq!(utts.len(), 2, "one version per source");
            let sources: std::collections::BTreeSet<usize> =
                utts.iter().map(|&u| data.utterances[u].source).collect();
            assert_eq!(sources.len(), 2);
            // Every segment of a chosen utterance is kept.
            for &u in &utts {
                let all = segs.iter().filter(|s| s.utt == u).count();
                assert_eq!(chosen.iter().filter(|s| s.utt == u).count(), all);
                seen[u] = true;
            }
        }
        assert!(
            seen.iter().all(|&s| s),
            "originals and copies are all drawn"
        );
    }

    #[test]
    fn without_copies_every_segment_is_kept() {
        let data = Dataset {
            dim: 1,
            utterances: vec![utt("a", 0, vec![1; 4]), utt("b", 1, vec![2; 3])],
        };
        let segs = segments(&data, None);
        assert_eq!(choose_copies(&data, &segs, &mut Rng::new(3)), segs);
    }

    #[test]
    fn a_faster_copy_keeps_each_label_in_its_place() {
        // 10 steps of labels 0..10; a copy 1.25× faster lasts 8 steps, and step s shows the
        // label of original step ⌊(s + ½)·1.25⌋.
        let original = Utterance {
            phones: (20..30).collect(),
            ..utt("a", 0, (0..10).collect())
        };
        let draw = Draw {
            speed: 1.25,
            vtlp: 1.0,
            noise: None,
            rt60_s: None,
            phone: false,
            seed: 0,
        };
        let features = vec![0.0; 8 + crate::dataset::TAIL_FRAMES];
        let copy = copy_of(&original, 0, &draw, features.clone(), 1);
        assert_eq!(copy.labels, [0, 1, 3, 4, 5, 6, 8, 9]);
        assert_eq!(
            copy.phones,
            [20, 21, 23, 24, 25, 26, 28, 29],
            "the phones move alike"
        );
        assert!(
            copy.soft.is_empty(),
            "the teachers label it as they hear it"
        );
        // Soft targets of the original (two values a step) move row by row.
        let taught = Utterance {
            soft: (0..20).map(|v| v as f32).collect(),
            ..original
        };
        let copy = copy_of(&taught, 0, &draw, features, 1);
        let rows: Vec<f32> = [0, 1, 3, 4, 5, 6, 8, 9]
            .iter()
            .flat_map(|&r| [2.0 * r as f32, 2.0 * r as f32 + 1.0])
            .collect();
        assert_eq!(copy.soft, rows);
        assert_eq!(copy.source, 0);
        assert!(copy.name.starts_with("a (speed 1.25"));
    }
}
