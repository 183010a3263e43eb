//! The command line as a new user meets it: exit codes (0 ok, 1 an input failed, 2 a usage
//! error), one-sentence messages, formats from file names, `-` for standard input and output,
//! folders as inputs, batch re-runs, devices and `info`.

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use common::{
    arg, assert_error_line, clip, error_line, fixtures, mouthpiece, seeded_model, stderr,
    sync_clip, with_seeded_model,
};
use mouthpiece_core::{Model, ModelOutputs};

#[test]
fn every_usage_error_exits_2_and_every_input_failure_1() {
    let (tmp, model) = with_seeded_model();
    let m = arg(&model);
    let clip = clip();
    let clip = arg(&clip);
    let other_dir = tmp.path().join("other");
    std::fs::create_dir(&other_dir).unwrap();
    let twin = other_dir.join("clip-16k.wav");
    std::fs::copy(clip, &twin).unwrap();
    let existing = tmp.path().join("existing.tsv");
    std::fs::write(&existing, "keep me").unwrap();
    let out_dir = tmp.path().join("out");
    let truncated = fixtures().join("audio/truncated.wav");
    let cases: Vec<(Vec<&str>, i32, &str)> = vec![
        (
            vec!["sync", clip, clip, "-m", m],
            2,
            "need an output folder: add -o DIR",
        ),
        (
            vec!["sync", clip, "--fps", "13"],
            2,
            "accepted: 12, 23.976, 24, 25, 29.97, 30, 50, 59.94, 60",
        ),
        (
            vec!["live", "--input", clip, "--fps", "29.97"],
            2,
            "29.97 fps is an NTSC rate, which only `sync` writes; accepted here: 12, 24, 25, 30, \
             50, 60",
        ),
        (
            vec!["sync", clip, "--fps", "29.97", "--dialog", "script.txt"],
            2,
            "transcript mode animates whole frame rates only, not 29.97 fps: use --fps 30",
        ),
        (
            vec!["sync", clip, "--fps", "fast"],
            2,
            "\"fast\" is not a frame rate",
        ),
        (
            vec!["sync", clip, arg(&twin), "-m", m, "-o", arg(&out_dir)],
            2,
            "would both write",
        ),
        (
            vec!["sync", clip, "-o", "x.tsv", "-f", "json"],
            2,
            "clashes with the output file",
        ),
        (
            vec!["sync", clip, "--dat-preston-blair", "-f", "dat"],
            2,
            "add --set rhubarb",
        ),
        (
            vec!["sync", clip, clip, "-o", "-"],
            2,
            "takes one input file",
        ),
        (vec!["sync", "-", clip], 2, "must be the only input"),
        (
            vec!["sync", clip, "-o", arg(&existing), "-m", m],
            2,
            "--skip-existing",
        ),
        (
            vec!["sync", clip, "--force", "--skip-existing"],
            2,
            "cannot be used with",
        ),
        (
            vec!["view", clip, "a.tsv", "--serve", "0.0.0.0:7000"],
            2,
            "loopback addresses only",
        ),
        (
            vec!["view", clip, "a.tsv", "--serve", "localhost:http"],
            2,
            "not a port number",
        ),
        (
            vec!["live", "--device", "No Such Microphone 3000"],
            2,
            "no input device matches",
        ),
        (
            vec!["eval", clip, "--compare", "nosuch-dir"],
            2,
            "--compare nosuch-dir: no such folder",
        ),
        (
            vec!["sync", "nosuch.wav", "-m", m],
            1,
            "error: nosuch.wav: file not found",
        ),
        (
            vec!["sync", arg(&truncated), "-m", m],
            1,
            "pass --allow-incomplete",
        ),
        (
            vec!["info", "-m", "nosuch.safetensors"],
            1,
            "nosuch.safetensors",
        ),
    ];
    for (args, code, message) in cases {
        let out = mouthpiece(&args);
        assert_eq!(out.status.code(), Some(code), "{args:?}:\n{}", stderr(&out));
        assert!(
            stderr(&out).contains(message),
            "{args:?}: {message:?} not in\n{}",
            stderr(&out)
        );
    }
    assert_eq!(std::fs::read_to_string(&existing).unwrap(), "keep me");
    assert!(
        !out_dir.join("clip-16k.tsv").exists(),
        "a refused batch wrote output"
    );
}

