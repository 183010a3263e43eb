//! The `rhubarb` executable (and `mouthpiece rhubarb`): its output files against `mouthpiece
//! sync`'s for every option combination, and its stderr protocol against what Rhubarb Lip Sync
//! 1.14.0 printed (`../shared/reference/rhubarb/protocol/`; those tests skip without it).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{arg, clip, mouthpiece, stderr, with_seeded_model};
use mouthpiece_core::Fps;
use mouthpiece_io::cues::{read_cues, write_cues, CueFormat, CueTrack, WriteOptions};
use serde_json::Value;

fn rhubarb_in(dir: &Path, args: &[&str], model: Option<&Path>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rhubarb"));
    cmd.args(args).current_dir(dir);
    match model {
        Some(model) => cmd.env("MOUTHPIECE_MODEL", model),
        None => cmd.env_remove("MOUTHPIECE_MODEL"),
    };
    cmd.output().unwrap()
}

/// What most tests run `rhubarb` with: a scratch folder holding a seeded model, and the clip.
struct Setup {
    tmp: tempfile::TempDir,
    model: PathBuf,
    input: PathBuf,
}

impl Setup {
    fn new() -> Setup {
        let (tmp, model) = with_seeded_model();
        let input = clip();
        Setup { tmp, model, input }
    }

    /// The clip as a command-line argument.
    fn input_arg(&self) -> &str {
        arg(&self.input)
    }

    /// Runs `rhubarb ARGS…` in the scratch folder with the seeded model.
    fn rhubarb(&self, args: &[&str]) -> Output {
        rhubarb_in(self.tmp.path(), args, Some(&self.model))
    }
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).unwrap()
}

/// Rhubarb writes the input's absolute path as JSON/XML `soundFile`, `mouthpiece sync` its
/// file name: the one place the two files may differ.
fn with_file_name(rhubarb_output: &str, input: &Path) -> String {
    let absolute = std::path::absolute(input).unwrap();
    rhubarb_output.replace(
        absolute.to_str().unwrap(),
        input.file_name().unwrap().to_str().unwrap(),
    )
}

/// What Rhubarb draws without an extended shape (its `getBasicShape`).
fn restrict(shape: &str, extended: &str) -> String {
    let basic = match shape {
        "G" => "A",
        "H" => "C",
        "X" => "A",
        other => return other.into(),
    };
    if extended.contains(shape) {
        shape.into()
    } else {
        basic.into()
    }
}

const EXTENDED: [&str; 8] = ["GHX", "", "G", "H", "X", "GH", "GX", "HX"];

#[test]
fn with_all_extended_shapes_the_file_is_what_sync_writes() {
    let setup = Setup::new();
    let input_arg = setup.input_arg();
    // (rhubarb options, the same settings for sync)
    let mut cases: Vec<(Vec<&str>, Vec<&str>)> = ["tsv", "json", "xml"]
        .into_iter()
        .map(|f| (vec!["-f", f], vec!["-f", f]))
        .collect();
    for (rate, preston) in [
        ("24", false),
        ("25", false),
        ("30", true),
        ("60", false),
        ("24", true),
    ] {
        let mut r = vec!["-f", "dat", "--datFrameRate", rate];
        let mut s = vec!["-f", "dat", "--fps", rate];
        if preston {
            r.push("--datUsePrestonBlair");
            s.push("--dat-preston-blair");
        }
        cases.push((r, s));
    }
    for (rhubarb_args, sync_args) in cases {
        let out = setup.tmp.path().join("rhubarb.out");
        let mut args = rhubarb_args.clone();
        args.extend(["-q", "-o", out.to_str().unwrap(), input_arg]);
        let r = setup.rhubarb(&args);
        assert!(r.status.success(), "{args:?}: {}", stderr(&r));
        assert!(r.stdout.is_empty(), "{args:?} wrote to stdout with -o");
        let mut args = vec![
            "sync",
            input_arg,
            "--set",
            "rhubarb",
            "-m",
            arg(&setup.model),
        ];
        args.extend(&sync_args);
        let s = mouthpiece(&args);
        assert!(s.status.success(), "{args:?}: {}", stderr(&s));
        let ours = std::fs::read_to_string(&out).unwrap();
        assert_eq!(
            with_file_name(&ours, &setup.input),
            text(&s.stdout),
            "{rhubarb_args:?}"
        );
    }
}

