//! # mouthpiece-align
//!
//! Transcript mode: an animator's script makes the mouths follow the words, and a wrong or
//! partial script never makes them worse than the audio alone.
//!
//! ```text
//! script text ─► Script (words; numbers spoken; stage directions dropped; CMUdict, else
//!   letter-to-sound) ─► Graph (left-to-right HMM: optional pauses, alternative pronunciations,
//!   ≥ 30 ms a phone) ─► Viterbi through the phone model's posteriors ─► Alignment (phones and
//!   words with times and scores; regions that are not credible) ─► visemes: the rule animator
//!   where the alignment is credible, the audio-only visemes elsewhere
//! ```
//!
//! No I/O: the caller (`mouthpiece_sync::sync_transcript`) reads the script, runs the phone
//! model and the audio-only model, and hands on the [`Note`]s.

mod credibility;
mod graph;
mod letters;
mod lexicon;
mod notes;
mod numbers;
mod posteriors;
mod script;
mod viterbi;

pub use credibility::TimeRange;
pub use letters::letter_to_sound;
pub use lexicon::{Lexicon, Pronunciation};
pub use notes::Note;
pub use numbers::{cardinal, number_words, ordinal, year};
pub use posteriors::{PhonePosteriors, PosteriorError};
pub use script::{Script, ScriptWord};

use std::convert::Infallible;

use mouthpiece_core::animator::{animate, merge_short_runs, AnimatorStyle, PhoneInterval};
use mouthpiece_core::phones::PHONE_CLASSES;
use mouthpiece_core::Viseme;

/// The aligner's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignConfig {
    /// The shortest a phone may be, in model steps (3 = 30 ms).
    pub min_phone_steps: usize,
    /// A word or pause is credible when its aligned phones are, on average per step, at most
    /// this far (natural log) below the free phone loop's best path, counting only the steps
    /// where the two would show different visemes (`credibility::deficits`). On the dev speakers
    /// (docs/transcript.md) 2.5 kept 0.5 points more frames of the own scripts on the reference
    /// than 2 and refused as much of the wrong ones; 3 kept 0.3 more again, but with
    /// posteriors a third of whose steps are confused (`tests/vcc_oracle.rs`, a stand-in for a
    /// voice the phone model knows less well) wrong scripts then cost more than a point. With
    /// deficits counted by mouths, any bound above 2.5 (also one that grows for short words)
    /// keeps a word the speaker did not say in the fixture test (`tests/align.rs`, "banana").
    pub max_deficit: f32,
    /// Below this share of credible speech the whole file is animated from the audio alone.
    pub min_credible_share: f64,
    /// The bound a unit must keep to count as credible in that share. Stricter than
    /// `max_deficit`: another sentence's script has short words that fit by chance, and with
    /// deficits counted only where the mouths differ, a share at 2.5 let 12 of the oracle
    /// test's 108 wrong scripts through with a third of the steps confused (`tests/vcc_oracle.rs`).
    pub share_max_deficit: f32,
    /// How far (seconds) the search follows a path off a constant speaking rate in long files.
    pub band_s: f64,
    /// The power of the prior each posterior is divided by (0: the posteriors as they are, 1:
    /// the scaled likelihoods of hybrid recognisers). Below 1 is the usual choice there too: on
    /// the dev speakers (train-split models, docs/transcript.md) 0.7 put 0.5 points more frames
    /// on the reference than 1.0, and 0.5, 0.85 and 1.3 were between.
    pub prior_scale: f32,
    /// Added to the natural-log probabilities of B, M and P (the phones that close the lips)
    /// before [`recognise`] searches the free phone loop: raising them e^bias-fold as a lip-sync
    /// model's closed-lips bias raises M. Not used by [`align`]: a script names its closures.
    pub closed_lips_bias: f32,
}

impl Default for AlignConfig {
    fn default() -> Self {
        AlignConfig {
            min_phone_steps: 3,
            max_deficit: 2.5,
            min_credible_share: 0.5,
            share_max_deficit: 2.0,
            band_s: 30.0,
            prior_scale: 0.7,
            closed_lips_bias: 0.0,
        }
    }
}

