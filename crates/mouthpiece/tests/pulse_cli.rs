//! `mouthpiece live` on a real sound server: a private PulseAudio daemon started by
//! `tools/pulse-harness.sh` (a null sink whose monitor is the default source; ALSA's `default`,
//! which cpal opens, routed to it by libasound2-plugins). A file is played into the sink with
//! `paplay` and `live --json` captures it, as from a desktop's sound server.
//!
//! Without PulseAudio (not installed: `tools/deps.sh` installs it) the tests skip with a note,
//! except under CI (`MOUTHPIECE_CI` set, as `.ci/run` does), where they fail.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, Stdio};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use common::{arg, clip};
use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_core::Viseme;
use mouthpiece_eval::compare::load_prediction;
use mouthpiece_eval::score::{score_tracks, Counts, Prediction};
use mouthpiece_io::corpus::{reference_track, CorpusItem, LabelKind};
use serde_json::Value;

const FPS: usize = 24;

/// Delays tried per frame to find where in a frame a capture started (0.87 ms apart). At 16
/// (2.6 ms apart) the delay left over, up to 1.3 ms, moved the comparison by more than a point
/// in some runs (a capture 41 samples into a frame: 78.7% through the server against 79.9%).
const PHASES: usize = 48;

/// The sink rate of the accuracy test.
const PHASE_TEST_RATE: u32 = 16_000;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Held by the one [`Pulse`] server that exists at a time. A capture is real time: beside
/// another test's capture and decoding (two test threads on a 2-core machine) the accuracy
/// test's capture scored 1.6 and 1.7 points under sync of the same audio and failed; one at a
/// time it passed (80.4% against 76.2%, 2026-12-24).
static ONE_SERVER_AT_A_TIME: Mutex<()> = Mutex::new(());

/// A private PulseAudio server, stopped (and its folder removed) when dropped.
struct Pulse {
    dir: tempfile::TempDir,
    env: Vec<(String, String)>,
    _alone: MutexGuard<'static, ()>,
}

impl Pulse {
    /// A server whose sink (the "device") runs at `rate` Hz with `channels` channels; `None`
    /// (with a note) where PulseAudio is not installed, outside CI.
    fn start(rate: u32, channels: u32) -> Option<Pulse> {
        let installed = ["pulseaudio", "paplay", "pactl"].iter().all(|tool| {
            Command::new(tool)
                .arg("--version")
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success())
        });
        if !installed {
            let note = "PulseAudio (pulseaudio, pulseaudio-utils) is not installed; \
                        tools/deps.sh installs it";
            assert!(std::env::var_os("MOUTHPIECE_CI").is_none(), "{note}");
            eprintln!("skipping: {note}");
            return None;
        }
        // A test that failed while holding it poisoned it; the server it guarded is gone.
        let alone = ONE_SERVER_AT_A_TIME
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let dir = tempfile::tempdir().unwrap();
        let server = dir.path().join("server");
        let (r, c) = (rate.to_string(), channels.to_string());
        harness(&["start", arg(&server), &r, &c]);
        let env = String::from_utf8(harness(&["env", arg(&server)])).unwrap();
        let env = env
            .lines()
            .filter_map(|l| l.strip_prefix("export ")?.split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        Some(Pulse {
            dir,
            env,
            _alone: alone,
        })
    }

    fn server(&self) -> PathBuf {
        self.dir.path().join("server")
    }

    /// `paplay FILE` into the sink, to the end.
    fn play(&self, file: &Path) {
        harness(&["play", arg(&self.server()), arg(file)]);
    }

    /// Plays `file` on a thread of its own.
    fn play_in_background(&self, file: &Path) -> JoinHandle<()> {
        let (server, file) = (self.server(), file.to_path_buf());
        std::thread::spawn(move || drop(harness(&["play", arg(&server), arg(&file)])))
    }

    /// Removes the sink and its monitor, as if the device were unplugged.
    fn unload_source(&self) {
        harness(&["unload-source", arg(&self.server())]);
    }

    /// Puts them back.
    fn load_source(&self) {
        harness(&["load-source", arg(&self.server())]);
    }

