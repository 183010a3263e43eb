//! The whole tool on a synthetic corpus: speaker B's recording is speaker A's audio time-warped
//! by a known warp, with phones moved by the same warp. The track carried from A onto B must
//! match B's own track, and the written label files must be read back by the corpus scanner.

use std::path::Path;

use mouthpiece_augment::output::{chosen_pairs, label_files, report_tsv, write_labels};
use mouthpiece_augment::{augment, validate, AugmentConfig, AugmentError, ReferenceSpec};
use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_core::features::synth::speech_like;
use mouthpiece_io::corpus::{reference_track, scan_corpus, CorpusOptions, LabelKind};

const RATE: u32 = 16_000;

fn write_wav(path: &Path, samples: &[f32]) {
    let pcm = samples.iter().map(|&s| mouthpiece_testkit::pcm16(s));
    mouthpiece_testkit::write_wav(path, RATE, pcm);
}

/// Target time τ ↦ reference time: slower, then faster, then as is (slopes 0.8, 1.25, 1).
fn warp(tau: f64) -> f64 {
    if tau < 1.25 {
        0.8 * tau
    } else if tau < 2.05 {
        1.0 + 1.25 * (tau - 1.25)
    } else {
        2.0 + (tau - 2.05)
    }
}

fn inverse_warp(t: f64) -> f64 {
    if t < 1.0 {
        t / 0.8
    } else if t < 2.0 {
        1.25 + (t - 1.0) / 1.25
    } else {
        2.05 + (t - 2.0)
    }
}

const PHONES: [(f64, f64, &str); 12] = [
    (0.0, 0.2, ""),
    (0.2, 0.45, "M"),
    (0.45, 0.8, "AA1"),
    (0.8, 1.05, "S"),
    (1.05, 1.4, "IY1"),
    (1.4, 1.6, "F"),
    (1.6, 1.95, "OW1"),
    (1.95, 2.15, "L"),
    (2.15, 2.5, "UW1"),
    (2.5, 2.7, "P"),
    (2.7, 2.95, "ER0"),
    (2.95, 3.2, ""),
];

fn build_corpus(root: &Path) {
    let x = speech_like(RATE, 3.2, 7);
    let duration = inverse_warp(3.2);
    let n = (duration * f64::from(RATE)) as usize;
    let y: Vec<f32> = (0..n)
        .map(|k| {
            let pos = warp(k as f64 / f64::from(RATE)) * f64::from(RATE);
            let i = pos.floor() as usize;
            let f = (pos - i as f64) as f32;
            let a = x.get(i).copied().unwrap_or(0.0);
            let b = x.get(i + 1).copied().unwrap_or(a);
            a + f * (b - a)
        })
        .collect();
    let moved: Vec<(f64, f64, &str)> = PHONES
        .iter()
        .map(|&(a, b, p)| (inverse_warp(a), inverse_warp(b), p))
        .collect();
    for (spk, audio, phones) in [("A", &x, PHONES.to_vec()), ("B", &y, moved)] {
        std::fs::create_dir_all(root.join(spk)).unwrap();
        write_wav(&root.join(format!("{spk}/s1.wav")), audio);
        mouthpiece_testkit::write_phones_textgrid(
            &root.join(format!("{spk}/s1.TextGrid")),
            &phones,
        );
    }
    std::fs::write(root.join("speakers.tsv"), "speaker\tgender\nA\tF\nB\tF\n").unwrap();
}

