//! `mouthpiece sync` on the bad-input corpus `fixtures/bad/` and on inputs too big for git
//! (three hours of audio, written at run time): every bad file is reported by name and the rest
//! of the batch is still written; damaged files sync only with `--allow-incomplete`; bad model
//! files are refused by name; memory does not grow with the length of the audio.
//!
//! What each file decodes to is specified by `mouthpiece-io`'s `bad_inputs` test; here the CLI
//! must agree with the library on every file.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use mouthpiece_core::{sync_samples, EngineConfig, Model, Viseme, VisemeSet};
use mouthpiece_io::audio::{load_audio, stream_audio, AudioInfo};
use mouthpiece_io::cues::{read_cues_file, write_cues, CueFormat, CueTrack, WriteOptions};

use common::{fixtures, mouthpiece, seeded_model, with_seeded_model};

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The corpus's audio files; in debug builds without the two-hour one, which takes minutes
/// there (release builds, as `tools/test.sh` runs them, take it in seconds).
fn bad_audio() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(fixtures().join("bad/audio"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !(cfg!(debug_assertions) && p.ends_with("silence-2h.flac")))
        .collect();
    files.sort();
    files
}

/// What the library makes of a file. Streamed, so the two-hour file costs no memory.
fn library_outcome(path: &Path) -> Result<AudioInfo, String> {
    stream_audio(path, |_| {}).map_err(|e| e.to_string())
}

/// One batch per extension (the corpus has `truncated.flac`, `truncated.mp3`, … and a batch
/// refuses colliding stems), each with a good clip in it: every bad file is reported with the
/// library's message, the good ones are written, and the summary counts both.
#[test]
fn batch_sync_reports_every_bad_file_by_name_and_writes_the_rest() {
    let (tmp, model) = with_seeded_model();
    let good = fixtures().join("librivox/austen-0880.flac");
    let files = bad_audio();
    for ext in ["wav", "flac", "mp3", "ogg"] {
        let mut inputs: Vec<PathBuf> = files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == ext))
            .cloned()
            .collect();
        inputs.push(good.clone());
        let out_dir = tmp.path().join(ext);
        let mut args: Vec<String> = vec!["sync".into()];
        args.extend(inputs.iter().map(|p| p.display().to_string()));
        args.extend(["-m".into(), model.display().to_string()]);
        args.extend(["-o".into(), out_dir.display().to_string()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = mouthpiece(&args);
        let err = text(&out.stderr);
        assert!(!err.contains("panicked"), "{err}");
        let mut failed = 0;
        for input in &inputs {
            let name = input.display().to_string();
            let stem = input.file_stem().unwrap().to_string_lossy();
            let written = out_dir.join(format!("{stem}.tsv"));
            match library_outcome(input) {
                Err(msg) => {
                    failed += 1;
                    // The library's message names the file; the line does not repeat it.
                    assert!(msg.starts_with(&format!("{name}: ")), "{msg}");
                    assert!(
                        err.lines().any(|l| l == format!("error: {msg}")),
                        "{name}: expected the error {msg:?} in:\n{err}"
                    );
                    assert!(!written.exists(), "{name}: output written");
                }
                Ok(AudioInfo {
                    warnings,
                    incomplete: true,
                    ..
                }) => {
                    failed += 1;
                    let line = err
                        .lines()
                        .find(|l| l.starts_with(&format!("error: {name}: ")))
                        .unwrap_or_else(|| panic!("{name} not reported:\n{err}"));
                    assert!(line.ends_with(
                        "; nothing was written: pass --allow-incomplete to lip-sync the part \
                         that decodes"
                    ));
                    // Each warning, without what the decoder would do with the partial audio.
                    for w in &warnings {
                        let what = w
                            .rsplit_once("; using ")
                            .map_or(w.as_str(), |(what, _)| what);
                        assert!(line.contains(what), "{name}: {what:?} not in {line}");
                        assert!(!line.contains("; using "), "{line}");
                    }
                    assert!(!written.exists(), "{name}: output written");
                }
                Ok(AudioInfo {
                    warnings,
                    duration_s,
                    silent,
                    ..
                }) => {
                    for w in &warnings {
                        assert!(
                            err.contains(&format!("warning: {w}\n")),
                            "{name}: warning {w:?} not printed:\n{err}"
                        );
                    }
                    let track = read_cues_file(&written)
                        .unwrap_or_else(|e| panic!("{name}: no valid output: {e}"));
                    let rounded = (duration_s * 100.0).round() / 100.0;
                    assert!((track.duration - rounded).abs() < 1e-9, "{name}");
                    mouthpiece_io::cues::validate_shapes(&track, VisemeSet::Ch12).unwrap();
                    // Silence is one rest cue, whatever the model makes of a noise floor.
                    // (A clip shorter than a centisecond rounds to no cue at all.)
                    if silent {
                        assert!(track.cues.len() <= 1, "{name}: {:?}", track.cues);
                        assert!(track.cues.iter().all(|c| c.shape == "Neutral"), "{name}");
                    }
                }
            }
        }
        assert!(
            failed > 0 && failed < inputs.len(),
            "{ext}: {failed} failed"
        );
        assert_eq!(out.status.code(), Some(1), "{ext}:\n{err}");
        let summary = format!(
            "{} files: {} ok, {failed} failed;",
            inputs.len(),
            inputs.len() - failed
        );
        assert!(err.contains(&summary), "{ext}: no {summary:?} in:\n{err}");
    }
    // Two hours of digital silence: one rest cue for the whole clip, and a warning (above).
    if !cfg!(debug_assertions) {
        let silence = std::fs::read_to_string(tmp.path().join("flac/silence-2h.tsv")).unwrap();
        assert_eq!(silence, "0.00\tNeutral\n7200.00\tNeutral\n");
    }
}