    /// `mouthpiece live --json ARGS…` on the server's default source.
    fn live(&self, args: &[&str]) -> Live {
        let mut child = Command::new(env!("CARGO_BIN_EXE_mouthpiece"))
            .args(["live", "--json"])
            .args(args)
            .envs(self.env.iter().map(|(k, v)| (k, v)))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let stderr = child.stderr.take().unwrap();
        let err_text = Arc::new(Mutex::new(String::new()));
        let err_reader = {
            let text = err_text.clone();
            std::thread::spawn(move || {
                for chunk in BufReader::new(stderr).split(b'\n') {
                    let chunk = String::from_utf8_lossy(&chunk.unwrap_or_default()).into_owned();
                    text.lock().unwrap().push_str(&(chunk + "\n"));
                }
            })
        };
        Live {
            child,
            lines: Arc::new(Mutex::new(vec![])),
            stdout_reader: None,
            err_text,
            err_reader: Some(err_reader),
        }
    }
}

impl Drop for Pulse {
    fn drop(&mut self) {
        harness(&["stop", arg(&self.server())]);
    }
}

fn harness(args: &[&str]) -> Vec<u8> {
    mouthpiece_testkit::run_ok(Command::new(repo().join("tools/pulse-harness.sh")).args(args))
        .stdout
}

/// A running `live --json`.
struct Live {
    child: Child,
    lines: Arc<Mutex<Vec<Value>>>,
    stdout_reader: Option<JoinHandle<()>>,
    err_text: Arc<Mutex<String>>,
    err_reader: Option<JoinHandle<()>>,
}