#[test]
fn every_shape_subset_is_syncs_animation_in_rhubarbs_basic_shapes() {
    let setup = Setup::new();
    let input_arg = setup.input_arg();
    // The full animation, at each engine rate a DAT option asks for (15 fps DAT is made from
    // the 24 fps animation: the engine has no 15 fps).
    let full = |fps: &str| {
        let s = mouthpiece(&[
            "sync",
            input_arg,
            "--set",
            "rhubarb",
            "-f",
            "json",
            "--fps",
            fps,
            "-m",
            arg(&setup.model),
        ]);
        assert!(s.status.success(), "{}", stderr(&s));
        read_cues(&text(&s.stdout), CueFormat::Json, "sync").unwrap()
    };
    let (at12, at24, at30, at50) = (full("12"), full("24"), full("30"), full("50"));
    let at2997 = full("29.97");
    let whole = Fps::from;
    for extended in EXTENDED {
        for (format, dat_rate, preston, animation) in [
            (CueFormat::Tsv, whole(24), false, &at24),
            (CueFormat::Json, whole(24), false, &at24),
            (CueFormat::Xml, whole(24), false, &at24),
            (CueFormat::Dat, whole(24), false, &at24),
            (CueFormat::Dat, whole(30), true, &at30),
            (CueFormat::Dat, whole(50), false, &at50),
            (CueFormat::Dat, whole(12), true, &at12),
            (CueFormat::Dat, whole(15), false, &at24),
            (CueFormat::Dat, Fps::ntsc(30), false, &at2997),
        ] {
            let mut expected = CueTrack {
                sound_file: input_arg.into(),
                ..animation.clone()
            };
            for cue in &mut expected.cues {
                cue.shape = restrict(&cue.shape, extended);
            }
            let rest = restrict("X", extended);
            let options = WriteOptions {
                dat_fps: dat_rate,
                dat_preston_blair: preston,
                rest_shape: &rest,
            };
            let mut want = Vec::new();
            write_cues(&expected, format, &options, &mut want).unwrap();
            let rate = dat_rate.to_string();
            let mut args = vec!["-f", format.extension(), "--extendedShapes", extended];
            args.extend(["--datFrameRate", &rate, "--consoleLevel", "Error"]);
            if preston {
                args.push("--datUsePrestonBlair");
            }
            args.push(input_arg);
            let r = setup.rhubarb(&args);
            assert!(r.status.success(), "{args:?}: {}", stderr(&r));
            let want = text(&want).replace(
                &format!("\"{input_arg}\""),
                &format!(
                    "\"{}\"",
                    std::path::absolute(&setup.input).unwrap().display()
                ),
            );
            assert_eq!(text(&r.stdout), want, "{args:?}");
        }
    }
    // The seeded model's animation uses G and H, so the subsets really change the files.
    assert!(at24.cues.iter().any(|c| c.shape == "G" || c.shape == "H"));
}

/// `../shared/reference/rhubarb/protocol/`, or `None` (with a note) when `../shared` is absent.
fn protocol_dir() -> Option<PathBuf> {
    mouthpiece_testkit::shared("reference/rhubarb/protocol", "the protocol comparison")
}

/// One of Rhubarb's recorded cases.
struct Case {
    stdout: String,
    stderr: String,
    exit: i32,
}

fn case(dir: &Path, name: &str) -> Case {
    let read = |ext: &str| std::fs::read_to_string(dir.join(format!("{name}.{ext}"))).unwrap();
    Case {
        stdout: read("stdout"),
        stderr: read("stderr"),
        exit: read("exit").trim().parse().unwrap(),
    }
}

/// The arguments of a recorded command line (`rhubarb ARGS…`; none has quoted spaces).
fn recorded_args(dir: &Path, name: &str) -> Vec<String> {
    let cmd = std::fs::read_to_string(dir.join(format!("{name}.cmd"))).unwrap();
    cmd.split_whitespace().skip(1).map(String::from).collect()
}

/// Runs a recorded case's command line in a folder holding what Rhubarb's run had: clip.wav,
/// a 10-byte text file text.wav, and no missing.wav.
fn rerun(dir: &Path, name: &str) -> (Output, PathBuf, tempfile::TempDir) {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::copy(dir.join("clip.wav"), tmp.path().join("clip.wav")).unwrap();
    std::fs::write(tmp.path().join("text.wav"), "not audio\n").unwrap();
    let args = recorded_args(dir, name);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = rhubarb_in(tmp.path(), &args, None);
    let folder = tmp.path().to_path_buf();
    (out, folder, tmp)
}

