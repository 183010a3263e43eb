//! Transcript mode for `sync --dialog` and `rhubarb --dialogFile`: the script read, the phone
//! model run, the alignment made and blended with the audio-only visemes.

use std::path::Path;

use anyhow::{bail, Context, Result};
use mouthpiece_align::{align, AlignConfig, Alignment, PhonePosteriors, Script};
use mouthpiece_core::model::lstm::{softmax, Lstm};
use mouthpiece_core::phones::PHONE_CLASSES;
use mouthpiece_core::{extract_features, Fps, Model, Viseme};
use mouthpiece_io::labels::{Interval, TextGrid, Tier, TierKind};

use crate::model_source::load_model;

/// Reads a script file: UTF-8 text (a byte-order mark is allowed).
pub fn read_script(path: &Path) -> Result<Script> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("cannot read the script {}", path.display()))?;
    let text = match std::str::from_utf8(&bytes) {
        Ok(text) => text,
        Err(e) => bail!(
            "{}: the script is not UTF-8 text (byte {} is not); save it as UTF-8",
            path.display(),
            e.valid_up_to()
        ),
    };
    Ok(Script::parse(text.strip_prefix('\u{feff}').unwrap_or(text)))
}

/// The phone model: `path`, or the built-in one; a model of other classes (a viseme model)
/// is refused here, before any audio is decoded.
pub fn load_phone_model(path: Option<&Path>) -> Result<Model> {
    let Some(path) = path else {
        bail!(
            "transcript mode needs a phone model, and none is built into this binary yet; pass \
             one with --phone-model FILE"
        );
    };
    let model = load_model(Some(path))?;
    let classes = model.weights().classes;
    if classes != PHONE_CLASSES.len() {
        bail!(
            "{} is not a phone model: it gives {classes} classes (a viseme model gives 12), and \
             transcript mode needs {} (silence + CMUdict's 39 phones)",
            path.display(),
            PHONE_CLASSES.len()
        );
    }
    Ok(model)
}

/// Aligns `script` to 16 kHz `samples` through `phone_model`.
pub fn align_samples(phone_model: &Model, script: &Script, samples: &[f32]) -> Result<Alignment> {
    let (classes, probs) = phone_posteriors(phone_model, samples)?;
    let posteriors = PhonePosteriors::new(classes, phone_model.step_ms(), &probs)
        .context("the phone model cannot be used for transcript mode")?;
    Ok(align(script, &posteriors, &AlignConfig::default()))
}

/// Per-step class probabilities over the whole file, the temporal shift undone (the last
/// `shift` steps repeat the last feature frame).
// Stands in for `mouthpiece_core::posteriors::posteriors` until the phone model lands in core.
fn phone_posteriors(model: &Model, samples: &[f32]) -> Result<(usize, Vec<f32>)> {
    let features = extract_features(&model.metadata().features, samples)?;
    let lstm = Lstm::new(model.weights());
    let classes = lstm.classes();
    let mut state = lstm.new_state();
    let (mut x, mut logits, mut row) = (
        vec![0.0; features.dim],
        vec![0.0; classes],
        vec![0.0; classes],
    );
    let mut probs = Vec::with_capacity(features.frames * classes);
    let last = features.frames.saturating_sub(1);
    for t in 0..features.frames + model.shift() {
        let frame = &features.data[t.min(last) * features.dim..][..features.dim];
        for (((x, f), m), s) in x
            .iter_mut()
            .zip(frame)
            .zip(model.norm_mean())
            .zip(model.norm_std())
        {
            *x = (f - m) / s;
        }
        lstm.step(&mut state, &x, &mut logits);
        if t >= model.shift() {
            softmax(&logits, &mut row);
            probs.extend_from_slice(&row);
        }
    }
    Ok((classes, probs))
}

/// Cue starts (a cue wherever the shape changes) from one viseme per frame.
pub fn cue_starts(
    frames: &[Viseme],
    fps: Fps,
    shape: impl Fn(Viseme) -> &'static str,
) -> Vec<(f64, &'static str)> {
    let mut starts: Vec<(f64, &'static str)> = Vec::new();
    for (k, &v) in frames.iter().enumerate() {
        let s = shape(v);
        if starts.last().is_none_or(|&(_, prev)| prev != s) {
            starts.push((fps.frame_start(k as u64), s));
        }
    }
    if starts.is_empty() {
        starts.push((0.0, shape(Viseme::REST)));
    }
    starts
}

/// Each note as a warning naming its file: the script's about the script, the alignment's
/// about the audio.
pub fn warnings(alignment: &Alignment, script: &Path, audio: &str) -> Vec<String> {
    alignment
        .notes
        .iter()
        .map(|note| match note.concerns_script() {
            true => format!("{}: {note}", script.display()),
            false => format!("{audio}: {note}"),
        })
        .collect()
}

/// The aligned words and phones as a TextGrid (tiers `words` and `phones`, pauses as empty
/// words and `sil` phones) over `duration_s` of audio.
pub fn phone_grid(alignment: &Alignment, duration_s: f64) -> TextGrid {
    let end = duration_s.max(alignment.duration);
    let mut phones: Vec<Interval> = alignment
        .phones
        .iter()
        .map(|p| Interval {
            start: p.start,
            end: p.end,
            text: p.phone.to_string(),
        })
        .collect();
    let mut words: Vec<Interval> = Vec::new();
    for (i, p) in alignment.phones.iter().enumerate() {
        let continues = i > 0 && alignment.phones[i - 1].word == p.word;
        match words.last_mut() {
            Some(last) if continues => last.end = p.end,
            _ => words.push(Interval {
                start: p.start,
                end: p.end,
                text: p
                    .word
                    .map_or(String::new(), |w| alignment.words[w].text.clone()),
            }),
        }
    }
    for tier in [&mut phones, &mut words] {
        match tier.last_mut() {
            Some(last) => last.end = end,
            None => tier.push(Interval {
                start: 0.0,
                end,
                text: String::new(),
            }),
        }
    }
    let tier = |name: &str, intervals| Tier {
        name: name.to_string(),
        kind: TierKind::Interval,
        xmin: 0.0,
        xmax: end,
        intervals,
    };
    TextGrid {
        xmin: 0.0,
        xmax: end,
        tiers: vec![tier("words", words), tier("phones", phones)],
    }
}

/// A note for a batch input that has no script beside it.
pub fn no_script_note(audio: &str, script: &Path) -> String {
    format!(
        "{audio}: no script {} beside it; lip-synced from the audio alone",
        script.display()
    )
}
