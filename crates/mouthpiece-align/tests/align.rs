//! The aligner on fixtures with known phone times: "oracle" posteriors made from a TextGrid's
//! phones tier (0.8 on the true phone, the rest spread evenly), and every kind of bad script.

use std::path::{Path, PathBuf};

use mouthpiece_align::{align, recognise, AlignConfig, Alignment, Note, PhonePosteriors, Script};
use mouthpiece_core::animator::PhoneInterval;
use mouthpiece_core::phones::{phone_class, PHONE_CLASSES};
use mouthpiece_core::Viseme;
use mouthpiece_io::corpus::read_phones;

const STEP_MS: f64 = 10.0;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/librivox")
        .join(name)
}

fn truth(id: &str) -> Vec<PhoneInterval> {
    read_phones(&fixture(&format!("{id}.TextGrid"))).unwrap()
}

fn script_of(id: &str) -> String {
    std::fs::read_to_string(fixture(&format!("{id}.txt"))).unwrap()
}

/// 0.8 on the phone the TextGrid has at each step's centre, 0.2 spread over the others.
fn oracle(phones: &[PhoneInterval]) -> Vec<f32> {
    let n = PHONE_CLASSES.len();
    let end = phones.last().unwrap().end;
    let steps = (end * 1000.0 / STEP_MS) as usize;
    let mut probs = vec![0.2 / (n - 1) as f32; steps * n];
    for t in 0..steps {
        let centre = (t as f64 + 0.5) * STEP_MS / 1000.0;
        let p = phones.iter().find(|p| p.end > centre).unwrap();
        probs[t * n + phone_class(&p.label).unwrap()] = 0.8;
    }
    probs
}

fn aligned(script: &str, probs: &[f32]) -> Alignment {
    let posteriors = PhonePosteriors::new(PHONE_CLASSES.len(), STEP_MS, probs).unwrap();
    align(&Script::parse(script), &posteriors, &AlignConfig::default())
}

fn fallbacks(a: &Alignment) -> Vec<&Note> {
    a.notes
        .iter()
        .filter(|n| matches!(n, Note::Fallback { .. }))
        .collect()
}

/// Checks that one of `a`'s notes is the one `wanted` looks for.
fn assert_noted(a: &Alignment, wanted: impl Fn(&Note) -> bool) {
    assert!(a.notes.iter().any(wanted), "{:?}", a.notes);
}

/// Phone boundaries of the aligned (non-silence) phones against the truth's nearest boundary.
fn boundary_errors_ms(a: &Alignment, truth: &[PhoneInterval]) -> Vec<f64> {
    let truth_bounds: Vec<f64> = truth.iter().map(|p| p.start).collect();
    a.phones
        .iter()
        .filter(|p| p.word.is_some())
        .map(|p| {
            let nearest = truth_bounds
                .iter()
                .map(|b| (b - p.start).abs())
                .fold(f64::INFINITY, f64::min);
            nearest * 1000.0
        })
        .collect()
}

#[test]
fn the_right_script_finds_the_known_phone_times() {
    for id in [
        "austen-0870",
        "austen-0880",
        "austen-0890",
        "austen-0920",
        "austen-0930",
    ] {
        let truth = truth(id);
        let a = aligned(&script_of(id), &oracle(&truth));
        assert!(a.fallback.is_empty(), "{id}: {:?}", a.notes);
        assert!(a.words.iter().all(|w| w.credible), "{id}");
        let mut errors = boundary_errors_ms(&a, &truth);
        errors.sort_by(f64::total_cmp);
        let median = errors[errors.len() / 2];
        let within_20 = errors.iter().filter(|e| **e <= 20.0).count() as f64 / errors.len() as f64;
        assert!(median <= 10.0, "{id}: median boundary error {median} ms");
        assert!(
            within_20 >= 0.9,
            "{id}: {within_20} of boundaries within 20 ms"
        );
        // The phones cover every step, in order, without gaps.
        assert_eq!(a.phones[0].start, 0.0);
        for pair in a.phones.windows(2) {
            assert_eq!(pair[0].end, pair[1].start);
        }
        // The transcript track equals the reference track almost everywhere.
        let reference = mouthpiece_core::animator::animate(&truth, 24, Default::default()).unwrap();
        let audio_only = vec![Viseme::REST; reference.frames.len()];
        let mine = a.visemes(&audio_only, 24);
        let same = mine
            .iter()
            .zip(&reference.frames)
            .filter(|(a, b)| a == b)
            .count();
        assert!(
            same as f64 >= 0.9 * reference.frames.len() as f64,
            "{id}: {same} of {}",
            reference.frames.len()
        );
    }
}

