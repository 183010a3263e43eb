//! A phone model teaching a lip-sync model: its phone probabilities become viseme soft targets
//! by the reference's own rule (`shared/reference/visemes.md`), so the student learns what the
//! rule would draw from what the phone model hears.
//!
//! The references the student also learns from are 24 fps tracks upsampled to 10 ms steps
//! (rule 1 and 3 of "From phone intervals to a viseme track"): every step of a frame takes the
//! phone at the frame's centre. The soft targets do the same with probabilities, so that a
//! student never learns two different timings for one viseme change. Rule 2 (no one-frame
//! visemes) needs decided visemes and stays with the references.

use mouthpiece_core::model::lstm::argmax;
use mouthpiece_core::phones::{phone_sequence_visemes, PHONE_CLASSES};
use mouthpiece_core::{Viseme, NUM_VISEMES};

use crate::dataset::TARGET_FPS;

/// The class of `HH` in [`PHONE_CLASSES`].
fn hh() -> usize {
    PHONE_CLASSES
        .iter()
        .position(|p| *p == "HH")
        .expect("HH is a phone class")
}

/// The viseme the rule shows for phone class `p`, and for an `HH` right before it.
fn visemes_of_class(p: usize) -> (Viseme, Viseme) {
    let v = phone_sequence_visemes(&["HH", PHONE_CLASSES[p]]).expect("a phone class");
    (v[1], v[0])
}

/// `steps × 12` viseme probabilities from `steps × 40` phone probabilities: each viseme the sum
/// of its phones', `HH`'s share going where the rule sends it (the viseme of the next step's
/// likeliest phone other than `HH` when that is a vowel, else `Uh`), then each 24 fps frame's
/// steps given its centre step's.
pub fn viseme_targets(phone_probs: &[f32], steps: usize) -> Vec<f32> {
    let classes = PHONE_CLASSES.len();
    assert_eq!(phone_probs.len(), steps * classes, "steps × phone classes");
    let table: Vec<(Viseme, Viseme)> = (0..classes).map(visemes_of_class).collect();
    let hh = hh();
    let mut per_step = vec![0.0f32; steps * NUM_VISEMES];
    // Where an HH at this step goes: decided by the later steps, so filled backwards.
    let mut hh_viseme = phone_sequence_visemes(&["HH"]).expect("HH")[0];
    for t in (0..steps).rev() {
        let row = &phone_probs[t * classes..(t + 1) * classes];
        let out = &mut per_step[t * NUM_VISEMES..(t + 1) * NUM_VISEMES];
        for (p, &prob) in row.iter().enumerate() {
            let viseme = if p == hh { hh_viseme } else { table[p].0 };
            out[viseme.index()] += prob;
        }
        let likeliest = argmax(row);
        if likeliest != hh {
            hh_viseme = table[likeliest].1;
        }
    }
    let fps = TARGET_FPS as usize;
    let mut targets = vec![0.0f32; steps * NUM_VISEMES];
    for (t, out) in targets.chunks_exact_mut(NUM_VISEMES).enumerate() {
        // The frame of step t (its centre's), then the step holding that frame's centre.
        let frame = ((2 * t + 1) * fps) / 200;
        let centre = (((2 * frame + 1) * 50) / fps).min(steps - 1);
        out.copy_from_slice(&per_step[centre * NUM_VISEMES..(centre + 1) * NUM_VISEMES]);
    }
    targets
}

#[cfg(test)]
mod tests {
    use super::*;
    use mouthpiece_core::phones::phone_class;

    /// One-hot phone rows for `labels`, one label per step.
    fn one_hot(labels: &[&str]) -> Vec<f32> {
        let mut probs = vec![0.0; labels.len() * PHONE_CLASSES.len()];
        for (t, label) in labels.iter().enumerate() {
            probs[t * PHONE_CLASSES.len() + phone_class(label).unwrap()] = 1.0;
        }
        probs
    }

    fn decided(targets: &[f32]) -> Vec<Viseme> {
        targets
            .chunks_exact(NUM_VISEMES)
            .map(|row| Viseme::ALL[argmax(row)])
            .collect()
    }

    #[test]
    fn each_frame_takes_the_viseme_of_the_phone_at_its_centre() {
        // 0.2 s: M for 50 ms, then AA. Frame 1 covers 41.7–83.3 ms, centre 62.5 ms: AA.
        let mut labels = vec!["M"; 5];
        labels.extend(["AA"; 15]);
        let visemes = decided(&viseme_targets(&one_hot(&labels), 20));
        // Steps 0–3 lie in frame 0 (centre 20.8 ms, M), steps 4–8 in frame 1 (AA).
        assert_eq!(visemes[..4], [Viseme::M; 4]);
        assert!(visemes[4..].iter().all(|&v| v == Viseme::Ah), "{visemes:?}");
    }

    #[test]
    fn hh_goes_to_the_next_vowel_or_else_uh_and_the_mass_is_kept() {
        let mut labels = vec!["HH"; 10];
        labels.extend(["IY"; 10]);
        labels.extend(["HH"; 10]);
        labels.extend(["T"; 10]);
        let steps = labels.len();
        let mut probs = one_hot(&labels);
        // A doubtful frame centre (step 6, frame 1 = steps 4–7): 60% HH, 40% S.
        probs[6 * 40..7 * 40].fill(0.0);
        probs[6 * 40 + hh()] = 0.6;
        probs[6 * 40 + phone_class("S").unwrap()] = 0.4;
        let targets = viseme_targets(&probs, steps);
        for row in targets.chunks_exact(NUM_VISEMES) {
            assert!((row.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        }
        for t in 4..8 {
            let row = &targets[t * NUM_VISEMES..(t + 1) * NUM_VISEMES];
            assert_eq!(
                (row[Viseme::Ee.index()], row[Viseme::S.index()]),
                (0.6, 0.4)
            );
        }
        let visemes = decided(&targets);
        assert!(visemes[..8].iter().all(|&v| v == Viseme::Ee), "{visemes:?}");
        assert!(
            visemes[21..29].iter().all(|&v| v == Viseme::Uh),
            "{visemes:?}"
        );
        assert_eq!(visemes[35..], [Viseme::D; 5]);
    }
}