fn json_lines(stderr: &str) -> Vec<Value> {
    stderr
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l:?}: {e}")))
        .collect()
}

/// Why a `--machineReadable` run failed: it must exit with 1 and end its JSON lines on stderr
/// with a `failure` event.
fn failure_reason(out: &Output) -> String {
    assert_eq!(out.status.code(), Some(1), "{}", stderr(out));
    let failure = json_lines(&stderr(out)).pop().unwrap();
    assert_eq!(failure["type"], "failure", "{failure}");
    failure["reason"].as_str().unwrap().to_string()
}

/// The keys of a JSON object, in order, nested objects' keys after their own.
fn key_order(value: &Value) -> Vec<String> {
    let mut keys = Vec::new();
    if let Value::Object(map) = value {
        for (k, v) in map {
            keys.push(k.clone());
            keys.extend(key_order(v).into_iter().map(|n| format!("{k}.{n}")));
        }
    }
    keys
}

/// Checks a machine-readable stderr against Rhubarb's: the same entry types in the same order
/// (any number of progress entries), each with Rhubarb's keys in Rhubarb's order and the same
/// start and success entries byte for byte. Progress counts and log texts legitimately differ
/// (Rhubarb's progress reflects its recognizer's stages).
fn assert_same_protocol(ours: &str, theirs: &str) {
    let (ours_lines, theirs_lines): (Vec<&str>, Vec<&str>) =
        (ours.lines().collect(), theirs.lines().collect());
    assert_eq!(ours_lines[0], theirs_lines[0], "start entry");
    let (ours_json, theirs_json) = (json_lines(ours), json_lines(theirs));
    let kinds = |lines: &[Value]| -> Vec<String> {
        let mut kinds: Vec<String> = lines
            .iter()
            .map(|l| l["type"].as_str().unwrap().to_string())
            .collect();
        kinds.dedup();
        kinds
    };
    assert_eq!(kinds(&ours_json), kinds(&theirs_json), "{ours}");
    for entry in &ours_json {
        let kind = entry["type"].as_str().unwrap();
        let model = theirs_json.iter().find(|t| t["type"] == kind).unwrap();
        assert_eq!(key_order(entry), key_order(model), "{entry}");
    }
    let progress: Vec<&Value> = ours_json
        .iter()
        .filter(|e| e["type"] == "progress")
        .collect();
    if !progress.is_empty() {
        assert!(
            progress.len() >= 5,
            "only {} progress entries",
            progress.len()
        );
        let values: Vec<f64> = progress
            .iter()
            .map(|p| p["value"].as_f64().unwrap())
            .collect();
        assert_eq!((values[0], *values.last().unwrap()), (0.0, 1.0));
        assert!(values.windows(2).all(|w| w[0] < w[1]), "{values:?}");
        for (line, value) in ours_lines.iter().zip(&ours_json) {
            if value["type"] == "progress" {
                let v = value["value"].as_f64().unwrap();
                let percent = (v * 100.0).round() as u32;
                assert_eq!(
                    *line,
                    format!(
                        "{{ \"type\": \"progress\", \"value\": {v:.2}, \"log\": {{ \"level\": \
                         \"Trace\", \"message\": \"Progress: {percent}%\" }} }}"
                    )
                );
            }
        }
    }
    let last = |lines: &[&str]| lines.last().unwrap().to_string();
    if theirs_json.last().unwrap()["type"] == "success" {
        assert_eq!(last(&ours_lines), last(&theirs_lines), "success entry");
    }
}

