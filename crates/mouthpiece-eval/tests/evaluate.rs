//! The full evaluation (engine, compare folder, report, plots) on a tiny corpus written into a
//! temporary folder: two speakers, one file with an unknown phone, one audio file without labels.

use std::path::{Path, PathBuf};

use mouthpiece_core::Model;
use mouthpiece_eval::report::{write_confusion12, write_confusion_class};
use mouthpiece_eval::{evaluate, EvalOptions, Outcome, System};
use mouthpiece_io::corpus::{scan_corpus, CorpusOptions};
use mouthpiece_testkit::write_phones_textgrid;

struct TempDir(PathBuf);

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn temp_dir(tag: &str) -> TempDir {
    let dir = std::env::temp_dir().join(format!("mouthpiece-eval-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    TempDir(dir)
}

/// 16-bit mono 16 kHz PCM: a tone with a silent first and last fifth.
fn write_wav(path: &Path, seconds: f64) {
    let n = (seconds * 16_000.0) as u32;
    let samples = (0..n).map(|i| {
        let voiced = i > n / 5 && i < 4 * n / 5;
        let t = f64::from(i) / 16_000.0;
        let x = if voiced {
            (t * 180.0 * std::f64::consts::TAU).sin() * 8000.0
        } else {
            0.0
        };
        x as i16
    });
    mouthpiece_testkit::write_wav(path, 16_000, samples);
}

const PHONES: [(f64, f64, &str); 5] = [
    (0.0, 0.2, ""),
    (0.2, 0.45, "M"),
    (0.45, 0.7, "AA1"),
    (0.7, 0.8, "S"),
    (0.8, 1.0, "sil"),
];

fn write_corpus(root: &Path) {
    for (spk, id) in [("AA", "1"), ("AA", "2"), ("BB", "1"), ("BB", "2")] {
        std::fs::create_dir_all(root.join(spk)).unwrap();
        write_wav(&root.join(format!("{spk}/{id}.wav")), 1.0);
        write_phones_textgrid(&root.join(format!("{spk}/{id}.TextGrid")), &PHONES);
    }
    write_wav(&root.join("BB/bad.wav"), 1.0);
    let bad = [(0.0, 0.5, "AA1"), (0.5, 1.0, "QQ")];
    write_phones_textgrid(&root.join("BB/bad.TextGrid"), &bad);
    write_wav(&root.join("BB/unlabelled.wav"), 0.2);
}

#[test]
fn engine_and_compare_outputs_are_scored_and_problems_reported() {
    let tmp = temp_dir("full");
    let root = tmp.0.join("corpus");
    write_corpus(&root);
    let compare = tmp.0.join("other");
    std::fs::create_dir_all(compare.join("AA")).unwrap();
    // Rest, then closed lips at 0.2 s, open at 0.45 s, teeth at 0.7 s, rest at 0.8 s: exact.
    std::fs::write(
        compare.join("AA/1.tsv"),
        "0.00\tX\n0.20\tA\n0.45\tD\n0.70\tB\n0.80\tX\n1.00\tX\n",
    )
    .unwrap();

    let corpus = scan_corpus(&root, &CorpusOptions::default()).unwrap();
    let model = Model::seeded(16, 6, 7);
    let opts = EvalOptions {
        compare: vec![compare.clone()],
        ..Default::default()
    };
    let report = evaluate(&model, &corpus, &opts).unwrap();
    assert_eq!(
        report.systems,
        [System::Engine, System::CueFiles(compare.clone())]
    );
    assert_eq!(report.files.len(), 4);
    assert_eq!(report.skipped.len(), 1);
    assert_eq!(report.failed.len(), 1);
    assert!(
        report.failed[0].reason.contains("bad.TextGrid") && report.failed[0].reason.contains("QQ")
    );
    assert!(report.has_failures());

    for file in &report.files {
        assert_eq!(file.frames, 24);
        let Outcome::Scored(engine) = &file.outcomes[0] else {
            panic!("{:?}", file.outcomes[0])
        };
        assert_eq!((engine.frames, engine.frames12), (24, 24));
    }
    let Outcome::Scored(exact) = &report.files[0].outcomes[1] else {
        panic!()
    };
    assert_eq!(
        (exact.frames, exact.correct_class, exact.correct_rhubarb),
        (24, 24, 24)
    );
    assert!(report.files[1..]
        .iter()
        .all(|f| f.outcomes[1] == Outcome::Missing));

    let engine = report.totals(0);
    assert_eq!((engine.overall.files, engine.overall.frames), (4, 96));
    assert_eq!(engine.speakers.len(), 2);
    assert_eq!(report.totals(1).missing.len(), 3);

    // The same input gives the same figures, however the files are spread over threads.
    assert_eq!(evaluate(&model, &corpus, &opts).unwrap(), report);

    let text = report.to_text();
    assert!(
        text.contains("overall") && text.contains("AA") && text.contains("compare1"),
        "{text}"
    );
    assert!(
        text.contains("1 files whose labels failed") && text.contains("QQ"),
        "{text}"
    );
    assert!(
        text.contains("compare1: scored on 1 files (3 without output, 0 failed)"),
        "{text}"
    );
    assert!(text.contains("12-set confusion"), "{text}");
    let recall: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("recall:"))
        .skip(2)
        .map(|l| l.split("  ").next().unwrap())
        .take(13)
        .collect();
    assert_eq!(
        recall[..4],
        [
            "M (closed)",
            "F (lipteeth)",
            "W-Oo (round)",
            "Neutral (rest)"
        ],
        "{text}"
    );
    assert_eq!(recall[12], "class rest", "{text}");
    let json = report.to_json();
    // The exact cue file shows every reference frame as it is.
    let exact = json["systems"][1]["overall"]["recall_mouth_class"]
        .as_object()
        .unwrap();
    assert!(
        !exact.is_empty() && exact.values().all(|r| r == 1.0),
        "{exact:?}"
    );
    assert_eq!(json["systems"][0]["overall"]["frames"], 96);
    assert_eq!(json["systems"][1]["overall"]["acc_mouth_class"], 1.0);
    assert_eq!(json["per_file"].as_array().unwrap().len(), 4);
}

#[test]
fn unsupported_frame_rate_is_an_error_before_any_file() {
    let tmp = temp_dir("fps");
    write_corpus(&tmp.0);
    let corpus = scan_corpus(&tmp.0, &CorpusOptions::default()).unwrap();
    let opts = EvalOptions {
        fps: 23,
        ..Default::default()
    };
    let err = evaluate(&Model::seeded(8, 6, 1), &corpus, &opts).unwrap_err();
    assert!(err.to_string().contains("23"), "{err}");
}

#[test]
fn heat_maps_are_png_files() {
    let tmp = temp_dir("plots");
    let mut counts = mouthpiece_eval::Counts::default();
    counts.confusion12[1][1] = 30;
    counts.confusion12[1][10] = 10;
    counts.confusion_class[0][0] = 5;
    counts.frames12 = 40;
    let p12 = tmp.0.join("confusion.png");
    write_confusion12(&p12, "test", &counts).unwrap();
    let pc = tmp.0.join("mouth.png");
    write_confusion_class(&pc, "test", &counts).unwrap();
    for p in [p12, pc] {
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }
    let err = write_confusion12(Path::new("/nonexistent/dir/c.png"), "t", &counts).unwrap_err();
    assert!(err.to_string().contains("/nonexistent/dir/c.png"), "{err}");
}
