//! Where the alignment can be trusted. The script's path is compared with the best path of a
//! free phone loop (any phone after any other, the same minimum duration): a correct script's
//! path stays close to it; a word the speaker did not say, an ad-lib forced into a pause or
//! another file's script does not. Words and pauses are judged by their mean deficit per step,
//! counted only where the two paths would show different mouths.

use mouthpiece_core::phones::{phone_viseme, PHONE_CLASSES};

use crate::{AlignConfig, AlignedPhone};

/// A time range in seconds, `[start, end)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeRange {
    /// Start, in seconds.
    pub start: f64,
    /// End, in seconds.
    pub end: f64,
}

/// Per step: the log-probability of the free phone loop's phone minus the aligned phone's, or
/// 0 where both phones show the same viseme. Both paths keep the minimum phone duration, so a
/// correct script's path stays near the loop's (locally it may even beat it), and a wrong one
/// falls far below it. A reduced word ("with" heard as W IH TH) or a phone the model confuses
/// with another of the same mouth costs the animation nothing, so it does not count against the
/// script: on the dev set this kept 0.2 points more of the own scripts' frames on the reference
/// and refused as much of the damaged and the wrong scripts (docs/transcript.md).
pub fn deficits(log_probs: &[f32], aligned: &[u8], free: &[u8], n: usize) -> Vec<f32> {
    let viseme = visemes();
    log_probs
        .chunks_exact(n)
        .zip(aligned.iter().zip(free))
        .map(
            |(row, (&a, &f))| match viseme[a as usize] == viseme[f as usize] {
                true => 0.0,
                false => row[f as usize] - row[a as usize],
            },
        )
        .collect()
}

/// Each phone class's viseme index; `HH`, whose viseme is its next vowel's, matches only
/// itself.
fn visemes() -> [usize; PHONE_CLASSES.len()] {
    std::array::from_fn(|c| match PHONE_CLASSES[c] {
        "HH" => usize::MAX,
        phone => phone_viseme(phone)
            .expect("every phone class has a viseme")
            .index(),
    })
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
/// fail into regions. The share of credible speech, which decides whether the script fits the
/// file at all, counts a unit only within the stricter `share_max_deficit`.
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
            credible_speech += if mean <= config.share_max_deficit {
                steps.len()
            } else {
                0
            };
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

#[cfg(test)]
mod tests {
    use super::*;
    use mouthpiece_core::phones::phone_class;

    #[test]
    fn only_steps_with_another_mouth_count_against_the_script() {
        let n = PHONE_CLASSES.len();
        let class = |p: &str| phone_class(p).unwrap() as u8;
        // Every step: the loop's phone at log-probability -0.1, the script's at -3.
        let steps = [
            ("DH", "TH"),
            ("B", "M"),
            ("S", "F"),
            ("HH", "AH"),
            ("HH", "HH"),
        ];
        let mut log_probs = vec![-9.0f32; steps.len() * n];
        for (t, (aligned, free)) in steps.iter().enumerate() {
            log_probs[t * n + class(aligned) as usize] = -3.0;
            log_probs[t * n + class(free) as usize] = -0.1;
        }
        let aligned: Vec<u8> = steps.iter().map(|s| class(s.0)).collect();
        let free: Vec<u8> = steps.iter().map(|s| class(s.1)).collect();
        let d = deficits(&log_probs, &aligned, &free, n);
        // DH and TH, B and M show one mouth; S and F do not, nor HH and a vowel (HH takes its
        // next vowel's mouth, which one step cannot tell).
        assert_eq!(d, vec![0.0, 0.0, 2.9, 2.9, 0.0]);
    }
}