/// The damaged files that decode partly are lip-synced from what is there when asked.
#[test]
fn damaged_files_sync_with_allow_incomplete() {
    let (_tmp, model) = with_seeded_model();
    let damaged: Vec<PathBuf> = bad_audio()
        .into_iter()
        .filter(|f| library_outcome(f).is_ok_and(|a| a.incomplete))
        .collect();
    assert!(damaged.len() >= 8, "{damaged:?}");
    for input in damaged {
        let i = input.display().to_string();
        let out = mouthpiece(&["sync", &i, "-m", model.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(1), "{i}");
        let out = mouthpiece(&[
            "sync",
            &i,
            "-m",
            model.to_str().unwrap(),
            "--allow-incomplete",
        ]);
        assert!(out.status.success(), "{i}: {}", text(&out.stderr));
        assert!(text(&out.stdout).starts_with("0.00\t"), "{i}");
        assert!(
            text(&out.stderr).contains(&format!("warning: {i}: ")),
            "{i}"
        );
    }
}

/// Every model file of `fixtures/bad/models` and the reason it is refused.
const MODELS: &[(&str, Option<&str>)] = &[
    ("tiny-ok.safetensors", None),
    ("empty.safetensors", Some("not a safetensors file")),
    ("text.safetensors", Some("not a safetensors file")),
    ("truncated.safetensors", Some("not a safetensors file")),
    (
        "no-metadata.safetensors",
        Some("no Mouthpiece metadata (the safetensors header has no `mouthpiece` entry)"),
    ),
    ("bad-metadata-json.safetensors", Some("invalid metadata JSON")),
    (
        "version-99.safetensors",
        Some("unsupported model format \"mouthpiece-model\" version 99 (this build reads \"mouthpiece-model\" version 1)"),
    ),
    (
        "other-format.safetensors",
        Some("unsupported model format \"keras\" version 1"),
    ),
    (
        "wrong-shape.safetensors",
        Some("tensor `lstm.weight_hh` has shape [8, 3], expected [8, 2]"),
    ),
    (
        "hidden-mismatch.safetensors",
        Some("tensor `lstm.weight_ih` has shape [8, 28], expected [12, 28]"),
    ),
    ("missing-tensor.safetensors", Some("missing tensor `output.bias`")),
    (
        "f16-tensor.safetensors",
        Some("tensor `output.bias` has dtype F16, expected F32"),
    ),
    (
        "nan-weight.safetensors",
        Some("tensor `lstm.bias_ih` contains NaN or infinite values"),
    ),
    (
        "zero-std.safetensors",
        Some("normalisation std must be positive (dimension 5)"),
    ),
    (
        "rhubarb-visemes.safetensors",
        Some("inconsistent model: unknown output set \"rhubarb\""),
    ),
    (
        "layers-million.safetensors",
        Some("inconsistent model: layers 1000000 is not within 1 to 4"),
    ),
];

/// `sync --model BAD` and `info --model BAD` name the file and the problem, exit 1 and write
/// nothing; the control file, which differs from the others in one thing each, works.
#[test]
fn bad_model_files_are_refused_by_name() {
    let dir = fixtures().join("bad/models");
    let listed: std::collections::BTreeSet<String> =
        MODELS.iter().map(|(f, _)| f.to_string()).collect();
    let present: std::collections::BTreeSet<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        listed, present,
        "every model file needs an expected outcome"
    );
    let clip = fixtures().join("audio/clip-16k.wav");
    for (file, want) in MODELS {
        let model = dir.join(file);
        let m = model.to_str().unwrap();
        for args in [
            vec!["sync", clip.to_str().unwrap(), "-m", m],
            vec!["info", "-m", m],
        ] {
            let out = mouthpiece(&args);
            let err = text(&out.stderr);
            match want {
                None => assert!(out.status.success(), "{file} {args:?}: {err}"),
                Some(reason) => {
                    assert_eq!(out.status.code(), Some(1), "{file} {args:?}");
                    let expected = format!("error: {m} is not a usable model file: {reason}");
                    assert!(err.contains(&expected), "{file}: {err}");
                    assert!(out.stdout.is_empty(), "{file}: output written");
                }
            }
        }
    }
}