#[test]
fn without_a_script_the_phones_are_read_from_the_posteriors() {
    let truth = truth("austen-0870");
    let probs = oracle(&truth);
    let posteriors = PhonePosteriors::new(PHONE_CLASSES.len(), STEP_MS, &probs).unwrap();
    let a = recognise(&posteriors, &AlignConfig::default());
    assert!(a.words.is_empty() && a.fallback.is_empty());
    assert_eq!(a.duration, posteriors.steps() as f64 * posteriors.step_s());
    assert_eq!(a.phones[0].start, 0.0);
    assert_eq!(a.phones.last().unwrap().end, a.duration);
    for pair in a.phones.windows(2) {
        assert_eq!(pair[0].end, pair[1].start);
        assert_ne!(pair[0].phone, pair[1].phone, "one phone is one run");
    }
    // Every step's phone is the truth's (phones shorter than the 30 ms minimum aside).
    let n = PHONE_CLASSES.len();
    let wrong = (0..posteriors.steps())
        .filter(|&t| {
            let centre = (t as f64 + 0.5) * STEP_MS / 1000.0;
            let mine = a.phones.iter().find(|p| p.end > centre).unwrap();
            probs[t * n + phone_class(mine.phone).unwrap()] != 0.8
        })
        .count();
    assert!(
        wrong * 50 <= posteriors.steps(),
        "{wrong} of {} steps",
        posteriors.steps()
    );
    let too_short = PhonePosteriors::new(n, STEP_MS, &probs[..2 * n]).unwrap();
    assert!(recognise(&too_short, &AlignConfig::default())
        .phones
        .is_empty());
}

#[test]
fn words_not_said_fall_back_and_are_named() {
    let truth = truth("austen-0880");
    let a = aligned(
        "he was not an ill disposed young banana man",
        &oracle(&truth),
    );
    let notes = fallbacks(&a);
    assert!(!notes.is_empty(), "{:?}", a.notes);
    assert!(
        notes.iter().any(|n| n.to_string().contains("banana")),
        "{notes:?}"
    );
    let banana = a.words.iter().find(|w| w.text == "banana").unwrap();
    assert!(!banana.credible);
    assert!(a.words.iter().filter(|w| w.credible).count() >= 6);
}

#[test]
fn words_missing_from_the_script_fall_back_where_they_were_said() {
    let truth = truth("austen-0880");
    // "disposed" is said but not in the script (an ad-lib, as far as the script knows).
    let a = aligned("he was not an ill young man", &oracle(&truth));
    assert!(!a.fallback.is_empty(), "{:?}", a.notes);
    let words = mouthpiece_io::read_textgrid(&fixture("austen-0880.TextGrid")).unwrap();
    let disposed = words
        .tier("words")
        .unwrap()
        .intervals
        .iter()
        .find(|w| w.text == "disposed")
        .unwrap()
        .clone();
    let covered = a
        .fallback
        .iter()
        .any(|r| r.start < disposed.end && r.end > disposed.start);
    assert!(covered, "{:?} vs {disposed:?}", a.fallback);
    assert!(fallbacks(&a)
        .iter()
        .all(|n| n.to_string().contains(" s does not fit the script")));
}

#[test]
fn another_files_script_falls_back_everywhere() {
    let truth = truth("austen-0870");
    let a = aligned(&script_of("austen-0930"), &oracle(&truth));
    assert_noted(&a, |n| matches!(n, Note::ScriptMismatch { .. }));
    assert_eq!(a.fallback.len(), 1);
    assert_eq!((a.fallback[0].start, a.fallback[0].end), (0.0, a.duration));
    let audio_only: Vec<Viseme> = (0..100).map(|k| Viseme::ALL[k % 12]).collect();
    assert_eq!(
        a.visemes(&audio_only, 24),
        audio_only,
        "audio-only visemes, untouched"
    );
}

#[test]
fn non_english_text_falls_back_with_notes() {
    let truth = truth("austen-0870");
    let cyrillic = aligned("Привет, как дела?", &oracle(&truth));
    assert_noted(
        &cyrillic,
        |n| matches!(n, Note::Unpronounceable { word } if word == "Привет"),
    );
    assert_eq!(cyrillic.notes.last(), Some(&Note::EmptyScript));
    assert_eq!(cyrillic.fallback.len(), 1);
    let german = aligned(
        "Guten Morgen, wie geht es dir heute? Ich bin müde.",
        &oracle(&truth),
    );
    assert_noted(&german, |n| matches!(n, Note::ScriptMismatch { .. }));
}