/// One aligned phone or pause.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignedPhone {
    /// Start, in seconds.
    pub start: f64,
    /// End, in seconds.
    pub end: f64,
    /// Its class name in [`PHONE_CLASSES`] (`sil` for a pause).
    pub phone: &'static str,
    /// The index in [`Alignment::words`] of its word; `None` for a pause.
    pub word: Option<usize>,
    /// Mean natural-log posterior of the phone over its steps.
    pub score: f32,
}

/// One aligned script word.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignedWord {
    /// The word.
    pub text: String,
    /// Start, in seconds.
    pub start: f64,
    /// End, in seconds.
    pub end: f64,
    /// Mean natural-log posterior of its phones over its steps.
    pub score: f32,
    /// Whether the alignment is trusted here.
    pub credible: bool,
}

/// A script aligned to audio.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Alignment {
    /// The phones and pauses in time order, covering the audio's steps without gaps (empty
    /// when nothing could be aligned).
    pub phones: Vec<AlignedPhone>,
    /// The script's words in order.
    pub words: Vec<AlignedWord>,
    /// Where the audio-only visemes are used instead.
    pub fallback: Vec<TimeRange>,
    /// The script's notes, then the alignment's.
    pub notes: Vec<Note>,
    /// Seconds covered (steps × step).
    pub duration: f64,
}

/// Aligns `script` to the audio whose phone posteriors are `posteriors`.
pub fn align(script: &Script, posteriors: &PhonePosteriors<'_>, config: &AlignConfig) -> Alignment {
    let steps = posteriors.steps();
    let step_s = posteriors.step_s();
    let duration = steps as f64 * step_s;
    let mut alignment = Alignment {
        notes: script.notes.clone(),
        duration,
        ..Alignment::default()
    };
    let whole = TimeRange {
        start: 0.0,
        end: duration,
    };
    if script.words.is_empty() {
        alignment.fallback.push(whole);
        return alignment;
    }
    let g = graph::Graph::build(&script.words, config.min_phone_steps);
    let log_probs = posteriors.log_probs();
    let band = (config.band_s / step_s).ceil() as usize;
    let path = match (g.min_steps <= steps)
        .then(|| {
            viterbi::best_path(
                &g,
                &posteriors.scaled_log_probs(config.prior_scale),
                PHONE_CLASSES.len(),
                band,
            )
        })
        .flatten()
    {
        Some(path) => path,
        None => {
            alignment.notes.push(Note::ScriptTooLong {
                phones: g.min_steps / config.min_phone_steps.max(1),
                seconds: duration,
            });
            alignment.fallback.push(whole);
            return alignment;
        }
    };
    let classes: Vec<u8> = path.iter().map(|&s| g.states[s as usize].class).collect();
    let segments: Vec<u32> = path.iter().map(|&s| g.states[s as usize].segment).collect();
    alignment.phones = phone_runs(&g, &segments, &classes, &log_probs, step_s);
    // The loop fits wherever the script did (its shortest path is one phone).
    let free = free_loop_classes(&log_probs, steps, config.min_phone_steps)
        .unwrap_or_else(|| classes.clone());
    let deficits = credibility::deficits(&log_probs, &classes, &free, PHONE_CLASSES.len());
    let verdict = credibility::judge(&alignment.phones, &deficits, step_s, config);
    alignment.words = script
        .words
        .iter()
        .enumerate()
        .map(|(w, word)| aligned_word(w, word, &alignment.phones, &verdict))
        .collect();
    if verdict.credible_share < config.min_credible_share {
        alignment.notes.push(Note::ScriptMismatch {
            credible: verdict.credible_share,
        });
        alignment.words.iter_mut().for_each(|w| w.credible = false);
        alignment.fallback.push(whole);
        return alignment;
    }
    for region in &verdict.regions {
        alignment.notes.push(Note::Fallback {
            start: region.start,
            end: region.end,
            words: words_in(&alignment.words, region),
        });
    }
    alignment.fallback = verdict.regions;
    alignment
}

