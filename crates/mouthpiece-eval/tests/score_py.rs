//! Agreement with the reference scorer `shared/tools/score.py` on Rhubarb 1.14's outputs for the
//! dev speakers (TF2, SM2: 108 files), frame by frame and in its printed figures. Needs
//! `<workspace>/../shared` and `python3`; skips with a note without them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_eval::compare::{find_output, load_prediction};
use mouthpiece_eval::{score_cue_dirs, EvalOptions, Prediction};
use mouthpiece_io::corpus::{reference_track, scan_corpus, Corpus, CorpusOptions};
use serde_json::Value;

const MODES: [&str; 3] = ["sphinx", "phonetic", "dialog"];
const SPEAKERS: [&str; 2] = ["TF2", "SM2"];

fn shared() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared");
    let ok = dir.join("tools/score.py").is_file() && dir.join("corpora/vcc2016/eval").is_dir();
    let python = Command::new("python3").arg("--version").output().is_ok();
    if !ok || !python {
        eprintln!(
            "note: skipping the score.py agreement test ({} or python3 missing)",
            dir.display()
        );
        return None;
    }
    Some(dir)
}

fn dev_corpus(shared: &Path) -> Corpus {
    let opts = CorpusOptions {
        speakers: SPEAKERS.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    scan_corpus(&shared.join("corpora/vcc2016/eval"), &opts).unwrap()
}

fn rhubarb_dir(shared: &Path, mode: &str) -> PathBuf {
    shared
        .join("reference/rhubarb/vcc2016")
        .join(mode)
        .join("eval")
}

/// score.py's own reference and sampled prediction for each dev file, via its functions.
fn python_tracks(shared: &Path, pred: &Path) -> BTreeMap<String, (Vec<String>, Vec<String>)> {
    const DUMP: &str = r#"
import importlib.util, json, os, sys
spec = importlib.util.spec_from_file_location("score", sys.argv[1])
s = importlib.util.module_from_spec(spec); spec.loader.exec_module(s)
gt, pred, out = sys.argv[2], sys.argv[3], {}
for spk in sys.argv[4].split(","):
    for name in sorted(os.listdir(os.path.join(gt, spk))):
        if name.endswith(".TextGrid"):
            rel = spk + "/" + name[:-len(".TextGrid")]
            ref = s.reference_track(s.read_textgrid_phones(os.path.join(gt, spk, name)))
            out[rel] = [ref, s.sample(s.read_cues(os.path.join(pred, rel + ".tsv")), len(ref))]
print(json.dumps(out))
"#;
    let gt = shared.join("corpora/vcc2016/eval");
    let speakers = SPEAKERS.join(",");
    python_json(
        DUMP,
        shared,
        &[gt.as_os_str(), pred.as_os_str(), speakers.as_ref()],
    )
}

/// What the Python program `code` prints as JSON when run with score.py's path and `args`.
fn python_json<T: serde::de::DeserializeOwned>(
    code: &str,
    shared: &Path,
    args: &[&std::ffi::OsStr],
) -> T {
    let output = mouthpiece_testkit::run_ok(
        Command::new("python3")
            .arg("-c")
            .arg(code)
            .arg(shared.join("tools/score.py"))
            .args(args),
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

fn shape_names(p: &Prediction) -> Vec<String> {
    match p {
        Prediction::Visemes(v) => v.iter().map(|v| v.name().to_string()).collect(),
        Prediction::Chart { shapes, .. } => shapes.iter().map(|s| s.to_string()).collect(),
    }
}

#[test]
fn reference_and_sampled_predictions_match_score_py_frame_by_frame() {
    let Some(shared) = shared() else { return };
    let corpus = dev_corpus(&shared);
    assert_eq!(corpus.items.len(), 108);
    let dir = rhubarb_dir(&shared, "sphinx");
    let python = python_tracks(&shared, &dir);
    assert_eq!(python.len(), 108);
    for item in &corpus.items {
        let rel = item.rel.to_str().unwrap();
        let (py_ref, py_pred) = &python[rel];
        let reference = reference_track(item, 24, AnimatorStyle::Default).unwrap();
        let ours: Vec<&str> = reference.frames.iter().map(|v| v.name()).collect();
        assert_eq!(&ours, py_ref, "{rel}: reference track");
        let path = find_output(&dir, item).unwrap();
        let predicted = load_prediction(&path, 24, reference.frames.len()).unwrap();
        assert_eq!(
            &shape_names(&predicted),
            py_pred,
            "{rel}: sampled prediction"
        );
    }
}

/// A folder of links to just the dev speakers' TextGrids: score.py scores every TextGrid under
/// its GT_DIR.
fn dev_gt_dir(shared: &Path, tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mouthpiece-eval-gt-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for spk in SPEAKERS {
        std::fs::create_dir_all(dir.join(spk)).unwrap();
        let src = shared.join("corpora/vcc2016/eval").join(spk);
        for entry in std::fs::read_dir(&src).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "TextGrid") {
                std::os::unix::fs::symlink(&path, dir.join(spk).join(path.file_name().unwrap()))
                    .unwrap();
            }
        }
    }
    dir
}

/// `score.py GT PRED --json`, with every figure as the text Python prints for it (`repr`, the
/// shortest exact decimal), so the comparison below is exact; the recall maps keep their keys.
fn run_score_py(shared: &Path, gt: &Path, pred: &Path) -> BTreeMap<String, Value> {
    const WRAP: &str = r#"
import json, subprocess, sys
out = subprocess.run([sys.executable] + sys.argv[1:] + ["--json"], capture_output=True, text=True, check=True).stdout
exact = lambda v: {a: repr(b) for a, b in v.items()} if isinstance(v, dict) else repr(v)
print(json.dumps({k: exact(v) for k, v in json.loads(out).items()}))
"#;
    python_json(WRAP, shared, &[gt.as_os_str(), pred.as_os_str()])
}

/// Every figure of score.py equals ours exactly (`None` is JSON `null` on our side).
fn assert_agrees(what: &str, ours: &Value, py: &BTreeMap<String, Value>) {
    assert_eq!(
        py["missing"], "0",
        "{what}: score.py found files without predictions"
    );
    for key in ["files", "frames"] {
        assert_eq!(ours[key].to_string(), py[key], "{what}: {key}");
    }
    for key in [
        "acc12",
        "acc_rhubarb_set",
        "acc_mouth_class",
        "transition_ratio",
        "gt_changes_per_s",
    ] {
        assert_same_figure(&format!("{what}: {key}"), &ours[key], &py[key]);
    }
    for key in ["recall12", "recall_mouth_class"] {
        let what = format!("{what}: {key}");
        match py[key].as_object() {
            None => assert_same_figure(&what, &ours[key], &py[key]),
            Some(theirs) => {
                let ours = ours[key]
                    .as_object()
                    .unwrap_or_else(|| panic!("{what}: null"));
                let keys =
                    |m: &serde_json::Map<String, Value>| m.keys().cloned().collect::<Vec<_>>();
                assert_eq!(keys(ours), keys(theirs), "{what}: keys");
                for (name, figure) in theirs {
                    assert_same_figure(&format!("{what} {name}"), &ours[name], figure);
                }
            }
        }
    }
}

/// Our figure (a number or `null`) against score.py's `repr` of it (a number or `None`).
fn assert_same_figure(what: &str, ours: &Value, py_repr: &Value) {
    let py_repr = py_repr
        .as_str()
        .unwrap_or_else(|| panic!("{what}: {py_repr}"));
    assert_eq!(
        ours.as_f64(),
        py_repr.parse::<f64>().ok(),
        "{what} (score.py {py_repr})"
    );
}

/// Our overall figures for the cue files in `pred` against `gt`, checked against score.py's
/// (printed, under `what`).
fn agreed_figures(shared: &Path, corpus: &Corpus, gt: &Path, pred: &Path, what: &str) -> Value {
    let py = run_score_py(shared, gt, pred);
    let opts = EvalOptions {
        compare: vec![pred.to_path_buf()],
        ..Default::default()
    };
    let report = score_cue_dirs(corpus, &opts);
    let ours = report.to_json()["systems"][0]["overall"].clone();
    eprintln!("{what}: score.py {py:?}");
    assert_agrees(what, &ours, &py);
    ours
}

#[test]
fn figures_match_score_py_for_every_rhubarb_mode() {
    let Some(shared) = shared() else { return };
    let corpus = dev_corpus(&shared);
    let gt = dev_gt_dir(&shared, "rhubarb");
    for mode in MODES {
        let dir = rhubarb_dir(&shared, mode);
        agreed_figures(&shared, &corpus, &gt, &dir, mode);
    }
    let _ = std::fs::remove_dir_all(&gt);
}

#[test]
fn rhubarb_sphinx_mouth_class_is_the_published_figure() {
    let Some(shared) = shared() else { return };
    let opts = EvalOptions {
        compare: vec![rhubarb_dir(&shared, "sphinx")],
        ..Default::default()
    };
    let report = score_cue_dirs(&dev_corpus(&shared), &opts);
    let acc = report.totals(0).overall.acc_mouth_class().unwrap();
    assert_eq!(format!("{:.1}", 100.0 * acc), "59.3");
}

/// 12-set cue files (what `mouthpiece sync --set ch12` writes): the reference delayed by two
/// frames with every Ee shown as S, so 12-set, Rhubarb-set and mouth-class figures all differ.
fn write_ch12_predictions(corpus: &Corpus, dir: &Path) {
    use mouthpiece_core::Viseme;
    use mouthpiece_io::cues::{write_cues, CueFormat, CueTrack, WriteOptions};
    for item in &corpus.items {
        let reference = reference_track(item, 24, AnimatorStyle::Default).unwrap();
        let mut frames = vec![Viseme::Neutral; 2];
        frames.extend(
            reference
                .frames
                .iter()
                .map(|&v| if v == Viseme::Ee { Viseme::S } else { v }),
        );
        frames.truncate(reference.frames.len());
        let names: Vec<&str> = frames.iter().map(|v| v.name()).collect();
        let track = CueTrack::from_frame_shapes("", &names, 24.0);
        let path = item.path_in(dir, "tsv");
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        let opts = WriteOptions {
            rest_shape: "Neutral",
            ..Default::default()
        };
        write_cues(
            &track,
            CueFormat::Tsv,
            &opts,
            &mut std::fs::File::create(&path).unwrap(),
        )
        .unwrap();
    }
}

#[test]
fn twelve_set_cue_files_match_score_py() {
    let Some(shared) = shared() else { return };
    let corpus = dev_corpus(&shared);
    let pred = std::env::temp_dir().join(format!("mouthpiece-eval-ch12-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&pred);
    write_ch12_predictions(&corpus, &pred);
    let gt = dev_gt_dir(&shared, "ch12");
    let ours = agreed_figures(&shared, &corpus, &gt, &pred, "ch12");
    assert!(ours["acc12"].as_f64().unwrap() < 1.0);
    // Every Ee is shown as S; the others lose only what the two frames' delay costs them.
    assert_eq!(ours["recall12"]["Ee"].as_f64(), Some(0.0));
    let m = ours["recall12"]["M"].as_f64().unwrap();
    assert!(m > 0.0 && m < 1.0, "M recall {m}");
    let _ = std::fs::remove_dir_all(&pred);
    let _ = std::fs::remove_dir_all(&gt);
}