/// `sync` streams the audio into the engine; the cues are exactly those of the whole-buffer
/// path (decode everything, `sync_samples`), for native-rate, resampled and compressed input.
#[test]
fn streamed_sync_equals_whole_buffer_sync() {
    let tmp = tempfile::tempdir().unwrap();
    let model_path = seeded_model(tmp.path());
    let model = Model::seeded(32, 6, 9);
    for input in [
        "audio/clip-16k.wav",
        "audio/clip-44k-stereo.wav",
        "audio/clip.mp3",
        "audio/clip.ogg",
        "bad/audio/rate-4000hz.wav",
        "bad/audio/channels-6-24bit.flac",
    ] {
        let path = fixtures().join(input);
        let audio = load_audio(&path).unwrap();
        let events = sync_samples(&model, EngineConfig::default(), &audio.samples).unwrap();
        let mut starts: Vec<(f64, &str)> = Vec::new();
        for e in &events {
            let shape = VisemeSet::Ch12.shape(e.viseme);
            if starts.last().is_none_or(|&(_, prev)| prev != shape) {
                starts.push((e.time, shape));
            }
        }
        if starts.is_empty() {
            starts.push((0.0, VisemeSet::Ch12.shape(Viseme::REST)));
        }
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let track = CueTrack::from_starts(name, audio.duration_s, starts);
        let options = WriteOptions {
            rest_shape: VisemeSet::Ch12.shape(Viseme::REST),
            ..WriteOptions::default()
        };
        for format in [CueFormat::Tsv, CueFormat::Json] {
            let mut expected = Vec::new();
            write_cues(&track, format, &options, &mut expected).unwrap();
            let out = mouthpiece(&[
                "sync",
                path.to_str().unwrap(),
                "-m",
                model_path.to_str().unwrap(),
                "-f",
                format.extension(),
            ]);
            assert!(out.status.success(), "{input}: {}", text(&out.stderr));
            assert!(out.stdout == expected, "{input} {format}: outputs differ");
        }
    }
}

