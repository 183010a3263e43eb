//! Corpus discovery and reference tracks on the hand-made fixtures in `tests/data/corpus/`. The
//! fixtures hold only labels; each test copies them into a fresh temporary folder and writes
//! short WAV files beside them, so no binary fixtures live in the repository.

use std::path::{Path, PathBuf};

use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_core::Viseme::{self, *};
use mouthpiece_io::corpus::{
    reference_track, scan_corpora, scan_corpus, Corpus, CorpusError, CorpusItem, CorpusOptions,
    LabelKind, ReferenceError,
};

fn fixtures(tree: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/corpus")
        .join(tree)
}

/// A temporary folder, removed when dropped.
struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A fresh copy of fixture `tree` in the temporary folder, with a WAV for each listed stem.
fn corpus_copy(tree: &str, test: &str, wavs: &[&str]) -> TempDir {
    let dir = std::env::temp_dir().join(format!("mouthpiece-corpus-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    copy_tree(&fixtures(tree), &dir);
    for stem in wavs {
        write_wav(&dir.join(format!("{stem}.wav")), 0.5);
    }
    TempDir(dir)
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let target = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_tree(&path, &target);
        } else {
            std::fs::copy(&path, &target).unwrap();
        }
    }
}

/// 16-bit mono 16 kHz PCM: a quiet 220 Hz tone of `seconds`.
fn write_wav(path: &Path, seconds: f64) {
    let n = (seconds * 16_000.0) as u32;
    let tone = (0..n).map(|i| {
        let x = (f64::from(i) * 220.0 * std::f64::consts::TAU / 16_000.0).sin() * 3000.0;
        x as i16
    });
    mouthpiece_testkit::write_wav(path, 16_000, tone);
}

const GOOD_WAVS: [&str; 6] = ["AA/s1", "AA/s2", "AA/unlabelled", "BB/s1", "BB/s3", "BB/s4"];

#[test]
fn scan_pairs_audio_with_labels_and_reports_unlabelled_audio() {
    let root = corpus_copy("good", "scan", &GOOD_WAVS);
    let corpus = scan_corpus(&root, &CorpusOptions::default()).unwrap();
    let found: Vec<_> = corpus
        .items
        .iter()
        .map(|i| {
            (
                i.rel.to_str().unwrap(),
                i.label_kind,
                i.speaker.as_str(),
                i.gender,
            )
        })
        .collect();
    assert_eq!(
        found,
        [
            ("AA/s1", LabelKind::TextGrid, "AA", Some('F')),
            ("AA/s2", LabelKind::Rhubarb, "AA", Some('F')),
            ("BB/s1", LabelKind::TextGrid, "BB", Some('M')),
            ("BB/s3", LabelKind::Moho, "BB", Some('M')),
            ("BB/s4", LabelKind::Papagayo, "BB", Some('M')),
        ]
    );
    assert_eq!(corpus.items[0].sentence, "s1");
    assert_eq!(corpus.items[0].labels, root.join("AA/s1.TextGrid"));
    assert_eq!(corpus.skipped.len(), 1);
    assert_eq!(corpus.skipped[0].path, root.join("AA/unlabelled.wav"));
    assert_eq!(corpus.speakers(), ["AA", "BB"]);
}

#[test]
fn speaker_filters_include_and_exclude() {
    let root = corpus_copy("good", "filters", &GOOD_WAVS);
    let only_bb = CorpusOptions {
        speakers: vec!["BB".into()],
        ..Default::default()
    };
    let corpus = scan_corpus(&root, &only_bb).unwrap();
    assert_eq!(corpus.items.len(), 3);
    assert_eq!(corpus.filtered_out, 2);
    let not_bb = CorpusOptions {
        exclude_speakers: vec!["BB".into()],
        ..Default::default()
    };
    assert_eq!(scan_corpus(&root, &not_bb).unwrap().items.len(), 2);
    let lower_case = CorpusOptions {
        speakers: vec!["bb".into()],
        ..Default::default()
    };
    assert_eq!(scan_corpus(&root, &lower_case).unwrap().items.len(), 3);
    let nobody = CorpusOptions {
        speakers: vec!["ZZ".into()],
        ..Default::default()
    };
    let err = scan_corpus(&root, &nobody).unwrap_err().to_string();
    assert!(
        err.ends_with(
            "for the selected speakers (--speakers ZZ; 5 labelled files of other speakers: AA, BB)"
        ),
        "{err}"
    );
}

