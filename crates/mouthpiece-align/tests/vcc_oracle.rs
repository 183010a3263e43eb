//! The script side on the real dev transcripts (VCC2016 TF2, SM2 eval sentences, as printed in
//! the books: curly quotes, punctuation, capitals): with oracle posteriors from each file's
//! forced-aligned phones, the own script must reproduce the reference track, and another
//! sentence's script must fall back to the audio. Skips without `../shared`.

use std::path::PathBuf;

use mouthpiece_align::{align, AlignConfig, Note, PhonePosteriors, Script};
use mouthpiece_core::animator::{animate, AnimatorStyle, PhoneInterval};
use mouthpiece_core::phones::{phone_class, PHONE_CLASSES};
use mouthpiece_core::Viseme;
use mouthpiece_io::corpus::read_phones;

fn dev_files() -> Option<Vec<PathBuf>> {
    let root = mouthpiece_testkit::shared("corpora/vcc2016/eval", "the oracle alignment")?;
    let mut files = Vec::new();
    for spk in ["TF2", "SM2"] {
        let mut grids: Vec<PathBuf> = std::fs::read_dir(root.join(spk))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "TextGrid"))
            .collect();
        grids.sort();
        files.extend(grids);
    }
    Some(files)
}

/// Oracle posteriors: with `confused` 0, 0.8 on each step's true phone. Otherwise, like a real
/// phone model's output, roughly: on `confused` of the steps another phone (drawn
/// by a seeded generator) is likelier than the true one (0.5 against 0.3), elsewhere the true
/// phone has 0.6 and a random other 0.2; the rest is spread.
fn noisy_oracle(phones: &[PhoneInterval], confused: f64) -> Vec<f32> {
    let n = PHONE_CLASSES.len();
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let steps = (phones.last().unwrap().end * 100.0) as usize;
    let mut probs = vec![0.2 / (n - 1) as f32; steps * n];
    let mut j = 0;
    for t in 0..steps {
        let centre = (t as f64 + 0.5) / 100.0;
        while j + 1 < phones.len() && phones[j].end <= centre {
            j += 1;
        }
        let truth = phone_class(&phones[j].label).unwrap();
        if confused == 0.0 {
            probs[t * n + truth] = 0.8;
            continue;
        }
        let other = (truth + 1 + (next() % (n as u64 - 1)) as usize) % n;
        let row = &mut probs[t * n..][..n];
        row.fill(0.2 / (n - 2) as f32);
        let swap = (next() % 1000) as f64 / 1000.0 < confused;
        (row[truth], row[other]) = if swap { (0.3, 0.5) } else { (0.6, 0.2) };
    }
    probs
}

#[test]
fn own_scripts_reproduce_the_reference_and_others_fall_back() {
    check_dev_set(0.0, 0.95, 100);
}

/// A third of the steps confused: the script still carries the mouths, and wrong scripts are
/// still refused.
#[test]
fn confused_posteriors_still_align_and_still_refuse() {
    check_dev_set(0.33, 0.9, 100);
}

fn check_dev_set(confused: f64, min_agreement: f64, min_refused: usize) {
    let Some(files) = dev_files() else { return };
    assert_eq!(files.len(), 108);
    let (mut same, mut frames, mut unknown, mut mismatched, mut wrong_same) = (0, 0, 0, 0, 0);
    for (i, grid) in files.iter().enumerate() {
        let truth = read_phones(grid).unwrap();
        let probs = noisy_oracle(&truth, confused);
        let posteriors = PhonePosteriors::new(PHONE_CLASSES.len(), 10.0, &probs).unwrap();
        let own = Script::parse(&std::fs::read_to_string(grid.with_extension("txt")).unwrap());
        unknown += own
            .notes
            .iter()
            .filter(|n| matches!(n, Note::UnknownWord { .. }))
            .count();
        let a = align(&own, &posteriors, &AlignConfig::default());
        let reference = animate(&truth, 24, AnimatorStyle::Default).unwrap().frames;
        let audio_only = vec![Viseme::REST; reference.len()];
        let mine = a.visemes(&audio_only, 24);
        same += mine.iter().zip(&reference).filter(|(a, b)| a == b).count();
        frames += reference.len();
        // Another sentence by the same speaker.
        let other = &files[if i % 54 == 53 { i - 53 } else { i + 1 }];
        let wrong = Script::parse(&std::fs::read_to_string(other.with_extension("txt")).unwrap());
        let b = align(&wrong, &posteriors, &AlignConfig::default());
        if b.notes
            .iter()
            .any(|n| matches!(n, Note::ScriptMismatch { .. }))
        {
            mismatched += 1;
        }
        // What a wrong script costs: here the audio-only track is the reference itself.
        let kept = b.visemes(&reference, 24);
        wrong_same += kept.iter().zip(&reference).filter(|(a, b)| a == b).count();
    }
    let agreement = same as f64 / frames as f64;
    eprintln!(
        "dev set, oracle posteriors with {confused} of the steps confused: {same} of {frames} \
         frames as the reference ({:.1}%); {unknown} script words guessed; {mismatched} of 108 \
         wrong scripts refused whole, {:.1}% of the audio-only frames kept with them",
        100.0 * agreement,
        100.0 * wrong_same as f64 / frames as f64
    );
    assert!(
        wrong_same as f64 >= 0.99 * frames as f64,
        "a wrong script costs at most 1 point"
    );
    assert!(agreement >= min_agreement, "{agreement}");
    assert!(mismatched >= min_refused, "{mismatched} of 108");
}