#[test]
fn warped_recording_receives_a_matching_track_and_files_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("corpus");
    build_corpus(&root);
    let corpus = scan_corpus(&root, &CorpusOptions::default()).unwrap();
    let config = AugmentConfig::default();
    let spec = ReferenceSpec::parse("A").unwrap();
    let outcome = augment(&corpus.items, &spec, &config);
    assert_eq!(outcome.pairs.len(), 1);
    let pair = &outcome.pairs[0];
    assert!(pair.accepted(), "{:?}", pair.rejection);

    let own: Vec<_> = corpus
        .items
        .iter()
        .map(|i| Some(reference_track(i, 24, AnimatorStyle::Default).map_err(AugmentError::from)))
        .collect();
    let v = validate(&corpus.items, &outcome, &own, config.min_run());
    let dtw_rate = v.all.dtw.viseme_rate();
    let linear_rate = v.all.linear.viseme_rate();
    assert!(dtw_rate >= 0.85, "DTW agreement {dtw_rate:.3}");
    assert!(
        dtw_rate > linear_rate,
        "DTW {dtw_rate:.3} vs linear {linear_rate:.3}"
    );

    let out = dir.path().join("out");
    let chosen = chosen_pairs(&outcome);
    let files = label_files(&outcome, &chosen, false);
    let written = write_labels(&out, &corpus.items, &files, false).unwrap();
    assert_eq!(written, vec![out.join("B/s1.tsv")]);
    assert!(std::fs::symlink_metadata(out.join("B/s1.wav"))
        .unwrap()
        .is_symlink());
    // Writing again without force refuses to replace the label file.
    assert!(write_labels(&out, &corpus.items, &files, false).is_err());
    assert!(write_labels(&out, &corpus.items, &files, true).is_ok());

    let back = scan_corpus(&out, &CorpusOptions::default()).unwrap();
    assert_eq!(back.items.len(), 1);
    let item = &back.items[0];
    assert_eq!(
        (item.label_kind, item.speaker.as_str()),
        (LabelKind::Rhubarb, "B")
    );
    assert_eq!(item.gender, Some('F'));
    let read = reference_track(item, 24, AnimatorStyle::Default).unwrap();
    let sent = pair.track.as_ref().unwrap();
    assert_eq!(read.frames, sent.frames);

    // With the references included the folder holds both recordings.
    let both = dir.path().join("both");
    let files = label_files(&outcome, &chosen, true);
    write_labels(&both, &corpus.items, &files, false).unwrap();
    let back = scan_corpus(&both, &CorpusOptions::default()).unwrap();
    assert_eq!(back.speakers(), ["A", "B"]);
    let a = reference_track(&back.items[0], 24, AnimatorStyle::Default).unwrap();
    assert_eq!(a.frames, own[0].as_ref().unwrap().as_ref().unwrap().frames);

    let report = report_tsv(&corpus.items, &outcome, &chosen, Some(&v));
    let line = report.lines().nth(1).unwrap();
    assert!(line.starts_with("A/s1\tB/s1\tyes\t"), "{line}");
    assert!(line.contains("\taccepted\t\tyes\t"), "{line}");
}

#[test]
fn out_of_bounds_pairs_are_reported_with_their_reason() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("corpus");
    build_corpus(&root);
    let corpus = scan_corpus(&root, &CorpusOptions::default()).unwrap();
    let mut config = AugmentConfig::default();
    config.bounds.max_duration_ratio = 1.01;
    let outcome = augment(&corpus.items, &ReferenceSpec::parse("A").unwrap(), &config);
    let why = outcome.pairs[0].rejection.as_ref().unwrap();
    assert_eq!(why.kind(), "duration-ratio");
    assert!(
        outcome.pairs[0].track.is_none(),
        "not aligned unless validating"
    );

    let mut config = AugmentConfig::default();
    config.bounds.max_cost = 0.01;
    let outcome = augment(&corpus.items, &ReferenceSpec::parse("A").unwrap(), &config);
    let r = &outcome.pairs[0];
    assert_eq!(r.rejection.as_ref().unwrap().kind(), "cost");
    assert!(r.cost.unwrap() > 0.01);
    assert!(chosen_pairs(&outcome).is_empty());
}

#[test]
fn unlabelled_audio_receives_a_track() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("corpus");
    build_corpus(&root);
    std::fs::remove_file(root.join("B/s1.TextGrid")).unwrap();
    let corpus = scan_corpus(&root, &CorpusOptions::default()).unwrap();
    assert_eq!(corpus.items.len(), 1);
    let mut items = corpus.items.clone();
    items.extend(mouthpiece_augment::unlabelled_items(&corpus));
    assert_eq!(items.len(), 2);
    let b = &items[1];
    assert!(mouthpiece_augment::is_unlabelled(b));
    assert_eq!(
        (b.speaker.as_str(), b.gender, b.sentence.as_str()),
        ("B", Some('F'), "s1")
    );
    assert_eq!(b.rel, Path::new("B/s1"));
    // Even `all` cannot make the unlabelled recording a reference.
    let outcome = augment(&items, &ReferenceSpec::All, &AugmentConfig::default());
    assert_eq!(outcome.pairs.len(), 1);
    assert!(outcome.pairs[0].accepted());
    assert_eq!(outcome.pairs[0].pair.target, 1);
}
