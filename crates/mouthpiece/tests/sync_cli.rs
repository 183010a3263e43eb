//! `mouthpiece sync` and `mouthpiece info` end to end, on the repository's fixtures, with a
//! seeded model the test writes itself (the binary may have no built-in model).

mod common;

use std::path::PathBuf;

use common::{
    arg, assert_fails_with, clip, fixtures, mouthpiece, stderr, sync_clip, with_seeded_model,
};
use mouthpiece_core::Fps;
use mouthpiece_io::cues::{read_cues, read_cues_file_with, CueFormat, ReadOptions};

fn fixture(name: &str) -> PathBuf {
    fixtures().join(name)
}

const GOOD: [&str; 5] = [
    "audio/clip-16k.wav",
    "audio/clip.flac",
    "audio/clip.mp3",
    "audio/clip-44k-stereo.wav",
    "audio/clip.ogg",
];

#[test]
fn every_good_input_gives_well_formed_output_in_every_format() {
    let (tmp, model) = with_seeded_model();
    for input in GOOD {
        for format in ["tsv", "json", "xml", "dat"] {
            let out_path = tmp.path().join(format!("out.{format}"));
            let out = mouthpiece(&[
                "sync",
                fixture(input).to_str().unwrap(),
                "-f",
                format,
                "--set",
                "rhubarb",
                "-m",
                model.to_str().unwrap(),
                "-o",
                out_path.to_str().unwrap(),
                "--force",
            ]);
            assert!(out.status.success(), "{input} {format}: {}", stderr(&out));
            let track = read_cues_file_with(&out_path, &ReadOptions::default())
                .unwrap_or_else(|e| panic!("{input} {format}: {e}"));
            // MP3 and resampled inputs may differ by an encoder frame; all are the 7.1 s clip.
            assert!(
                (track.duration - 7.1).abs() < 0.06,
                "{input}: {}",
                track.duration
            );
            assert_eq!(track.cues[0].start, 0.0);
            mouthpiece_io::cues::validate_shapes(&track, mouthpiece_core::VisemeSet::Rhubarb)
                .unwrap();
        }
    }
}

