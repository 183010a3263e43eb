//! Where the alignment can be trusted. The script's path is compared with the best path of a
//! free phone loop (any phone after any other, the same minimum duration): a correct script's
//! path stays close to it; a word the speaker did not say, an ad-lib forced into a pause or
//! another file's script does not. Words and pauses are judged by their mean deficit per step.

use crate::{AlignConfig, AlignedPhone};

/// A time range in seconds, `[start, end)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeRange {
    /// Start, in seconds.
    pub start: f64,
    /// End, in seconds.
    pub end: f64,
}

/// Per step: the log-probability of the free phone loop's phone minus the aligned phone's.
/// Both paths keep the minimum phone duration, so a correct script's path stays near the loop's
/// (locally it may even beat it), and a wrong one falls far below it.
pub fn deficits(log_probs: &[f32], aligned: &[u8], free: &[u8], n: usize) -> Vec<f32> {
    log_probs
        .chunks_exact(n)
        .zip(aligned.iter().zip(free))
        .map(|(row, (&a, &f))| row[f as usize] - row[a as usize])
        .collect()
}

/// The regions not credible and the share of the speech that is.
pub struct Verdict {
    pub regions: Vec<TimeRange>,
    pub credible_share: f64,
}

impl Verdict {
    pub fn overlaps(&self, start: f64, end: f64) -> bool {
        self.regions.iter().any(|r| r.start < end && r.end > start)
    }
}

/// Judges each unit (a word's phones together, or a pause) and merges neighbouring units that
/// fail into regions.
pub fn judge(
    phones: &[AlignedPhone],
    deficits: &[f32],
    step_s: f64,
    config: &AlignConfig,
) -> Verdict {
    let mut regions: Vec<TimeRange> = Vec::new();
    let (mut speech, mut credible_speech) = (0usize, 0usize);
    let mut i = 0;
    while i < phones.len() {
        let mut j = i + 1;
        while j < phones.len() && phones[i].word.is_some() && phones[j].word == phones[i].word {
            j += 1;
        }
        let (start, end) = (phones[i].start, phones[j - 1].end);
        let (t0, t1) = (
            (start / step_s).round() as usize,
            (end / step_s).round() as usize,
        );
        let steps = &deficits[t0.min(deficits.len())..t1.min(deficits.len())];
        let mean = steps.iter().sum::<f32>() / steps.len().max(1) as f32;
        let credible = mean <= config.max_deficit;
        if phones[i].word.is_some() {
            speech += steps.len();
            credible_speech += if credible { steps.len() } else { 0 };
        }
        if !credible {
            match regions.last_mut() {
                Some(last) if (last.end - start).abs() < 1e-9 => last.end = end,
                _ => regions.push(TimeRange { start, end }),
            }
        }
        i = j;
    }
    Verdict {
        regions,
        credible_share: match speech {
            0 => 0.0,
            _ => credible_speech as f64 / speech as f64,
        },
    }
}
