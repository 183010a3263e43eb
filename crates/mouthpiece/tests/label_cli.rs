//! `mouthpiece label`: pseudo-labels a corpus scan and `train` read back, what it refuses, and
//! (where the binary has a phone model) how close its phones come to forced-aligned ones.

mod common;

use std::path::Path;

use common::{arg, assert_fails_with, fixtures, mouthpiece, printed, stderr};
use mouthpiece_core::animator::PhoneInterval;
use mouthpiece_core::phones::phone_class;
use mouthpiece_io::corpus::read_phones;
use mouthpiece_io::read_textgrid;

/// The phone class at each 10 ms step's centre (stress marks and case aside).
fn steps(phones: &[PhoneInterval]) -> Vec<usize> {
    let end = phones.last().map_or(0.0, |p| p.end);
    (0..(end * 100.0) as usize)
        .map(|t| {
            let centre = (t as f64 + 0.5) / 100.0;
            phones
                .iter()
                .find(|p| p.end > centre)
                .map_or(0, |p| phone_class(&p.label).unwrap())
        })
        .collect()
}

/// Labels the LibriVox fixture into `out`; `None` (with a note) when the binary has no
/// built-in phone model.
fn label_fixture(out: &Path, extra: &[&str]) -> Option<std::process::Output> {
    let input = fixtures().join("librivox");
    let mut args = vec!["label", arg(&input), "-o", arg(out), "-q"];
    args.extend_from_slice(extra);
    let run = mouthpiece(&args);
    if stderr(&run).contains("no phone model is built into") {
        eprintln!("skipped: this binary has no built-in phone model");
        return None;
    }
    Some(run)
}

#[test]
fn labels_are_phones_near_the_forced_alignment_and_train_reads_them() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("labelled");
    let Some(run) = label_fixture(&out, &[]) else {
        return;
    };
    assert!(run.status.success(), "{}", printed(&run));
    let (mut same, mut total) = (0, 0);
    let mut ids: Vec<String> = std::fs::read_dir(fixtures().join("librivox"))
        .unwrap()
        .filter_map(|e| {
            e.unwrap()
                .path()
                .file_stem()
                .map(|s| s.to_string_lossy().into())
        })
        .filter(|stem: &String| stem.starts_with("austen-"))
        .collect();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 5, "{ids:?}");
    for id in &ids {
        let audio = fixtures().join(format!("librivox/{id}.flac"));
        let link = out.join(format!("{id}.flac"));
        assert_eq!(
            std::fs::read(&link).unwrap(),
            std::fs::read(&audio).unwrap()
        );
        let grid = read_textgrid(&out.join(format!("{id}.TextGrid"))).unwrap();
        let names: Vec<&str> = grid.tiers.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["phones"], "no script, no words");
        let mine = read_phones(&out.join(format!("{id}.TextGrid"))).unwrap();
        let truth = read_phones(&fixtures().join(format!("librivox/{id}.TextGrid"))).unwrap();
        let (mine, truth) = (steps(&mine), steps(&truth));
        same += mine.iter().zip(&truth).filter(|(a, b)| a == b).count();
        total += truth.len();
    }
    let agreement = same as f64 / total as f64;
    eprintln!(
        "phones read without a script: {:.1}% of steps",
        100.0 * agreement
    );
    // 64.7% with the built-in phone models, which have not heard these voices (2026-12-24);
    // guessing the commonest phone everywhere gets about a tenth.
    assert!(agreement >= 0.55, "{:.1}% of steps", 100.0 * agreement);

    let model = tmp.path().join("m.safetensors");
    let train = mouthpiece(&[
        "train",
        arg(&out),
        "-o",
        arg(&model),
        "--recipe",
        "paper",
        "--epochs",
        "1",
        "--targets",
        "phones",
    ]);
    assert!(train.status.success(), "{}", printed(&train));
    assert!(
        printed(&train).contains("labels: textgrid 4"),
        "{}",
        printed(&train)
    );
    // Mouth classes are a lip-sync model's figure.
    assert!(
        !printed(&train).contains("mouth class"),
        "{}",
        printed(&train)
    );
}

#[test]
fn existing_outputs_are_kept_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("labelled");
    std::fs::create_dir_all(&out).unwrap();
    let precious = out.join("austen-0870.TextGrid");
    std::fs::write(&precious, "precious").unwrap();
    let Some(run) = label_fixture(&out, &[]) else {
        return;
    };
    assert_fails_with(&run, 2, "pass --force");
    assert_eq!(std::fs::read_to_string(&precious).unwrap(), "precious");
    assert!(
        !out.join("austen-0880.TextGrid").exists(),
        "nothing is written"
    );
    let run = label_fixture(&out, &["--force"]).unwrap();
    assert!(run.status.success(), "{}", printed(&run));
    assert!(read_textgrid(&precious).is_ok());
}

#[test]
fn standard_input_and_a_bad_phone_model_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("labelled");
    let run = mouthpiece(&["label", "-", "-o", arg(&out)]);
    assert_fails_with(&run, 2, "not standard input");
    let not_a_model = tmp.path().join("phones.safetensors");
    std::fs::write(&not_a_model, "not a model").unwrap();
    let clip = common::clip();
    let run = mouthpiece(&[
        "label",
        arg(&clip),
        "-o",
        arg(&out),
        "--phone-model",
        arg(&not_a_model),
    ]);
    assert_eq!(run.status.code(), Some(1), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("phones.safetensors"),
        "{}",
        stderr(&run)
    );
    assert!(!out.exists(), "nothing is written");
}