#[test]
fn manifest_overrides_the_layout() {
    let root = corpus_copy("good", "manifest", &GOOD_WAVS);
    let opts = CorpusOptions {
        manifest: Some(root.join("manifest.tsv")),
        ..Default::default()
    };
    let corpus = scan_corpus(&root, &opts).unwrap();
    let s2 = item(&corpus, "AA/s2");
    assert_eq!(
        (s2.speaker.as_str(), s2.gender, s2.sentence.as_str()),
        ("Zed", Some('M'), "sentence-two")
    );
    // Empty cells fall back to the layout.
    let s3 = item(&corpus, "BB/s3");
    assert_eq!(
        (s3.speaker.as_str(), s3.gender, s3.sentence.as_str()),
        ("BB", Some('M'), "three")
    );

    std::fs::write(root.join("bad.tsv"), "file\tspeaker\n").unwrap();
    let opts = CorpusOptions {
        manifest: Some(root.join("bad.tsv")),
        ..Default::default()
    };
    let err = scan_corpus(&root, &opts).unwrap_err().to_string();
    assert!(err.contains("bad.tsv:1: no `path` column"), "{err}");
}

#[test]
fn missing_and_empty_corpora_are_errors() {
    let err = scan_corpus(Path::new("/nonexistent/corpus"), &CorpusOptions::default()).unwrap_err();
    assert!(matches!(err, CorpusError::NotFound { .. }));
    assert!(err.to_string().contains("/nonexistent/corpus"), "{err}");

    let root = corpus_copy("good", "empty", &[]);
    write_wav(&root.join("lonely.wav"), 0.1);
    let err = scan_corpus(&root, &CorpusOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("no labelled audio") && err.contains("1 audio files have no label"),
        "{err}"
    );
}

#[test]
fn single_file_roots_and_several_roots() {
    let root = corpus_copy("good", "single", &GOOD_WAVS);
    let corpus = scan_corpus(&root.join("AA/s2.wav"), &CorpusOptions::default()).unwrap();
    assert_eq!(corpus.items.len(), 1);
    assert_eq!(corpus.items[0].rel, Path::new("s2"));
    assert_eq!(
        (corpus.items[0].speaker.as_str(), corpus.items[0].gender),
        ("AA", Some('F'))
    );

    let both = scan_corpora(
        &[root.join("AA"), root.join("BB")],
        &CorpusOptions::default(),
    )
    .unwrap();
    assert_eq!(both.items.len(), 5);
    assert_eq!(both.items[2].rel, Path::new("s1"));
}

#[test]
fn a_flac_is_preferred_over_a_wav_of_the_same_name() {
    let root = corpus_copy("good", "dupes", &GOOD_WAVS);
    std::fs::copy(root.join("AA/s1.wav"), root.join("AA/s1.flac")).unwrap();
    let corpus = scan_corpus(&root, &CorpusOptions::default()).unwrap();
    assert_eq!(corpus.items[0].audio, root.join("AA/s1.flac"));
    assert!(corpus
        .skipped
        .iter()
        .any(|s| s.path == root.join("AA/s1.wav")));
}

/// The item of `corpus` at `rel`.
fn item<'a>(corpus: &'a Corpus, rel: &str) -> &'a CorpusItem {
    let found = corpus.items.iter().find(|i| i.rel == Path::new(rel));
    found.unwrap_or_else(|| panic!("no item {rel}"))
}

/// Checks the 24 fps reference track of each `(item, style, frames)` case, all in one copy of
/// the good corpus.
fn assert_tracks(test: &str, cases: &[(&str, AnimatorStyle, [Viseme; 12])]) {
    let root = corpus_copy("good", test, &GOOD_WAVS);
    let corpus = scan_corpus(&root, &CorpusOptions::default()).unwrap();
    for (rel, style, frames) in cases {
        let track = reference_track(item(&corpus, rel), 24, *style).unwrap();
        assert_eq!(track.fps, 24);
        assert_eq!(track.frames, frames, "{rel}");
    }
}