#[test]
fn the_blender_add_ons_call_speaks_rhubarbs_protocol() {
    let Some(dir) = protocol_dir() else { return };
    for name in ["success-json", "success-tsv-phonetic"] {
        let theirs = case(&dir, name);
        let (out, folder, _tmp) = rerun(&dir, name);
        assert_eq!(
            out.status.code(),
            Some(theirs.exit),
            "{name}: {}",
            stderr(&out)
        );
        assert_same_protocol(&stderr(&out), &theirs.stderr);
        let stdout = text(&out.stdout);
        let format = if name.ends_with("json") {
            CueFormat::Json
        } else {
            CueFormat::Tsv
        };
        let ours = read_cues(&stdout, format, name).unwrap();
        let rhubarbs = read_cues(&theirs.stdout, format, name).unwrap();
        // Same clip, same length; the mouths themselves are Mouthpiece's.
        assert_eq!(ours.duration, rhubarbs.duration, "{name}");
        if format == CueFormat::Json {
            let (ours, theirs): (Value, Value) = (
                serde_json::from_str(&stdout).unwrap(),
                serde_json::from_str(&theirs.stdout).unwrap(),
            );
            assert_eq!(key_order(&ours), key_order(&theirs));
            assert_eq!(
                ours["metadata"]["soundFile"],
                folder.join("clip.wav").to_str().unwrap(),
                "Rhubarb writes the absolute path"
            );
            assert_eq!(
                theirs["metadata"]["soundFile"], "/path/to/clip.wav",
                "the recording's folder, replaced"
            );
        }
    }
}

#[test]
fn failures_are_reported_as_rhubarb_reports_them() {
    let Some(dir) = protocol_dir() else { return };
    for (name, file) in [("missing-file", "missing.wav"), ("not-audio", "text.wav")] {
        let theirs = case(&dir, name);
        let (out, folder, _tmp) = rerun(&dir, name);
        assert_eq!(out.status.code(), Some(theirs.exit), "{name}");
        assert!(out.stdout.is_empty(), "{name}");
        let ours = stderr(&out);
        assert_same_protocol(&ours, &theirs.stderr);
        let failure = json_lines(&ours).pop().unwrap();
        let reason = failure["reason"].as_str().unwrap();
        // The first line is Rhubarb's; what follows is Mouthpiece's own explanation.
        let first = format!("Error processing file {file}.\n");
        assert!(reason.starts_with(&first), "{reason}");
        assert!(reason[first.len()..].contains(file), "{reason}");
        assert_eq!(
            failure["log"]["message"].as_str().unwrap(),
            format!("Application terminating with error: {reason}")
        );
        assert_eq!(failure["log"]["level"], "Fatal");
        assert!(!folder.join("missing.json").exists());
    }
}

#[test]
fn bad_command_lines_are_refused_as_rhubarb_refuses_them() {
    let Some(dir) = protocol_dir() else { return };
    // A bad value: Rhubarb's one line, byte for byte (plain text despite --machineReadable).
    let theirs = case(&dir, "bad-format");
    let (out, _, _tmp) = rerun(&dir, "bad-format");
    assert_eq!(out.status.code(), Some(theirs.exit));
    assert_eq!(stderr(&out), theirs.stderr);
    assert_eq!(text(&out.stdout), theirs.stdout);
    // An unknown option: the same layout and usage line; the sentence naming the problem is
    // clap's, not TCLAP's.
    let theirs = case(&dir, "bad-option");
    let (out, _, _tmp) = rerun(&dir, "bad-option");
    assert_eq!(out.status.code(), Some(theirs.exit));
    assert!(out.stdout.is_empty());
    let ours = stderr(&out);
    assert!(
        ours.starts_with("Invalid command-line arguments. "),
        "{ours}"
    );
    assert!(ours.contains("--nonsense"), "{ours}");
    let tail = |s: &str| s[s.find("\n\nShort usage:").unwrap()..].to_string();
    assert_eq!(tail(&ours), tail(&theirs.stderr));
}