/// The phones the audio sounds like, with no script: the free phone loop's best path (any
/// phone after any other, each at least `config.min_phone_steps` long), the path a script's is
/// judged against. No words; empty when there are fewer steps than one phone's minimum.
/// What `mouthpiece label` writes as pseudo-labels for training on unlabelled voices.
pub fn recognise(posteriors: &PhonePosteriors<'_>, config: &AlignConfig) -> Alignment {
    let mut log_probs = posteriors.log_probs();
    raise_closures(&mut log_probs, config.closed_lips_bias);
    let steps = posteriors.steps();
    let phones = match free_loop_path(&log_probs, steps, config.min_phone_steps) {
        Some((free_loop, path)) => {
            let classes: Vec<u8> = path
                .iter()
                .map(|&s| free_loop.states[s as usize].class)
                .collect();
            let segments: Vec<u32> = path
                .iter()
                .map(|&s| free_loop.states[s as usize].segment)
                .collect();
            phone_runs(
                &free_loop,
                &segments,
                &classes,
                &log_probs,
                posteriors.step_s(),
            )
        }
        None => Vec::new(),
    };
    Alignment {
        phones,
        duration: steps as f64 * posteriors.step_s(),
        ..Alignment::default()
    }
}

/// Adds `bias` to every step's log-probabilities of the phones that close the lips.
fn raise_closures(log_probs: &mut [f32], bias: f32) {
    if bias == 0.0 {
        return;
    }
    let closures: Vec<usize> = (0..PHONE_CLASSES.len())
        .filter(|&k| matches!(PHONE_CLASSES[k], "B" | "M" | "P"))
        .collect();
    for row in log_probs.chunks_exact_mut(PHONE_CLASSES.len()) {
        for &k in &closures {
            row[k] += bias;
        }
    }
}

/// The free phone loop and the states of its best path through `log_probs`.
fn free_loop_path(
    log_probs: &[f32],
    steps: usize,
    min_phone_steps: usize,
) -> Option<(graph::Graph, Vec<u32>)> {
    let free_loop = graph::Graph::phone_loop(PHONE_CLASSES.len(), min_phone_steps);
    let path = viterbi::best_path(&free_loop, log_probs, PHONE_CLASSES.len(), steps)?;
    Some((free_loop, path))
}

/// Each step's phone on the free phone loop's best path.
fn free_loop_classes(log_probs: &[f32], steps: usize, min_phone_steps: usize) -> Option<Vec<u8>> {
    let (free_loop, path) = free_loop_path(log_probs, steps, min_phone_steps)?;
    Some(
        path.iter()
            .map(|&s| free_loop.states[s as usize].class)
            .collect(),
    )
}

/// The aligned path as phones: a run of steps in one segment is one phone.
fn phone_runs(
    g: &graph::Graph,
    segments: &[u32],
    classes: &[u8],
    log_probs: &[f32],
    step_s: f64,
) -> Vec<AlignedPhone> {
    let c = PHONE_CLASSES.len();
    let mut phones: Vec<AlignedPhone> = Vec::new();
    let mut start = 0;
    for t in 1..=segments.len() {
        if t < segments.len() && segments[t] == segments[start] {
            continue;
        }
        let seg = g.segments[segments[start] as usize];
        let score = (start..t)
            .map(|u| log_probs[u * c + classes[u] as usize])
            .sum::<f32>()
            / (t - start) as f32;
        phones.push(AlignedPhone {
            start: start as f64 * step_s,
            end: t as f64 * step_s,
            phone: PHONE_CLASSES[seg.class as usize],
            word: seg.word.map(|w| w as usize),
            score,
        });
        start = t;
    }
    phones
}