#[test]
fn one_input_writes_to_stdout() {
    let (_tmp, model) = with_seeded_model();
    let out = sync_clip(&model, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let first = text.lines().next().unwrap();
    assert!(first.starts_with("0.00\t"), "{first}");
    let shapes = mouthpiece_core::VisemeSet::Ch12.shapes();
    for line in text.lines() {
        let (time, shape) = line.split_once('\t').unwrap();
        time.parse::<f64>().unwrap();
        assert!(shapes.contains(&shape), "{shape}");
    }
    assert!(text.lines().last().unwrap().ends_with("\tNeutral"));
}

#[test]
fn bad_inputs_are_named_and_the_rest_still_written() {
    let (tmp, model) = with_seeded_model();
    let out_dir = tmp.path().join("cues");
    let inputs = [
        "audio/clip-16k.wav",
        "audio/truncated.wav",
        "audio/empty.wav",
        "audio/not-audio.wav",
        "audio/nan.wav",
        "librivox/austen-0880.flac",
    ];
    let mut args = vec!["sync".to_string()];
    args.extend(
        inputs
            .iter()
            .map(|i| fixture(i).to_string_lossy().into_owned()),
    );
    args.extend(
        [
            "-m",
            model.to_str().unwrap(),
            "-o",
            out_dir.to_str().unwrap(),
        ]
        .map(String::from),
    );
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = mouthpiece(&args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    for bad in ["truncated.wav", "empty.wav", "not-audio.wav", "nan.wav"] {
        assert!(err.contains(bad), "{bad} not reported: {err}");
    }
    assert!(err.contains("failed"), "no summary: {err}");
    assert!(out_dir.join("clip-16k.tsv").exists());
    assert!(out_dir.join("austen-0880.tsv").exists());
    assert!(!out_dir.join("nan.tsv").exists());
    assert!(!out_dir.join("truncated.tsv").exists());
    assert!(err.contains("4 failed"), "{err}");
}

#[test]
fn truncated_audio_is_synced_only_when_allowed() {
    let (_tmp, model) = with_seeded_model();
    let input = fixture("audio/truncated.wav");
    let m = model.to_str().unwrap();
    let out = mouthpiece(&["sync", input.to_str().unwrap(), "-m", m]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("truncated"), "{}", stderr(&out));
    let out = mouthpiece(&[
        "sync",
        input.to_str().unwrap(),
        "-m",
        m,
        "--allow-incomplete",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("0.00\t"));
}

#[test]
fn several_inputs_need_a_directory_and_distinct_stems() {
    let (tmp, model) = with_seeded_model();
    let (a, b) = (fixture("audio/clip.flac"), fixture("audio/clip.mp3"));
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    let m = model.to_str().unwrap();
    let out = mouthpiece(&["sync", a, b, "-m", m]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("-o DIR"), "{}", stderr(&out));
    let dir = tmp.path().join("out");
    let out = mouthpiece(&["sync", a, b, "-m", m, "-o", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let clip = dir.join("clip.tsv");
    assert!(
        stderr(&out).contains(&format!("would both write {}", clip.display())),
        "{}",
        stderr(&out)
    );
    assert!(!dir.exists(), "nothing is written when stems collide");
}

#[test]
fn existing_files_are_kept_without_force() {
    let (tmp, model) = with_seeded_model();
    let target = tmp.path().join("keep.tsv");
    std::fs::write(&target, "precious").unwrap();
    let out = sync_clip(&model, &["-o", arg(&target)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--force"));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious");
    let out = sync_clip(&model, &["-o", arg(&target), "--force"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_ne!(std::fs::read_to_string(&target).unwrap(), "precious");
}

#[test]
fn a_file_that_is_not_a_model_is_refused_by_name() {
    let out = sync_clip(&clip(), &[]);
    assert_fails_with(&out, 1, "clip-16k.wav is not a usable model file");
}

#[test]
fn info_reports_latency() {
    let (_tmp, model) = with_seeded_model();
    let out = mouthpiece(&["info", "-m", model.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["latency_ms"]["total"], 122.5);
    assert_eq!(json["metadata"]["shift"], 6);
}

#[test]
fn the_built_in_model_names_its_corpora_without_machine_paths() {
    let out = mouthpiece(&["info", "--json"]);
    if !out.status.success() {
        eprintln!("skipped: no model is built into this binary");
        return;
    }
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let provenance = &json["metadata"]["provenance"];
    for data in ["data", "validation_data"] {
        let roots = provenance[data]["roots"].as_array().unwrap();
        assert!(!roots.is_empty(), "{provenance}");
        for root in roots {
            let root = root.as_str().unwrap();
            assert!(
                !root.starts_with('/') && !root.contains(':'),
                "{data}: {root}"
            );
        }
    }
}

#[test]
fn dat_uses_the_fps_option() {
    let (tmp, model) = with_seeded_model();
    let input = fixture("audio/clip-16k.wav");
    let dat = tmp.path().join("x.dat");
    let m = model.to_str().unwrap();
    let args = [
        "sync",
        input.to_str().unwrap(),
        "-f",
        "dat",
        "--fps",
        "30",
        "-m",
        m,
        "-o",
    ];
    let out = mouthpiece(&[&args[..], &[dat.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    let read = ReadOptions {
        dat_fps: Fps::from(30),
        ..ReadOptions::default()
    };
    let track = read_cues_file_with(&dat, &read).unwrap();
    assert_eq!(CueFormat::from_path(&dat), Some(CueFormat::Dat));
    assert!(track.cues.len() > 1);
}

/// `--fps 29.97` (the same as `--fps 30000/1001`): every cue starts on the exact NTSC frame
/// grid, frame k at k · 1001/30000 s rounded to Rhubarb's centiseconds, and the DAT keys the
/// same shapes, read back at 29.97 fps onto the same times.
#[test]
fn ntsc_rates_are_written_on_their_exact_frame_grid() {
    let (_tmp, model) = with_seeded_model();
    let input = fixture("librivox/austen-0870.flac");
    let sync = |fps: &str, format: &str| {
        let out = mouthpiece(&[
            "sync",
            input.to_str().unwrap(),
            "--set",
            "rhubarb",
            "-f",
            format,
            "--fps",
            fps,
            "-m",
            model.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        String::from_utf8(out.stdout).unwrap()
    };
    let json = sync("29.97", "json");
    assert_eq!(json, sync("30000/1001", "json"));
    let track = read_cues(&json, CueFormat::Json, "json").unwrap();
    assert!(track.cues.len() > 10, "{json}");
    let ntsc = Fps::ntsc(30);
    let on_grid = |start: f64| {
        let frame = (start * ntsc.as_f64()).round() as u64;
        (ntsc.frame_start(frame) * 100.0).round() == (start * 100.0).round()
    };
    assert!(track.cues.iter().all(|c| on_grid(c.start)), "{json}");
    // Off the 30 fps grid somewhere: the rates part by a centisecond every 10 s.
    assert_ne!(json, sync("30", "json"));

    // DAT: frame 1 + ⌊t · 30000/1001⌋ of each cue's centisecond start t, exactly (a cue on the
    // frame of the one before it is dropped, as Rhubarb drops it), then the rest key at the end.
    let frame_of = |t: f64| 1 + ((t * 100.0).round() as u64 * 30_000) / 100_100;
    let mut expected = vec!["MohoSwitch1".to_string()];
    let mut last = 0;
    for cue in &track.cues {
        if frame_of(cue.start) != last {
            last = frame_of(cue.start);
            expected.push(format!("{last} {}", cue.shape));
        }
    }
    let end = frame_of(track.duration).max(last + 1);
    expected.push(format!("{end} X"));
    assert_eq!(sync("29.97", "dat"), expected.join("\n") + "\n");
}

/// `sync` recognises the phones with the built-in phone models when the build has them (the
/// cues of naming their files), `sync --live-model` runs the live model, whose cues are those
/// of `live --input FILE --fast`, and `-m` a lip-sync model file; `info` tells them apart.
#[test]
fn sync_recognises_phones_and_runs_the_live_model_on_request() {
    let phones_info = mouthpiece(&["info", "--phones", "--json"]);
    let members: Vec<serde_json::Value> =
        serde_json::from_slice(&phones_info.stdout).unwrap_or_default();
    if members.is_empty() {
        eprintln!("skipped: no phone model is built into this binary");
        return;
    }
    assert!(members.iter().all(|m| m["kind"] == "phones"), "{members:?}");
    let live_info: serde_json::Value =
        serde_json::from_slice(&mouthpiece(&["info", "--json"]).stdout).unwrap();
    assert_eq!(live_info["kind"], "live");
    let clip = fixture("librivox/austen-0870.flac");
    let models = fixtures().join("../models");
    let cues = |extra: &[&str]| {
        let out = mouthpiece(&[&["sync", arg(&clip)], extra].concat());
        assert!(out.status.success(), "{}", stderr(&out));
        String::from_utf8(out.stdout).unwrap()
    };
    let recognised = cues(&[]);
    let member_files: Vec<PathBuf> = (1..=members.len())
        .map(|k| match k {
            1 => models.join("phones.safetensors"),
            _ => models.join(format!("phones-{k}.safetensors")),
        })
        .collect();
    let named: Vec<&str> = member_files
        .iter()
        .flat_map(|f| ["--phone-model", arg(f)])
        .collect();
    assert_eq!(recognised, cues(&named));
    let live = cues(&["--live-model"]);
    assert_eq!(
        live,
        cues(&["-m", arg(&models.join("default.safetensors"))])
    );
    assert_ne!(recognised, live);
    let offline = cues(&["-m", arg(&models.join("offline.safetensors"))]);
    assert_ne!(offline, recognised);
    // Recognition's closed-lips bias is 1 unless given.
    assert_eq!(recognised, cues(&["--closed-lips", "1"]));
    let closures = |text: &str| text.lines().filter(|l| l.ends_with("\tM")).count();
    assert!(closures(&cues(&["--closed-lips", "4"])) > closures(&cues(&["--closed-lips", "0"])));

    let out = mouthpiece(&["live", "--input", arg(&clip), "--fast", "--json", "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let starts: Vec<(f64, String)> = live
        .lines()
        .map(|l| {
            let (t, shape) = l.split_once('\t').unwrap();
            (t.parse().unwrap(), shape.to_string())
        })
        .collect();
    let mut frames = 0;
    for line in String::from_utf8(out.stdout).unwrap().lines() {
        let event: serde_json::Value = serde_json::from_str(line).unwrap();
        if event["type"] != "viseme" {
            continue;
        }
        // The cue showing at the frame's start, in TSV's centiseconds.
        let t = (event["time"].as_f64().unwrap() * 100.0).round() / 100.0;
        let (_, shape) = starts.iter().rev().find(|(s, _)| *s <= t + 1e-9).unwrap();
        assert_eq!(shape, event["viseme"].as_str().unwrap(), "frame at {t} s");
        frames += 1;
    }
    assert!(frames > 100, "{frames} frames");
}

/// `eval --recognition` scores what `sync` writes by default, file for file, under a
/// listening condition too (the same engine on the degraded audio).
#[test]
fn eval_scores_recognition_as_sync_runs_it() {
    let phones_info = mouthpiece(&["info", "--phones", "--json"]);
    if !phones_info.status.success() {
        eprintln!("skipped: no phone model is built into this binary");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let corpus = fixture("librivox");
    let cues = tmp.path().join("cues");
    let out = mouthpiece(&["sync", arg(&corpus), "-o", arg(&cues), "-q"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let figures = |extra: &[&str]| {
        let base = [
            "eval",
            arg(&corpus),
            "--compare",
            arg(&cues),
            "--json",
            "-q",
        ];
        let out = mouthpiece(&[&base[..], extra].concat());
        assert!(out.status.success(), "{}", stderr(&out));
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let overall = |k: usize| report["systems"][k]["overall"]["acc_mouth_class"].clone();
        (overall(0), overall(1), report["model"].clone())
    };
    let (engine, cue_files, model) = figures(&["--recognition"]);
    assert!(engine.as_f64().unwrap() > 0.5, "{engine}");
    assert_eq!(engine, cue_files);
    assert_eq!(model, "phone recognition with the built-in phone models");
    let (noisy, _, _) = figures(&["--recognition", "--degrade", "white20"]);
    assert_ne!(noisy, engine);
    let (live, _, _) = figures(&[]);
    assert_ne!(live, engine);
}

#[test]
fn closed_lips_raises_the_share_of_closures_and_refuses_what_it_cannot_mean() {
    let (_tmp, model) = with_seeded_model();
    let closures = |bias: &str| {
        let out = sync_clip(&model, &["--closed-lips", bias]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = String::from_utf8(out.stdout).unwrap();
        let lines = text.lines().filter(|l| l.ends_with("\tM")).count();
        (lines, text)
    };
    let (plain, plain_text) = closures("0");
    let (raised, _) = closures("5");
    assert!(raised > plain, "{plain} -> {raised} closed-lip cues");
    // The seeded model carries no bias: 0 is what it does by itself.
    assert_eq!(
        String::from_utf8(sync_clip(&model, &[]).stdout).unwrap(),
        plain_text
    );
    for (bad, why) in [("9", "not within"), ("lots", "not a number")] {
        assert_fails_with(&sync_clip(&model, &["--closed-lips", bad]), 2, why);
    }
}