#[test]
fn version_help_progress_and_quiet_look_like_rhubarbs() {
    let Some(dir) = protocol_dir() else { return };
    let (out, _, _tmp) = rerun(&dir, "version");
    let theirs = case(&dir, "version");
    assert_eq!(out.status.code(), Some(theirs.exit));
    let version = text(&out.stdout);
    // Rhubarb's line, so the integrations' version checks read 1.14.0, and who answers.
    let line = theirs.stdout.trim();
    assert!(
        version.starts_with(&format!("\n{line} (Mouthpiece ")),
        "{version}"
    );
    assert!(version.ends_with(")\n\n"));

    let (out, _, _tmp) = rerun(&dir, "help");
    let theirs = case(&dir, "help");
    assert_eq!(out.status.code(), Some(theirs.exit));
    let help = text(&out.stdout);
    let usage = |s: &str| {
        s.lines()
            .skip_while(|l| *l != "Short usage:")
            .nth(1)
            .unwrap()
            .to_string()
    };
    assert_eq!(usage(&help), usage(&theirs.stdout));
    assert!(help.contains("\nLong usage:\n"));
    for option in [
        "--recognizer",
        "--exportFormat",
        "--datFrameRate",
        "--datUsePrestonBlair",
        "--dialogFile",
        "--extendedShapes",
        "--threads",
        "--quiet",
        "--machineReadable",
        "--consoleLevel",
        "--logFile",
        "--logLevel",
        "--output",
        "--version",
        "--help",
    ] {
        assert!(
            theirs.stdout.contains(option) && help.contains(option),
            "{option}"
        );
    }

    let (out, _, _tmp) = rerun(&dir, "human-progress");
    let theirs = case(&dir, "human-progress");
    assert_eq!(out.status.code(), Some(theirs.exit));
    let ours = stderr(&out);
    let first = |s: &str| s.lines().next().unwrap().to_string();
    assert_eq!(first(&ours), first(&theirs.stderr));
    assert!(
        ours.contains("Progress: [") && ours.contains("100%"),
        "{ours}"
    );
    assert!(ours.ends_with("\nDone.\n") && theirs.stderr.ends_with("\nDone.\n"));
    read_cues(&text(&out.stdout), CueFormat::Tsv, "stdout").unwrap();

    let (out, _, _tmp) = rerun(&dir, "quiet");
    let theirs = case(&dir, "quiet");
    assert_eq!(out.status.code(), Some(theirs.exit));
    assert_eq!(stderr(&out), theirs.stderr);
    assert!(!out.stdout.is_empty());
}

#[test]
fn mouthpiece_rhubarb_is_the_rhubarb_executable() {
    let setup = Setup::new();
    for args in [
        vec!["--version"],
        vec!["--help"],
        vec!["-f", "yaml", setup.input_arg()],
        vec!["-f", "json", "--machineReadable", "-q", setup.input_arg()],
    ] {
        let direct = setup.rhubarb(&args);
        let sub = Command::new(env!("CARGO_BIN_EXE_mouthpiece"))
            .arg("rhubarb")
            .args(&args)
            .env("MOUTHPIECE_MODEL", &setup.model)
            .current_dir(setup.tmp.path())
            .output()
            .unwrap();
        assert_eq!(sub.status.code(), direct.status.code(), "{args:?}");
        assert_eq!(sub.stdout, direct.stdout, "{args:?}");
        assert_eq!(sub.stderr, direct.stderr, "{args:?}");
    }
}

#[test]
fn the_dialog_file_is_read_and_a_missing_phone_model_announced() {
    let setup = Setup::new();
    let input_arg = setup.input_arg();
    // A viseme model where the phone model should be: transcript mode cannot run, and says so.
    let run = |extra: &[&str]| {
        let mut args = vec!["-f", "json", "--machineReadable"];
        args.extend(extra);
        args.push(input_arg);
        Command::new(env!("CARGO_BIN_EXE_rhubarb"))
            .args(&args)
            .current_dir(setup.tmp.path())
            .env("MOUTHPIECE_MODEL", &setup.model)
            .env("MOUTHPIECE_PHONE_MODEL", &setup.model)
            .output()
            .unwrap()
    };
    let missing = run(&["-d", "no-such-script.txt"]);
    let reason = failure_reason(&missing);
    assert!(reason.contains("no-such-script.txt"), "{reason}");
    assert!(missing.stdout.is_empty());

    std::fs::write(setup.tmp.path().join("latin1.txt"), b"caf\xe9\n").unwrap();
    let reason = failure_reason(&run(&["-d", "latin1.txt"]));
    assert!(
        reason.contains("latin1.txt: the script is not UTF-8"),
        "{reason}"
    );

    std::fs::write(
        setup.tmp.path().join("script.txt"),
        "It was a dark and stormy night.\n",
    )
    .unwrap();
    let with_script = run(&["-d", "script.txt"]);
    assert!(with_script.status.success(), "{}", stderr(&with_script));
    let warning = json_lines(&stderr(&with_script))
        .into_iter()
        .find(|e| e["type"] == "log")
        .expect("a log entry about the dialog file");
    assert_eq!(warning["log"]["level"], "Warn");
    let message = warning["log"]["message"].as_str().unwrap();
    assert!(message.contains("dialog file is not used"), "{message}");
    assert!(message.contains("is not a phone model"), "{message}");
    assert_eq!(
        with_script.stdout,
        run(&[]).stdout,
        "without a phone model the mouths come from the audio"
    );
}