/// Writes a mono 16-bit WAV of `seconds` at `rate` made of a speech-like pattern (a tone with a
/// syllable-rate envelope and pauses), sample by sample: hours of it never sit in memory.
fn write_long_wav(path: &Path, rate: u32, seconds: u64) {
    // One 7-second period, repeated: syllables at 4 Hz for 5 s, then 2 s of pause.
    let period: Vec<i16> = (0..7 * rate)
        .map(|k| {
            let t = f64::from(k) / f64::from(rate);
            let env = if t < 5.0 {
                (2.0 * std::f64::consts::PI * 2.0 * t).sin().max(0.0).sqrt()
            } else {
                0.0
            };
            let x: f64 = [1.0, 2.0, 3.0, 5.0]
                .iter()
                .map(|h| (2.0 * std::f64::consts::PI * 140.0 * h * t).sin() / h)
                .sum();
            (0.25 * env * x * 32767.0 / 1.9) as i16
        })
        .collect();
    let frames = u64::from(rate) * seconds;
    let samples = period.iter().copied().cycle().take(frames as usize);
    mouthpiece_testkit::write_wav(path, rate, samples);
}

/// Runs `mouthpiece` and samples its peak resident memory (VmHWM, in KiB) from /proc while it
/// runs; the last reading before it exits is the peak (VmHWM only grows).
fn run_measuring_peak(args: &[&str], stderr: &Path) -> (std::process::ExitStatus, u64) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_mouthpiece"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(stderr).unwrap())
        .spawn()
        .unwrap();
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return (status, peak);
        }
        let hwm = std::fs::read_to_string(&status_file).ok().and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        });
        peak = peak.max(hwm.unwrap_or(0));
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Three hours of 22.05 kHz audio (resampled in the stream) lip-sync with the same peak memory
/// as one minute: decoding, resampling and the engine all run block by block, and only the cue
/// list grows (a few bytes per cue). Three hours as 16 kHz `f32` would be 691 MB.
///
/// About 10 s of one core in release builds; skipped in debug builds, where it takes minutes.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes in a debug build; run with --release"
)]
fn three_hours_sync_in_the_memory_of_one_minute() {
    if !Path::new("/proc/self/status").exists() {
        eprintln!("skipped: no /proc to read peak memory from");
        return;
    }
    let (tmp, model) = with_seeded_model();
    let m = model.to_str().unwrap();
    let mut peaks = Vec::new();
    for (label, seconds) in [("1min", 60), ("3h", 3 * 3600)] {
        let wav = tmp.path().join(format!("{label}.wav"));
        write_long_wav(&wav, 22_050, seconds);
        let cues = tmp.path().join(format!("{label}.tsv"));
        let log = tmp.path().join(format!("{label}.log"));
        let (status, peak_kib) = run_measuring_peak(
            &[
                "sync",
                wav.to_str().unwrap(),
                "-m",
                m,
                "-o",
                cues.to_str().unwrap(),
            ],
            &log,
        );
        let err = std::fs::read_to_string(&log).unwrap();
        assert!(status.success(), "{label}: {err}");
        let track = read_cues_file(&cues).unwrap();
        assert!(
            (track.duration - seconds as f64).abs() < 0.01,
            "{label}: {}",
            track.duration
        );
        assert!(
            track.cues.len() > seconds as usize / 7,
            "{label}: {}",
            track.cues.len()
        );
        eprintln!(
            "{label}: peak RSS {:.1} MiB, {} cues",
            peak_kib as f64 / 1024.0,
            track.cues.len()
        );
        peaks.push(peak_kib);
        std::fs::remove_file(&wav).unwrap();
    }
    let (minute, hours) = (peaks[0], peaks[1]);
    assert!(minute > 0, "no memory readings");
    // The 3-hour run may hold more cues (about 5 MB of them here) but never the audio.
    assert!(
        hours < minute + 16 * 1024,
        "peak RSS {hours} KiB for 3 h vs {minute} KiB for 1 min"
    );
}