#[test]
fn help_states_the_exit_codes_and_every_command_has_examples() {
    let out = mouthpiece(&["--help"]);
    let help = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        help.contains("Exit codes: 0 success; 1 an input or processing failure"),
        "{help}"
    );
    for command in [
        "sync", "info", "eval", "live", "devices", "view", "train", "augment", "label", "plot",
    ] {
        let out = mouthpiece(&[command, "--help"]);
        let help = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(out.status.success(), "{command}");
        assert!(
            help.contains("Examples:\n  mouthpiece "),
            "{command}:\n{help}"
        );
        assert!(help.contains("Exit codes: 0 success"), "{command}");
    }
}

/// `live --help` names every image type `--mouths` loads (the server's own list).
#[test]
fn live_help_lists_every_mouth_image_type() {
    let out = mouthpiece(&["live", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout).into_owned();
    let words = help.split_whitespace().collect::<Vec<_>>().join(" ");
    let types: Vec<String> = mouthpiece_live::web::IMAGE_TYPES
        .iter()
        .map(|(ext, _)| format!(".{ext}"))
        .collect();
    assert!(
        words.contains(&format!("as {} files", types.join(", "))),
        "{help}"
    );
    assert!(words.contains(".png, .svg, .jpg, .jpeg, .webp"), "{help}");
}

#[test]
fn messages_name_the_file_once() {
    let out = mouthpiece(&["sync", "nosuch.wav"]);
    assert_eq!(error_line(&out), "error: nosuch.wav: file not found");
    let (_tmp, model) = with_seeded_model();
    let truncated = fixtures().join("audio/truncated.wav");
    let out = mouthpiece(&["sync", arg(&truncated), "-m", arg(&model)]);
    let line = error_line(&out);
    assert!(!line.contains("using what is there"), "{line}");
    assert!(
        line.ends_with(
            "; nothing was written: pass --allow-incomplete to lip-sync the part that decodes"
        ),
        "{line}"
    );
    assert_eq!(line.matches(arg(&truncated)).count(), 1, "{line}");
}

#[test]
fn the_format_follows_the_output_extension() {
    let (tmp, model) = with_seeded_model();
    for (name, starts) in [
        ("x.json", "{"),
        ("x.xml", "<?xml"),
        ("x.dat", "MohoSwitch1"),
        ("x.tsv", "0.00\t"),
        ("x.txt", "0.00\t"),
    ] {
        let path = tmp.path().join(name);
        let out = sync_clip(&model, &["-o", arg(&path)]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with(starts), "{name}: {text:.40}");
    }
    // -f agreeing with the extension is fine.
    let path = tmp.path().join("y.json");
    let out = sync_clip(&model, &["-o", arg(&path), "-f", "json"]);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn dash_is_standard_input_and_output() {
    let (_tmp, model) = with_seeded_model();
    let from_file = sync_clip(&model, &["-f", "json"]);
    assert!(from_file.status.success());
    let to_dash = sync_clip(&model, &["-o", "-", "-f", "json"]);
    assert_eq!(to_dash.stdout, from_file.stdout);
    assert!(!Path::new("-").exists());
    let mut child = Command::new(env!("CARGO_BIN_EXE_mouthpiece"))
        .args(["sync", "-", "-m", arg(&model), "-f", "json"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let audio = std::fs::read(clip()).unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(&audio));
    let from_stdin = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    assert!(from_stdin.status.success(), "{}", stderr(&from_stdin));
    // The same cues; only the sound file's name differs.
    let text = String::from_utf8(from_stdin.stdout).unwrap();
    let expected = String::from_utf8(from_file.stdout)
        .unwrap()
        .replace("\"clip-16k.wav\"", "\"-\"");
    assert_eq!(text, expected);
}

#[test]
fn folders_are_synced_recursively_into_a_mirrored_tree() {
    let (tmp, model) = with_seeded_model();
    let scenes = tmp.path().join("scenes");
    std::fs::create_dir_all(scenes.join("act1")).unwrap();
    std::fs::copy(clip(), scenes.join("act1/take.wav")).unwrap();
    std::fs::copy(
        fixtures().join("audio/clip.flac"),
        scenes.join("intro.flac"),
    )
    .unwrap();
    std::fs::write(scenes.join("notes.txt"), "not audio").unwrap();
    let cues = tmp.path().join("cues");
    let out = mouthpiece(&[
        "sync",
        arg(&scenes),
        "-m",
        arg(&model),
        "-o",
        arg(&cues),
        "-q",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(cues.join("act1/take.tsv").is_file());
    assert!(cues.join("intro.tsv").is_file());
    assert!(!cues.join("notes.tsv").exists());
    // Without -o the folder is refused, saying what to add.
    let out = mouthpiece(&["sync", arg(&scenes), "-m", arg(&model)]);
    assert_error_line(&out, 2, "add -o DIR");
}

#[test]
fn every_existing_output_is_named_and_skip_existing_reruns_the_rest() {
    let (tmp, model) = with_seeded_model();
    let inputs = tmp.path().join("in");
    std::fs::create_dir(&inputs).unwrap();
    for name in ["a", "b", "c"] {
        std::fs::copy(clip(), inputs.join(format!("{name}.wav"))).unwrap();
    }
    let cues = tmp.path().join("cues");
    std::fs::create_dir(&cues).unwrap();
    std::fs::write(cues.join("a.tsv"), "old a").unwrap();
    std::fs::write(cues.join("b.tsv"), "old b").unwrap();
    let sync = |extra: &[&str]| {
        let mut args = vec!["sync", arg(&inputs), "-m", arg(&model), "-o", arg(&cues)];
        args.extend_from_slice(extra);
        mouthpiece(&args)
    };
    let out = sync(&[]);
    assert_eq!(out.status.code(), Some(2));
    let line = error_line(&out);
    assert!(line.starts_with("error: 2 output files exist: "), "{line}");
    assert!(line.contains("a.tsv") && line.contains("b.tsv"), "{line}");
    assert!(!cues.join("c.tsv").exists());
    let out = sync(&["--skip-existing"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("note: skipping 2 inputs whose output exists"));
    assert_eq!(
        std::fs::read_to_string(cues.join("a.tsv")).unwrap(),
        "old a"
    );
    assert!(cues.join("c.tsv").is_file());
}

#[test]
fn flags_without_effect_are_warned_about_before_any_work() {
    let (_tmp, model) = with_seeded_model();
    let out = sync_clip(&model, &["--set", "rhubarb", "--dat-preston-blair"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).starts_with(
        "warning: --dat-preston-blair has no effect on tsv output (it names the shapes of Moho DAT files, -f dat)"
    ));
    // The refusal comes before the model or the audio is touched.
    let out = mouthpiece(&[
        "sync",
        "nosuch.wav",
        "-m",
        "nosuch.model",
        "--dat-preston-blair",
    ]);
    assert_error_line(&out, 2, "--dat-preston-blair");
}

#[test]
fn animation_frame_rates_are_accepted() {
    let (_tmp, model) = with_seeded_model();
    for fps in [
        "12", "23.976", "24", "25", "29.97", "30", "50", "59.94", "60",
    ] {
        let out = sync_clip(&model, &["--fps", fps, "-f", "dat"]);
        assert!(out.status.success(), "{fps}: {}", stderr(&out));
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(text.starts_with("MohoSwitch1"), "{fps}");
    }
}

/// A tiny labelled corpus: one speaker folder with the clip and a cue track beside it.
fn corpus(dir: &Path, model: &Path) -> PathBuf {
    let root = dir.join("corpus");
    std::fs::create_dir_all(root.join("Spk1")).unwrap();
    std::fs::copy(clip(), root.join("Spk1/one.wav")).unwrap();
    let labels = root.join("Spk1/one.tsv");
    let out = sync_clip(model, &["-o", arg(&labels)]);
    assert!(out.status.success(), "{}", stderr(&out));
    root
}

/// Runs `mouthpiece eval ROOT -m MODEL` with the `extra` arguments.
fn eval(root: &Path, model: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["eval", arg(root), "-m", arg(model)];
    args.extend_from_slice(extra);
    mouthpiece(&args)
}

#[test]
fn eval_matches_speakers_whatever_the_case_and_lists_them_when_none_match() {
    let (tmp, model) = with_seeded_model();
    let root = corpus(tmp.path(), &model);
    let out = eval(&root, &model, &["--speakers", "spk1", "-q"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = eval(&root, &model, &["--speakers", "nobody"]);
    assert_error_line(
        &out,
        1,
        "(--speakers nobody; 1 labelled files of other speakers: Spk1)",
    );
}

#[test]
fn eval_warns_when_the_model_was_trained_on_the_speakers() {
    let tmp = tempfile::tempdir().unwrap();
    let plain = seeded_model(tmp.path());
    let root = corpus(tmp.path(), &plain);
    let mut model = Model::seeded(32, 6, 9);
    model.metadata_mut().provenance.insert(
        "data".into(),
        serde_json::json!({"files": 1, "minutes": 0.1, "speakers": {"SPK1": 1}}),
    );
    let trained = tmp.path().join("trained.safetensors");
    std::fs::write(&trained, model.to_bytes()).unwrap();
    let out = eval(&root, &trained, &["--json", "-q"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains(
        "warning: 1 of the 1 files are by speakers the model was trained or validated on (Spk1, says its metadata): these figures are not held-out ones"
    ), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["training_overlap"]["files"], 1);
    assert_eq!(json["training_overlap"]["speakers"][0], "Spk1");
    let out = eval(&root, &plain, &["--json", "-q"]);
    assert!(!stderr(&out).contains("warning"), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(json["training_overlap"].is_null());
}

#[test]
fn info_summarises_provenance_in_words_and_keeps_json_for_json() {
    let tmp = tempfile::tempdir().unwrap();
    let mut model = Model::seeded(32, 6, 9);
    let provenance = &mut model.metadata_mut().provenance;
    provenance.insert(
        "data".into(),
        serde_json::json!({"files": 12, "minutes": 3.5, "speakers": {"A": 5, "B": 7}, "roots": ["corpus"]}),
    );
    provenance.insert(
        "recipe".into(),
        serde_json::json!({"name": "default", "dropout": 0.5, "augment": {"phone": 0.2f32}}),
    );
    provenance.insert(
        "training".into(),
        serde_json::json!({"epochs": 22, "best_epoch": 14, "best_validation_accuracy_100hz": 0.7311, "stopped": "early_stopping"}),
    );
    model.metadata_mut().closed_lips_bias = 1.0;
    let path = tmp.path().join("m.safetensors");
    std::fs::write(&path, model.to_bytes()).unwrap();
    let out = mouthpiece(&["info", "-m", arg(&path)]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("data:         12 files, 3.5 min; 2 speakers: A (5), B (7); from corpus\n"),
        "{text}"
    );
    assert!(
        text.contains("recipe:       default: dropout 0.5; augmentation: phone 0.2\n"),
        "{text}"
    );
    assert!(text.contains("training:     22 epochs, the best epoch 14 (validation accuracy 73.1% at 100 Hz); stopped: early stopping\n"), "{text}");
    assert!(
        text.contains(
            "decision:     closed lips (M) 2.7-fold as likely as the network says (bias 1)\n"
        ),
        "{text}"
    );
    assert!(!text.contains('{'), "{text}");
    let out = mouthpiece(&["info", "-m", arg(&path), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["metadata"]["provenance"]["data"]["files"], 12);
    assert_eq!(json["metadata"]["closed_lips_bias"], 1.0);
}

#[test]
fn info_reads_a_phone_model_file_too() {
    let tmp = tempfile::tempdir().unwrap();
    let model = Model::seeded_with_outputs(ModelOutputs::Phones, 16, 0, 3);
    let path = tmp.path().join("phones.safetensors");
    std::fs::write(&path, model.to_bytes()).unwrap();
    let out = mouthpiece(&["info", "-m", arg(&path)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("kind:         phones: "), "{text}");
    let out = mouthpiece(&["info", "-m", arg(&path), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["kind"], "phones");
}

#[test]
fn devices_prints_no_library_noise() {
    let out = mouthpiece(&["devices"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!stderr(&out).contains("ALSA lib"), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    // The footer explains a mark only when a device carries it.
    assert_eq!(
        text.contains("* the default input"),
        text.lines().any(|l| l.starts_with("* ")),
        "{text}"
    );
    let all = mouthpiece(&["devices", "--all", "--json"]);
    let all: serde_json::Value = serde_json::from_slice(&all.stdout).unwrap();
    let mics = mouthpiece(&["devices", "--json"]);
    let mics: serde_json::Value = serde_json::from_slice(&mics.stdout).unwrap();
    let mics = mics.as_array().unwrap();
    assert!(mics.iter().all(|d| d["microphone"] == true));
    assert!(all.as_array().unwrap().len() >= mics.len());
}

/// On a machine without a microphone `live` says so at once and names the ways on.
#[test]
fn live_without_a_microphone_says_what_to_do() {
    let devices = mouthpiece(&["devices", "--json"]);
    let devices: serde_json::Value = serde_json::from_slice(&devices.stdout).unwrap();
    if !devices.as_array().unwrap().is_empty() {
        eprintln!("skipped: this machine has a microphone");
        return;
    }
    let (_tmp, model) = with_seeded_model();
    let out = mouthpiece(&["live", "-m", arg(&model), "-q"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let line = error_line(&out);
    assert!(
        line.starts_with("error: no input device was found ("),
        "{line}"
    );
    assert!(
        line.ends_with("); see `mouthpiece devices`, or play a file with --input FILE"),
        "{line}"
    );
    assert!(!stderr(&out).contains("ALSA lib"), "{}", stderr(&out));
    let out = mouthpiece(&["live", "-m", arg(&model), "--device", "nothing like it"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(error_line(&out).starts_with(
        "error: no input device matches \"nothing like it\"; the input devices are: "
    ));
}
