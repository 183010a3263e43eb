//! Transcript mode for `sync --dialog` and `rhubarb --dialogFile`: the script read, the phone
//! model run, the alignment made and blended with the audio-only visemes.

use std::path::Path;

use anyhow::{bail, Context, Result};
use mouthpiece_align::{align, AlignConfig, Alignment, PhonePosteriors, Script};
use mouthpiece_core::posteriors::posteriors;
use mouthpiece_core::Model;
use mouthpiece_io::labels::{Interval, TextGrid, Tier, TierKind};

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

/// Aligns `script` to 16 kHz `samples` through `phone_model`.
pub fn align_samples(phone_model: &Model, script: &Script, samples: &[f32]) -> Result<Alignment> {
    let p = posteriors(phone_model, samples)?;
    let posteriors = PhonePosteriors::new(p.classes, p.step_ms, &p.probs)
        .context("the phone model cannot be used for transcript mode")?;
    Ok(align(script, &posteriors, &AlignConfig::default()))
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