#[test]
fn textgrid_references_use_the_rule_animator() {
    // Centres (k + 0.5)/24 s; HH before AY takes Ah; the lone Ee of BB/s1 takes the S before it.
    assert_tracks(
        "textgrid-tracks",
        &[
            (
                "AA/s1",
                AnimatorStyle::Default,
                [
                    Neutral, Neutral, Ah, Ah, Ah, Ah, Ah, M, M, M, Neutral, Neutral,
                ],
            ),
            (
                "BB/s1",
                AnimatorStyle::Default,
                [
                    Neutral, Neutral, S, S, S, S, Neutral, Neutral, Neutral, Neutral, Neutral,
                    Neutral,
                ],
            ),
        ],
    );
}

#[test]
fn cue_file_references_are_sampled_at_frame_centres() {
    assert_tracks(
        "cue-file-tracks",
        &[
            // Rhubarb TSV: X, B from 0.10 s, X from 0.30 s; B's representative is D.
            (
                "AA/s2",
                AnimatorStyle::Default,
                [
                    Neutral, Neutral, D, D, D, D, D, Neutral, Neutral, Neutral, Neutral, Neutral,
                ],
            ),
            // Moho: frame 4 (0.13 s) A, frame 10 (0.38 s) X, end at frame 13 (0.50 s).
            (
                "BB/s3",
                AnimatorStyle::Default,
                [
                    Neutral, Neutral, Neutral, M, M, M, M, M, M, Neutral, Neutral, Neutral,
                ],
            ),
            // Papagayo: rest, etc from frame 2, AI from frame 5, rest after the phrase ends
            // (frame 8).
            (
                "BB/s4",
                AnimatorStyle::Smooth,
                [
                    Neutral, Neutral, D, D, D, Ah, Ah, Ah, Ah, Neutral, Neutral, Neutral,
                ],
            ),
        ],
    );
}

#[test]
fn bad_label_files_give_errors_naming_the_file() {
    let root = corpus_copy(
        "bad",
        "bad",
        &[
            "CC/unknown",
            "CC/fine",
            "CC/malformed",
            "CC/nophones",
            "CC/shape",
        ],
    );
    let corpus = scan_corpus(&root, &CorpusOptions::default()).unwrap();
    assert_eq!(corpus.items.len(), 5);
    for item in &corpus.items {
        let result = reference_track(item, 24, AnimatorStyle::Default);
        let stem = item.rel.file_name().unwrap().to_str().unwrap();
        if stem == "fine" {
            assert_eq!(result.unwrap().frames.len(), 12);
            continue;
        }
        let err = result.unwrap_err();
        let msg = err.to_string();
        let ext = if stem == "shape" { "tsv" } else { "TextGrid" };
        assert!(msg.contains(&format!("{stem}.{ext}")), "{msg}");
        match stem {
            "unknown" => {
                assert!(matches!(err, ReferenceError::UnknownPhone { .. }));
                assert!(msg.contains("\"QX1\""), "{msg}");
            }
            "malformed" => assert!(matches!(err, ReferenceError::Label(_)), "{msg}"),
            "nophones" => assert!(
                msg.contains("no interval tier named \"phones\"") && msg.contains("\"words\""),
                "{msg}"
            ),
            "shape" => assert!(msg.contains("shape \"Q\" is not a shape"), "{msg}"),
            other => panic!("unexpected fixture {other}"),
        }
    }
}

#[test]
fn scanned_unlabelled_every_audio_file_is_an_item_without_a_reference() {
    let root = corpus_copy("good", "unlabelled", &GOOD_WAVS);
    let opts = CorpusOptions {
        unlabelled: true,
        ..Default::default()
    };
    let corpus = scan_corpus(&root, &opts).unwrap();
    let names: Vec<String> = corpus
        .items
        .iter()
        .map(|i| i.rel.display().to_string())
        .collect();
    let wanted: Vec<String> = GOOD_WAVS.iter().map(|s| s.to_string()).collect();
    assert_eq!(names, wanted, "labelled or not");
    assert!(corpus
        .items
        .iter()
        .all(|i| i.label_kind == LabelKind::Unlabelled));
    assert!(corpus.skipped.is_empty());
    assert_eq!(item(&corpus, "BB/s3").speaker, "BB");
    let err = reference_track(item(&corpus, "AA/s1"), 24, AnimatorStyle::Default).unwrap_err();
    assert!(
        err.to_string()
            .contains("s1.wav: unlabelled audio has no reference"),
        "{err}"
    );
}