#[test]
fn empty_and_too_long_scripts_fall_back_with_notes() {
    let truth = truth("austen-0880");
    let empty = aligned("  \n", &oracle(&truth));
    assert_eq!(empty.notes, [Note::EmptyScript]);
    assert_eq!(empty.fallback.len(), 1);
    assert!(empty.phones.is_empty());
    let long = script_of("austen-0870").repeat(4);
    let too_long = aligned(&long, &oracle(&truth));
    assert_noted(&too_long, |n| matches!(n, Note::ScriptTooLong { .. }));
    assert!(too_long
        .notes
        .last()
        .unwrap()
        .to_string()
        .contains("do not fit in"));
}

#[test]
fn fallback_regions_take_the_audio_only_visemes() {
    let truth = truth("austen-0880");
    let a = aligned("he was not an ill young man", &oracle(&truth));
    let frames = (a.duration * 24.0) as usize;
    let audio_only = vec![Viseme::F; frames];
    let mixed = a.visemes(&audio_only, 24);
    assert_eq!(mixed.len(), frames);
    for (k, v) in mixed.iter().enumerate() {
        let centre = (k as f64 + 0.5) / 24.0;
        let inside = a
            .fallback
            .iter()
            .any(|r| r.start + 0.05 <= centre && centre + 0.05 < r.end);
        if inside {
            assert_eq!(*v, Viseme::F, "frame {k}");
        }
    }
    assert!(
        mixed.iter().any(|v| *v != Viseme::F),
        "the credible part is from the script"
    );
}

#[test]
fn the_audio_only_track_is_asked_for_only_where_something_falls_back() {
    let truth = truth("austen-0880");
    let asked = std::cell::Cell::new(0);
    let track = |a: &Alignment, frames: usize| {
        a.visemes_with(frames, 24, |mask: &[bool]| {
            assert_eq!(mask.len(), frames);
            asked.set(asked.get() + 1);
            Ok::<_, String>(vec![Viseme::F; frames])
        })
    };
    // A credible script everywhere: the audio-only model need not run, and the track is the
    // one `visemes` gives with any audio-only track.
    let fits = aligned(&script_of("austen-0880"), &oracle(&truth));
    assert!(fits.fallback.is_empty());
    let frames = (fits.duration * 24.0) as usize;
    assert_eq!(
        track(&fits, frames).unwrap(),
        fits.visemes(&vec![Viseme::F; frames], 24)
    );
    assert_eq!(asked.get(), 0);
    // Part of it falls back: asked once, and its frames are used there.
    let partial = aligned("he was not an ill young man", &oracle(&truth));
    assert!(!partial.fallback.is_empty());
    let mixed = track(&partial, frames).unwrap();
    assert_eq!(asked.get(), 1);
    assert_eq!(mixed, partial.visemes(&vec![Viseme::F; frames], 24));
    // Its failure is the caller's error.
    let failed = partial.visemes_with(frames, 24, |_| Err("the model failed".to_string()));
    assert_eq!(failed, Err("the model failed".to_string()));
}

#[test]
fn same_input_same_alignment() {
    let truth = truth("austen-0890");
    let probs = oracle(&truth);
    assert_eq!(
        aligned(&script_of("austen-0890"), &probs),
        aligned(&script_of("austen-0890"), &probs)
    );
}

#[test]
fn long_files_are_searched_in_a_band() {
    // Ten copies of a file and of its script, a band of 5 s: the same phones as a full search
    // of each copy would give.
    let truth = truth("austen-0880");
    let one = oracle(&truth);
    let probs: Vec<f32> = one.iter().copied().cycle().take(one.len() * 10).collect();
    let script = script_of("austen-0880").repeat(10);
    let posteriors = PhonePosteriors::new(PHONE_CLASSES.len(), STEP_MS, &probs).unwrap();
    let config = AlignConfig {
        band_s: 5.0,
        ..AlignConfig::default()
    };
    let a = align(&Script::parse(&script), &posteriors, &config);
    assert!(a.fallback.is_empty(), "{:?}", a.notes);
    assert_eq!(
        a.words.len(),
        10 * Script::parse(&script_of("austen-0880")).words.len()
    );
}

#[test]
fn bad_posteriors_are_refused() {
    assert!(PhonePosteriors::new(12, STEP_MS, &[0.0; 24])
        .unwrap_err()
        .to_string()
        .contains("40"));
    assert!(PhonePosteriors::new(40, STEP_MS, &[0.0; 41]).is_err());
    assert!(PhonePosteriors::new(40, 0.0, &[0.0; 40]).is_err());
    assert!(PhonePosteriors::new(40, STEP_MS, &[f32::NAN; 40]).is_err());
}