impl Live {
    /// Reads the JSON lines as they come.
    fn read_stdout(mut self) -> Live {
        let stdout = self.child.stdout.take().unwrap();
        let lines = self.lines.clone();
        self.stdout_reader = Some(std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let line = line.unwrap();
                lines
                    .lock()
                    .unwrap()
                    .push(serde_json::from_str(&line).unwrap());
            }
        }));
        self
    }

    /// Takes its stdout to hold without reading.
    fn take_stdout(&mut self) -> ChildStdout {
        self.child.stdout.take().unwrap()
    }

    fn visemes(&self) -> usize {
        let lines = self.lines.lock().unwrap();
        lines.iter().filter(|l| l["type"] == "viseme").count()
    }

    fn stderr(&self) -> String {
        self.err_text.lock().unwrap().clone()
    }

    /// Waits until `ready` holds, for at most `limit`.
    fn wait_until(&self, limit: Duration, ready: impl Fn(&Live) -> bool) -> bool {
        let until = Instant::now() + limit;
        while Instant::now() < until {
            if ready(self) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        ready(self)
    }

    /// Ctrl-C, then the JSON lines and stderr; panics if it does not end within `limit`.
    fn stop(mut self, limit: Duration) -> (Vec<Value>, String) {
        let pid = self.child.id().to_string();
        assert!(Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success());
        let until = Instant::now() + limit;
        while self.child.try_wait().unwrap().is_none() {
            if Instant::now() > until {
                let _ = self.child.kill();
                panic!(
                    "live did not end within {limit:?} of Ctrl-C:\n{}",
                    self.stderr()
                );
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let status = self.child.wait().unwrap();
        if let Some(r) = self.stdout_reader.take() {
            r.join().unwrap();
        }
        if let Some(r) = self.err_reader.take() {
            r.join().unwrap();
        }
        let err = self.stderr();
        assert!(status.success(), "live failed ({status}):\n{err}");
        assert!(!err.contains("panicked"), "{err}");
        let lines = std::mem::take(&mut *self.lines.lock().unwrap());
        (lines, err)
    }
}

/// The viseme of every frame of a `--json` stream.
fn frames(lines: &[Value]) -> Vec<Viseme> {
    lines
        .iter()
        .filter(|l| l["type"] == "viseme")
        .map(|l| Viseme::ALL[l["index"].as_u64().unwrap() as usize])
        .collect()
}

/// The visemes `live --input FILE --fast --json` (exactly what `sync --live-model` computes)
/// gives for `file`.
fn live_from_file(file: &Path) -> Vec<Viseme> {
    let out = common::mouthpiece(&["live", "--input", arg(file), "--fast", "--json", "--quiet"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let lines: Vec<Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    frames(&lines)
}

/// The share of `wanted`'s frames that `captured` shows, at the best whole-frame offset of
/// `wanted` within `captured`.
fn best_agreement(captured: &[Viseme], wanted: &[Viseme]) -> (f64, usize) {
    let offsets = captured.len().saturating_sub(wanted.len());
    (0..=offsets)
        .map(|o| {
            let same = wanted
                .iter()
                .zip(&captured[o..])
                .filter(|(a, b)| a == b)
                .count();
            (same as f64 / wanted.len() as f64, o)
        })
        .fold((0.0, 0), |best, x| if x.0 > best.0 { x } else { best })
}

/// Device rates and channel counts: whatever the sink runs at, and whether `live` opens the
/// source at 16 kHz (the server converts) or at the device's own rate (`--native-rate`, the
/// engine resamples and downmixes), the frames are those of the file itself.
#[test]
fn any_device_rate_and_channel_count_gives_the_files_frames() {
    let wanted = live_from_file(&clip());
    for (rate, channels) in [(16_000, 1), (44_100, 2), (48_000, 1), (48_000, 2)] {
        let Some(pulse) = Pulse::start(rate, channels) else {
            return;
        };
        for args in [&["--quiet"][..], &["--quiet", "--native-rate"][..]] {
            let live = pulse.live(args).read_stdout();
            assert!(
                live.wait_until(Duration::from_secs(10), |l| l.stderr().contains("input: ")),
                "{}",
                live.stderr()
            );
            pulse.play(&clip());
            std::thread::sleep(Duration::from_millis(500));
            let (lines, err) = live.stop(Duration::from_secs(10));
            let (agreement, _) = best_agreement(&frames(&lines), &wanted);
            eprintln!("sink {rate} Hz × {channels}, live {args:?}: {agreement:.3} of the frames");
            assert!(
                // Where in a frame the capture started moves many frames by itself (it costs
                // the accuracy test's recordings up to 7 points, docs/live.md); audio at a wrong
                // rate or with gaps shares far fewer.
                agreement >= 0.65,
                "sink {rate} Hz × {channels}, live {args:?}: only {agreement:.3} of the file's \
                 frames\n{err}"
            );
        }
    }
}

/// The source vanishes mid-stream: the notes and the JSON say so, `live` keeps retrying, and
/// when the source is back capture resumes in the same session, frames counting on.
#[test]
fn a_vanished_source_is_reported_and_capture_resumes_when_it_is_back() {
    let Some(pulse) = Pulse::start(48_000, 2) else {
        return;
    };
    let live = pulse.live(&["--quiet"]).read_stdout();
    assert!(live.wait_until(Duration::from_secs(10), |l| l.visemes() > 24));
    pulse.unload_source();
    let lost = |l: &Live| {
        let lines = l.lines.lock().unwrap();
        lines
            .iter()
            .any(|m| m["type"] == "input" && m["ok"] == false)
    };
    assert!(
        live.wait_until(Duration::from_secs(10), lost),
        "{}",
        live.stderr()
    );
    let before = live.visemes();
    // Retries every 2 s fail while the source is gone: wait for at least one of them.
    std::thread::sleep(Duration::from_secs(3));
    pulse.load_source();
    let player = pulse.play_in_background(&clip());
    let resumed = |l: &Live| {
        let back = {
            let lines = l.lines.lock().unwrap();
            lines
                .iter()
                .any(|m| m["type"] == "input" && m["ok"] == true)
        };
        back && l.visemes() > before + 48
    };
    let back = live.wait_until(Duration::from_secs(15), resumed);
    player.join().unwrap();
    let (lines, err) = live.stop(Duration::from_secs(10));
    assert!(back, "capture did not resume:\n{err}");
    assert!(err.contains("retrying every 2 s"), "{err}");
    let numbers: Vec<u64> = lines
        .iter()
        .filter(|l| l["type"] == "viseme")
        .map(|l| l["frame"].as_u64().unwrap())
        .collect();
    assert!(
        numbers.windows(2).all(|w| w[1] == w[0] + 1),
        "frames do not count on across the reconnection"
    );
    let problem = lines
        .iter()
        .find(|m| m["type"] == "input" && m["ok"] == false)
        .unwrap();
    assert!(
        problem["problem"].as_str().unwrap().contains("retrying"),
        "{problem}"
    );
}

/// A `--json` reader that stops reading never holds up capture: the session keeps taking in
/// audio in real time (no overruns), and ends promptly on Ctrl-C although its last lines cannot
/// be written.
#[test]
fn a_stalled_json_reader_never_blocks_capture() {
    let Some(pulse) = Pulse::start(48_000, 2) else {
        return;
    };
    // The status line and summary on: the summary says how much audio was taken in.
    let mut live = pulse.live(&[]);
    let stdout = live.take_stdout();
    let started = Instant::now();
    // A pipe holds 64 KiB: about 8 s of events. Play past that, never reading.
    for _ in 0..3 {
        pulse.play(&clip());
    }
    let wall = started.elapsed().as_secs_f64();
    let (_, err) = live.stop(Duration::from_secs(15));
    drop(stdout);
    let summary = err
        .lines()
        .find(|l| l.starts_with("events:"))
        .unwrap_or_else(|| panic!("no summary:\n{err}"));
    // "events:      N frames for X s of audio in Y s (…)"
    let words: Vec<&str> = summary.split_whitespace().collect();
    let audio: f64 = words[4].parse().unwrap();
    assert!(
        audio > wall - 4.0,
        "only {audio} s of audio taken in over {wall:.1} s: capture was held up\n{err}"
    );
    assert!(
        err.contains("input:       0 frames dropped (overruns)"),
        "{err}"
    );
    assert!(err.contains("--json: its reader stopped reading"), "{err}");
}

/// Dev recordings (TF2, SM2 eval sentences) captured through the server score within a point
/// of mouth-class accuracy of `mouthpiece sync` on the same audio, against their references, at
/// the best whole-frame offset.
///
/// "The same audio": a capture starts at an arbitrary time, so the recordings reach the engine
/// delayed by some fraction of a frame relative to the references' frame grid, and a whole-frame
/// offset cannot take that back. That delay alone costs several points (a 7 ms shift about 4,
/// since every viseme change then lands a frame late that often), the server or not. So the
/// capture is compared with sync of the recordings delayed by the same fraction of a frame (the
/// one, of [`PHASES`], whose frames the capture matches best), and sync of the files as they
/// are is printed beside it. The sink runs at 16 kHz: the rates test covers the conversions.
#[test]
fn dev_recordings_through_the_server_score_within_a_point_of_sync() {
    let corpus = repo().join("../shared/corpora/vcc2016/eval");
    if !corpus.is_dir() {
        eprintln!("skipping: {} is absent", corpus.display());
        return;
    }
    let Some(pulse) = Pulse::start(PHASE_TEST_RATE, 1) else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let (items, references) = dev_recordings(&corpus);
    let files_sync = items
        .iter()
        .zip(&references)
        .fold(Counts::default(), |mut c, (it, r)| {
            let cues = tmp
                .path()
                .join(format!("{}-{}.tsv", it.speaker, it.sentence));
            let out =
                common::mouthpiece(&["sync", "--live-model", arg(&it.audio), "-o", arg(&cues)]);
            assert!(out.status.success(), "{}", common::stderr(&out));
            c.add(&score_tracks(
                r,
                &load_prediction(&cues, FPS as u32, r.len()).unwrap(),
            ));
            c
        });
    let (concatenation, starts) = concatenate(&items, &tmp.path().join("dev.wav"), 0);
    let score = |track: &[Viseme]| best_offset_score(track, &references, &starts);

    let live = pulse.live(&["--quiet"]).read_stdout();
    assert!(live.wait_until(Duration::from_secs(10), |l| l.visemes() > 0));
    pulse.play(&concatenation);
    std::thread::sleep(Duration::from_millis(500));
    let (lines, err) = live.stop(Duration::from_secs(10));
    let captured = frames(&lines);
    let live_acc = score(&captured);

    // Sync of the recordings delayed by k/PHASES of a frame; the one the capture matches.
    let (_, delay, same_delay_acc) = (0..PHASES)
        .map(|k| {
            let delayed = tmp.path().join(format!("dev-{k}.wav"));
            let delay = k * 16_000 / (PHASES * FPS);
            concatenate(&items, &delayed, delay);
            let track = live_from_file(&delayed);
            (best_agreement(&captured, &track).0, delay, score(&track))
        })
        .fold((0.0, 0, 0.0), |best, x| if x.0 > best.0 { x } else { best });
    eprintln!(
        "mouth-class accuracy over {} frames: through PulseAudio {:.1}%; sync of the recordings \
         delayed as captured ({delay} samples into a frame) {:.1}%; sync of the files {:.1}%",
        files_sync.frames,
        100.0 * live_acc,
        100.0 * same_delay_acc,
        100.0 * files_sync.acc_mouth_class().unwrap(),
    );
    assert!(
        live_acc >= same_delay_acc - 0.01,
        "through PulseAudio {live_acc:.4}, sync of the same audio {same_delay_acc:.4}\n{err}"
    );
}

/// What a delay of the audio within a frame costs, without a sound server: the accuracy test's
/// concatenation through `live --input --fast` (= `sync --live-model`) delayed by 0 to 333 samples (a
/// half frame), scored on the references' frame grid. Run by hand (the figures in
/// docs/live.md): `cargo test --release -p mouthpiece --test pulse_cli -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement for docs/live.md; about a minute"]
fn a_start_delay_within_a_frame_costs_accuracy() {
    let corpus = repo().join("../shared/corpora/vcc2016/eval");
    if !corpus.is_dir() {
        eprintln!("skipping: {} is absent", corpus.display());
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (items, references) = dev_recordings(&corpus);
    let accuracy = |delay: usize| {
        let path = tmp.path().join(format!("dev-{delay}.wav"));
        let (_, starts) = concatenate(&items, &path, delay);
        best_offset_score(&live_from_file(&path), &references, &starts)
    };
    let figures: Vec<(usize, f64)> = [0, 1, 40, 80, 111, 222, 333]
        .into_iter()
        .map(|d| (d, accuracy(d)))
        .collect();
    for (d, acc) in &figures {
        eprintln!(
            "delayed by {d:3} samples: {:.1}% mouth-class accuracy",
            100.0 * acc
        );
    }
    assert!(figures.last().unwrap().1 < figures[0].1, "{figures:?}");
}

/// The accuracy test's recordings, three TF2 and three SM2 eval sentences, and their 24 fps
/// reference tracks.
fn dev_recordings(corpus: &Path) -> (Vec<CorpusItem>, Vec<Vec<Viseme>>) {
    let items: Vec<CorpusItem> = ["TF2", "SM2"]
        .iter()
        .flat_map(|spk| ["200001", "200004", "200007"].map(|id| (spk.to_string(), id)))
        .map(|(speaker, id)| CorpusItem {
            audio: corpus.join(&speaker).join(format!("{id}.flac")),
            labels: corpus.join(&speaker).join(format!("{id}.TextGrid")),
            label_kind: LabelKind::TextGrid,
            rel: PathBuf::from(&speaker).join(id),
            speaker,
            gender: None,
            sentence: id.to_string(),
        })
        .collect();
    let references = items
        .iter()
        .map(|it| {
            reference_track(it, FPS as u32, AnimatorStyle::Default)
                .unwrap()
                .frames
        })
        .collect();
    (items, references)
}

/// Mouth-class accuracy of a track of the concatenation (recording k from frame `starts[k]`)
/// against the recordings' references, at its best whole-frame offset.
fn best_offset_score(track: &[Viseme], references: &[Vec<Viseme>], starts: &[usize]) -> f64 {
    let total = *starts.last().unwrap();
    (0..=track.len().saturating_sub(total))
        .map(|offset| {
            let mut c = Counts::default();
            for (r, start) in references.iter().zip(starts) {
                let from = (offset + start).min(track.len());
                c.add(&score_tracks(
                    r,
                    &Prediction::Visemes(track[from..].to_vec()),
                ));
            }
            c
        })
        .max_by_key(|c| c.correct_class)
        .and_then(|c| c.acc_mouth_class())
        .unwrap()
}

/// Writes the recordings one after another into one 16 kHz WAV file, each starting on a frame
/// boundary (a multiple of 3 frames, 125 ms) after half a second of silence, all of it delayed
/// by `delay` samples more; returns the file and each recording's first frame, then the total
/// frame count (without the delay).
fn concatenate(items: &[CorpusItem], path: &Path, delay: usize) -> (PathBuf, Vec<usize>) {
    const BLOCK: usize = 2000; // 3 frames at 24 fps, in samples at 16 kHz
    let mut samples = vec![0.0f32; 8000];
    let mut starts = vec![];
    for it in items {
        samples.resize(samples.len().div_ceil(BLOCK) * BLOCK, 0.0);
        starts.push(samples.len() / BLOCK * 3);
        let audio = mouthpiece_io::load_audio(&it.audio).unwrap();
        samples.extend_from_slice(&audio.samples);
        samples.extend(std::iter::repeat_n(0.0, 8000));
    }
    samples.resize(samples.len().div_ceil(BLOCK) * BLOCK, 0.0);
    starts.push(samples.len() / BLOCK * 3);
    let delayed = std::iter::repeat_n(0.0, delay).chain(samples);
    mouthpiece_testkit::write_wav(path, 16_000, delayed.map(mouthpiece_testkit::pcm16));
    (path.to_path_buf(), starts)
}
