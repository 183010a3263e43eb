//! What `sync --dialog` writes beside the cues of transcript mode (which itself is
//! `mouthpiece_sync::sync_transcript`): the aligned phones as a TextGrid, and the note for a
//! batch input without a script.

use std::path::Path;

use mouthpiece_align::Alignment;
use mouthpiece_io::labels::{Interval, TextGrid, Tier, TierKind};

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