fn aligned_word(
    w: usize,
    word: &ScriptWord,
    phones: &[AlignedPhone],
    verdict: &credibility::Verdict,
) -> AlignedWord {
    let mine: Vec<&AlignedPhone> = phones.iter().filter(|p| p.word == Some(w)).collect();
    let (start, end) = match (mine.first(), mine.last()) {
        (Some(first), Some(last)) => (first.start, last.end),
        _ => (0.0, 0.0),
    };
    let steps: f64 = mine.iter().map(|p| p.end - p.start).sum();
    let score = mine
        .iter()
        .map(|p| p.score as f64 * (p.end - p.start))
        .sum::<f64>()
        / steps.max(f64::MIN_POSITIVE);
    AlignedWord {
        text: word.text.clone(),
        start,
        end,
        score: score as f32,
        credible: !verdict.overlaps(start, end),
    }
}

fn words_in(words: &[AlignedWord], region: &TimeRange) -> String {
    let inside: Vec<&str> = words
        .iter()
        .filter(|w| w.start < region.end && w.end > region.start)
        .map(|w| w.text.as_str())
        .collect();
    inside.join(" ")
}

impl Alignment {
    /// The phones as the rule animator takes them (pauses labelled `sil`).
    pub fn phone_intervals(&self) -> Vec<PhoneInterval> {
        self.phones
            .iter()
            .map(|p| PhoneInterval {
                start: p.start,
                end: p.end,
                label: p.phone.to_string(),
            })
            .collect()
    }

    /// The viseme track at `fps`: the rule animator's visemes of the aligned phones where the
    /// alignment is credible, `audio_only[k]` in frames whose centre falls back; as many frames
    /// as `audio_only`, and still no viseme lasting a single frame.
    pub fn visemes(&self, audio_only: &[Viseme], fps: u32) -> Vec<Viseme> {
        let given = |_: &[bool]| Ok::<_, Infallible>(audio_only.to_vec());
        match self.visemes_with(audio_only.len(), fps, given) {
            Ok(frames) => frames,
            Err(never) => match never {},
        }
    }

    /// Which of `frame_count` frames at `fps` fall back to the audio-only visemes: those whose
    /// centre is in a [`Alignment::fallback`] range.
    pub fn falls_back(&self, frame_count: usize, fps: u32) -> Vec<bool> {
        (0..frame_count)
            .map(|k| {
                let centre = (k as f64 + 0.5) / fps as f64;
                self.fallback
                    .iter()
                    .any(|r| r.start <= centre && centre < r.end)
            })
            .collect()
    }

    /// [`Alignment::visemes`] of `frame_count` frames, asking `audio_only` for the audio-only
    /// visemes only if some frame falls back. It is given [`Alignment::falls_back`]'s mask and
    /// returns `frame_count` frames of which only those the mask marks are read, so a caller
    /// may run its model over those stretches alone; where the script fits everywhere it is
    /// not asked at all. Where everything falls back its frames are the track as they are.
    pub fn visemes_with<E>(
        &self,
        frame_count: usize,
        fps: u32,
        audio_only: impl FnOnce(&[bool]) -> Result<Vec<Viseme>, E>,
    ) -> Result<Vec<Viseme>, E> {
        let falls_back = self.falls_back(frame_count, fps);
        if self.phones.is_empty() || falls_back.iter().all(|&f| f) {
            return audio_only(&vec![true; frame_count]);
        }
        let audio_only = match falls_back.contains(&true) {
            true => audio_only(&falls_back)?,
            false => Vec::new(),
        };
        // The aligner's labels are all phone classes, so the animator knows them.
        let scripted = animate(&self.phone_intervals(), fps, AnimatorStyle::Default)
            .map(|track| track.frames)
            .unwrap_or_default();
        let frames: Vec<Viseme> = (0..frame_count)
            .map(|k| match falls_back[k] {
                true => audio_only.get(k).copied().unwrap_or(Viseme::REST),
                false => scripted.get(k).copied().unwrap_or(Viseme::REST),
            })
            .collect();
        Ok(merge_short_runs(&frames, 2))
    }
}