#[test]
fn failures_after_start_keep_the_machine_readable_channel() {
    let setup = Setup::new();
    let input_arg = setup.input_arg();
    let out_file = setup.tmp.path().join("cues.json");
    for (args, reason) in [
        (vec!["--threads", "0"], "Thread count must be 1 or higher."),
        (
            vec!["--extendedShapes", "GQ"],
            "Q is not a valid Shape value.",
        ),
    ] {
        let mut all = vec!["--machineReadable", "-o", out_file.to_str().unwrap()];
        all.extend(args);
        all.push(input_arg);
        let out = setup.rhubarb(&all);
        assert_eq!(out.status.code(), Some(1), "{all:?}");
        let text = stderr(&out);
        assert!(
            text.starts_with("{ \"type\": \"failure\"") || text.starts_with("[Fatal]"),
            "{text}"
        );
        assert!(text.contains(reason), "{text}");
        assert!(!out_file.exists(), "nothing is written on failure");
    }
    // A model that is not one fails inside the run, in the JSON channel, naming the file.
    let bad_model = setup.tmp.path().join("bad.safetensors");
    std::fs::write(&bad_model, "nonsense").unwrap();
    let out = rhubarb_in(
        setup.tmp.path(),
        &["--machineReadable", input_arg],
        Some(&bad_model),
    );
    let reason = failure_reason(&out);
    assert!(reason.contains("bad.safetensors"), "{reason}");
}

#[test]
fn the_log_file_gets_the_entries_of_its_level() {
    let setup = Setup::new();
    let log = setup.tmp.path().join("rhubarb.log");
    let out = setup.rhubarb(&[
        "-q",
        "--logFile",
        arg(&log),
        "--logLevel",
        "Info",
        setup.input_arg(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        format!(
            "[Info] Application startup. Input file: {}.",
            setup.input.display()
        )
    );
    assert_eq!(
        *lines.last().unwrap(),
        "[Info] Application terminating normally."
    );
    assert!(lines
        .iter()
        .any(|l| l.starts_with("[Info] Recognizer pocketSphinx")));
    assert!(
        !text.contains("[Trace]") && !text.contains("[Debug]"),
        "{text}"
    );
}

#[test]
fn the_dialog_file_gives_syncs_transcript_cues_with_rising_progress() {
    let tmp = tempfile::tempdir().unwrap();
    // austen-0870 given a word its reader does not say has a stretch that falls back (the
    // audio-only model runs around it), austen-0880 fits its script everywhere (it does not
    // run at all).
    for (id, script) in [
        ("austen-0870", "dialog/austen-0870-ad-lib.txt"),
        ("austen-0880", "librivox/austen-0880.txt"),
    ] {
        let input = common::fixtures().join(format!("librivox/{id}.flac"));
        let script = common::fixtures().join(script);
        let args = [
            "-f",
            "tsv",
            "--machineReadable",
            "-d",
            arg(&script),
            arg(&input),
        ];
        let r = Command::new(env!("CARGO_BIN_EXE_rhubarb"))
            .args(args)
            .current_dir(tmp.path())
            .env_remove("MOUTHPIECE_MODEL")
            .env_remove("MOUTHPIECE_PHONE_MODEL")
            .output()
            .unwrap();
        assert!(r.status.success(), "{id}: {}", stderr(&r));
        let entries = json_lines(&stderr(&r));
        if entries.iter().any(|e| {
            e["log"]["message"]
                .as_str()
                .is_some_and(|m| m.contains("no phone model is built into"))
        }) {
            eprintln!("skipped: this binary has no built-in phone model");
            return;
        }
        let progress: Vec<f64> = entries
            .iter()
            .filter(|e| e["type"] == "progress")
            .map(|e| e["value"].as_f64().unwrap())
            .collect();
        assert!(progress.len() >= 5, "{id}: {progress:?}");
        assert!(
            progress.windows(2).all(|p| p[0] < p[1]),
            "{id}: {progress:?}"
        );
        assert_eq!(progress.last(), Some(&1.0), "{id}");
        let s = mouthpiece(&[
            "sync",
            arg(&input),
            "--dialog",
            arg(&script),
            "--set",
            "rhubarb",
        ]);
        assert!(s.status.success(), "{id}: {}", stderr(&s));
        assert_eq!(text(&r.stdout), text(&s.stdout), "{id}");
    }
}
