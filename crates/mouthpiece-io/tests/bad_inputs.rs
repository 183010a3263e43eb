//! The bad-input corpus `fixtures/bad/` (written by `tools/make_bad_inputs.sh`): every file
//! with the outcome it must have, a result (with the warnings it must carry) or an error whose
//! message names the file and the problem. The tables are the specification; the same outcomes
//! are listed in `docs/reliability.md` ("Bad input").
//!
//! Every file of `fixtures/bad/audio` and `fixtures/bad/labels` must be in a table, so a file
//! added to the corpus without an expected outcome fails the test.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_io::audio::{decode_audio, decode_reader, load_audio, stream_audio};
use mouthpiece_io::corpus::{reference_track, CorpusItem, LabelKind};

fn bad(dir: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/bad")
        .join(dir)
}

/// What decoding a file must give.
#[derive(Debug)]
enum Want {
    /// Audio of this many seconds at 16 kHz with this many source channels; `warnings` are
    /// substrings that the warnings must contain, one per warning, in order (so an unexpected
    /// extra warning fails too); `incomplete` as [`mouthpiece_io::Audio::incomplete`].
    Audio {
        seconds: f64,
        channels: usize,
        warnings: &'static [&'static str],
        incomplete: bool,
    },
    /// An error whose message contains this (after `<path>: `, which every message starts with).
    Error(&'static str),
}

const fn ok(seconds: f64, warnings: &'static [&'static str]) -> Want {
    Want::Audio {
        seconds,
        channels: 1,
        warnings,
        incomplete: false,
    }
}

const fn damaged(seconds: f64, warnings: &'static [&'static str]) -> Want {
    Want::Audio {
        seconds,
        channels: 1,
        warnings,
        incomplete: true,
    }
}

const fn channels(n: usize) -> Want {
    Want::Audio {
        seconds: 0.1,
        channels: n,
        warnings: &[],
        incomplete: false,
    }
}

const SILENT: &str =
    "the audio is silent or nearly so (digital silence); the mouth will stay at rest";
const NOT_AUDIO: &str =
    "not an audio file, or an unsupported container format: no known audio header found";
const ZERO_BYTES: &str =
    "not an audio file, or an unsupported container format: the file is empty (0 bytes)";
const CUT_HEADER: &str =
    "file with an invalid or damaged header: the file ends before its header and first audio data are complete (it is truncated)";
const NO_LENGTH: &str = "the WAV header does not record the length of its audio";
const NO_GAPLESS: &str = "MP3 without a LAME/Xing gapless header";

/// Every file of `fixtures/bad/audio` and what decoding it gives.
const AUDIO: &[(&str, Want)] = &[
    // Empty and truncated.
    ("zero-bytes.wav", Want::Error(ZERO_BYTES)),
    ("zero-bytes.flac", Want::Error(ZERO_BYTES)),
    ("zero-bytes.mp3", Want::Error(ZERO_BYTES)),
    ("zero-bytes.ogg", Want::Error(ZERO_BYTES)),
    ("header-only.wav", Want::Error("the file contains no audio samples (0 s)")),
    ("truncated-header.wav", Want::Error(CUT_HEADER)),
    ("truncated-header.flac", Want::Error(CUT_HEADER)),
    ("truncated-header.ogg", Want::Error(CUT_HEADER)),
    // 30 bytes of an MP3 are one incomplete frame header: nothing says it is MP3.
    ("truncated-header.mp3", Want::Error(NOT_AUDIO)),
    (
        "truncated-data.wav",
        damaged(
            0.125,
            &["incomplete audio: the header promises 0.500 s but only 0.125 s could be decoded"],
        ),
    ),
    (
        "odd-byte-count.wav",
        damaged(
            0.4999375,
            &["the header promises 0.500 s (8000 samples) but only 0.500 s (7999 samples)"],
        ),
    ),
    (
        "truncated.flac",
        damaged(2.048, &["the header promises 3.000 s but only 2.048 s"]),
    ),
    (
        "truncated.mp3",
        damaged(2.2349375, &["the header promises 3.000 s but only 2.235 s"]),
    ),
    (
        "truncated.ogg",
        damaged(1.864, &["the stream ends abruptly after 1.864 s (the file is truncated)"]),
    ),
    // Corrupt.
    (
        "corrupt-middle.flac",
        damaged(
            3.0,
            &["1 gap(s) in the stream (0.256 s of audio missing, the first at 1.792 s) where it is damaged; filled with silence"],
        ),
    ),
    (
        "corrupt-middle.mp3",
        damaged(2.9189375, &["the header promises 3.000 s but only 2.919 s"]),
    ),
    (
        "corrupt-middle.ogg",
        damaged(1.088, &["the stream's last page promises 3.000 s but only 1.088 s"]),
    ),
    (
        "header-then-garbage.flac",
        Want::Error(CUT_HEADER),
    ),
    (
        "header-then-garbage.mp3",
        Want::Error("corrupt audio stream, no audio could be decoded: 1 packet(s) failed to decode"),
    ),
    (
        "header-then-garbage.ogg",
        Want::Error("Ogg file with an invalid or damaged header: ogg: crc mismatch"),
    ),
    // Wrong headers.
    ("riff-not-wave.wav", Want::Error(NOT_AUDIO)),
    (
        "no-fmt-chunk.wav",
        Want::Error("WAV file with an invalid or damaged header: wav: missing format chunk"),
    ),
    (
        "zero-channels.wav",
        Want::Error("WAV file with an invalid or damaged header: 0 channels (a WAV file can have 1 to 26)"),
    ),
    (
        "bits-12.wav",
        Want::Error("WAV file with an invalid or damaged header: wav: bits per sample for fmt_pcm must be 8, 16, 24 or 32 bits"),
    ),
    (
        "wma-in-wav.wav",
        Want::Error("unsupported audio codec (the header's encoding is not supported: wav: unsupported wave format)"),
    ),
    ("unknown-length-ffmpeg.wav", ok(0.5, &[NO_LENGTH])),
    ("unknown-length-sox.wav", ok(0.5, &[NO_LENGTH])),
    ("unfinished-header.wav", ok(0.5, &[NO_LENGTH])),
    (
        "data-size-too-big.wav",
        damaged(0.5, &["the header promises 5.000 s but only 0.500 s"]),
    ),
    ("extra-chunks.wav", ok(0.5, &[])),
    ("flac-named.mp3", ok(3.0, &[])),
    ("ogg-named.wav", ok(3.0, &[])),
    (
        "rate-change.mp3",
        damaged(
            3.0629375,
            &[
                "the sample rate or channel count changes mid-stream; only the audio in the first format (3.096 s) is used",
                NO_GAPLESS,
            ],
        ),
    ),
    // Sample rates.
    ("rate-0hz.wav", Want::Error("unusable sample rate 0 Hz (supported: 4000 to 384000 Hz)")),
    ("rate-1hz.wav", Want::Error("unusable sample rate 1 Hz")),
    ("rate-3999hz.wav", Want::Error("unusable sample rate 3999 Hz")),
    ("rate-4000hz.wav", ok(0.1, &[])),
    ("rate-384000hz.wav", ok(0.1, &[])),
    ("rate-384001hz.wav", Want::Error("unusable sample rate 384001 Hz")),
    ("rate-4294967295hz.wav", Want::Error("unusable sample rate 4294967295 Hz")),
    ("rate-500khz.flac", Want::Error("unusable sample rate 500000 Hz")),
    // Channels: the voice on channel 0, averaged with the silent others.
    ("channels-1.wav", channels(1)),
    ("channels-2.wav", channels(2)),
    ("channels-3.wav", channels(3)),
    ("channels-4.wav", channels(4)),
    ("channels-5.wav", channels(5)),
    ("channels-6.wav", channels(6)),
    ("channels-7.wav", channels(7)),
    ("channels-8.wav", channels(8)),
    (
        "channels-6-24bit.flac",
        Want::Audio {
            seconds: 0.5,
            channels: 6,
            warnings: &[],
            incomplete: false,
        },
    ),
    // Sample formats.
    ("format-u8.wav", ok(0.5, &[])),
    ("format-s16.wav", ok(0.5, &[])),
    ("format-s24.wav", ok(0.5, &[])),
    ("format-s32.wav", ok(0.5, &[])),
    ("format-f32.wav", ok(0.5, &[])),
    ("format-f64.wav", ok(0.5, &[])),
    // Non-finite and absurd samples.
    (
        "nan-f32.wav",
        Want::Error("sample 4000 (at 0.2500 s, channel 0) is NaN; the file's float data is invalid"),
    ),
    ("inf-f32.wav", Want::Error("sample 100 (at 0.0063 s, channel 0) is inf")),
    ("neg-inf-f64.wav", Want::Error("sample 7999 (at 0.4999 s, channel 0) is -inf")),
    ("nan-stereo-right.wav", Want::Error("sample 1234 (at 0.0771 s, channel 1) is NaN")),
    (
        "huge-f32.wav",
        Want::Error("sample 2000 (at 0.1250 s, channel 0) is 1e30, over 1000 times full scale"),
    ),
    // Levels.
    (
        "dc-offset.wav",
        ok(0.5, &["DC offset of +0.400 (the mean sample value, -8 dBFS); lip sync may be less accurate"]),
    ),
    (
        "dc-full-scale.wav",
        ok(0.5, &["heavy clipping (100.0% of samples at full scale)", "DC offset of +1.000"]),
    ),
    ("clipped.wav", ok(0.5, &["heavy clipping (10.0% of samples at full scale)"])),
    (
        "float-over-full-scale.wav",
        ok(0.5, &["heavy clipping (1.9% of samples at full scale)"]),
    ),
    ("silence.wav", ok(0.5, &[SILENT])),
    (
        "near-silence.wav",
        ok(0.5, &["the audio is silent or nearly so (peak -70.0 dBFS)"]),
    ),
    ("silence-2h.flac", ok(7200.0, &[SILENT])),
    ("one-sample.wav", ok(1.0 / 16_000.0, &[SILENT])),
    // Not audio.
    ("text.wav", Want::Error(NOT_AUDIO)),
    ("random.mp3", Want::Error(NOT_AUDIO)),
    ("random.ogg", Want::Error(NOT_AUDIO)),
    ("png-image.flac", Want::Error(NOT_AUDIO)),
    ("zip-archive.wav", Want::Error(NOT_AUDIO)),
    ("elf-binary.mp3", Want::Error(NOT_AUDIO)),
    ("utf16-text.ogg", Want::Error(NOT_AUDIO)),
];

fn files_in(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

fn assert_covers(dir: &Path, table: impl Iterator<Item = &'static str>) {
    let listed: BTreeSet<String> = table.map(String::from).collect();
    let present = files_in(dir);
    let missing: Vec<_> = present.difference(&listed).collect();
    let stale: Vec<_> = listed.difference(&present).collect();
    assert!(
        missing.is_empty() && stale.is_empty(),
        "{}: files without an expected outcome: {missing:?}; listed but absent: {stale:?} \
         (run tools/make_bad_inputs.sh)",
        dir.display()
    );
}

/// Streams the file (so that the two-hour file needs no memory) and checks the samples on the
/// way: every one finite and within the conditioner's range.
fn check_audio_file(path: &Path, want: &Want) -> Result<(), String> {
    let name = path.display().to_string();
    let mut bad_sample = None;
    let mut count = 0u64;
    let result = stream_audio(path, |block| {
        if let Some(x) = block.iter().find(|x| !x.is_finite() || x.abs() > 16.0) {
            bad_sample.get_or_insert(*x);
        }
        count += block.len() as u64;
    });
    match (result, want) {
        (
            Ok(a),
            Want::Audio {
                seconds,
                channels,
                warnings,
                incomplete,
            },
        ) => {
            if let Some(x) = bad_sample {
                return Err(format!("sample {x} delivered"));
            }
            if a.samples != count || a.sample_rate != 16_000 {
                return Err(format!("{} samples reported, {count} delivered", a.samples));
            }
            if (a.duration_s - seconds).abs() > 1e-9 {
                return Err(format!("{} s, expected {seconds} s", a.duration_s));
            }
            if a.source_channels != *channels || a.incomplete != *incomplete {
                return Err(format!(
                    "channels {}, incomplete {}; expected {channels}, {incomplete}",
                    a.source_channels, a.incomplete
                ));
            }
            let matches = a.warnings.len() == warnings.len()
                && a.warnings
                    .iter()
                    .zip(*warnings)
                    .all(|(got, want)| got.starts_with(&format!("{name}: ")) && got.contains(want));
            if !matches {
                return Err(format!("warnings {:?}, expected {warnings:?}", a.warnings));
            }
            Ok(())
        }
        (Err(e), Want::Error(want)) => {
            let msg = e.to_string();
            if msg.starts_with(&format!("{name}: ")) && msg.contains(want) {
                Ok(())
            } else {
                Err(format!("error {msg:?}, expected {want:?}"))
            }
        }
        (Ok(a), want) => Err(format!(
            "decoded {} s with warnings {:?}, expected {want:?}",
            a.duration_s, a.warnings
        )),
        (Err(e), want) => Err(format!("error {e}, expected {want:?}")),
    }
}

#[test]
fn every_bad_audio_file_has_its_expected_outcome() {
    let dir = bad("audio");
    assert_covers(&dir, AUDIO.iter().map(|(f, _)| *f));
    let failures: Vec<String> = AUDIO
        .iter()
        // Two hours of decoding take long in a debug build; release builds (tools/test.sh) check it.
        .filter(|(file, _)| !(cfg!(debug_assertions) && *file == "silence-2h.flac"))
        .filter_map(|(file, want)| {
            check_audio_file(&dir.join(file), want)
                .err()
                .map(|e| format!("{file}: {e}"))
        })
        .collect();
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// The in-memory and whole-file entry points agree with the streamed one, and reading through
/// a pipe never panics (it may know less: no file length for WAV placeholders or Ogg ends).
#[test]
fn every_entry_point_agrees_on_the_bad_files() {
    let dir = bad("audio");
    for (file, _) in AUDIO {
        if *file == "silence-2h.flac" {
            continue; // 460 MB as one buffer; the streamed check covers it
        }
        let path = dir.join(file);
        let name = path.display().to_string();
        let bytes = std::fs::read(&path).unwrap();
        let ext = path.extension().and_then(|e| e.to_str());
        let whole = load_audio(&path).map_err(|e| e.to_string());
        let memory = decode_audio(&bytes, ext, &name).map_err(|e| e.to_string());
        assert_eq!(whole, memory, "{file}");
        let _ = decode_reader(std::io::Cursor::new(bytes), ext, &name);
    }
}

/// Channel `k > 0` is silent, so the mono mix is channel 0 divided by the channel count.
#[test]
fn channels_are_averaged_whatever_their_number() {
    let dir = bad("audio");
    let one = load_audio(&dir.join("channels-1.wav")).unwrap().samples;
    assert!(one.iter().any(|x| x.abs() > 0.1));
    for n in 2..=8 {
        let mix = load_audio(&dir.join(format!("channels-{n}.wav"))).unwrap();
        assert_eq!(mix.source_channels, n);
        let err = one
            .iter()
            .zip(&mix.samples)
            .map(|(a, b)| (a / n as f32 - b).abs())
            .fold(0.0f32, f32::max);
        assert!(err < 1e-6, "{n} channels: max error {err}");
    }
}

/// The sample formats decode to the same signal, within each format's resolution.
#[test]
fn sample_formats_agree() {
    let dir = bad("audio");
    let reference = load_audio(&dir.join("format-f64.wav")).unwrap().samples;
    for (format, tolerance) in [
        ("u8", 1.0 / 127.0),
        ("s16", 1e-4),
        ("s24", 1e-6),
        ("s32", 1e-6),
        ("f32", 1e-7),
    ] {
        let a = load_audio(&dir.join(format!("format-{format}.wav"))).unwrap();
        let err = a
            .samples
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(err <= tolerance, "{format}: max error {err}");
    }
}

/// Every file of `fixtures/bad/labels` and the reference track it gives: a track of this many
/// frames at 24 fps, or an error (message after `<path>`).
const LABELS: &[(&str, Result<usize, &str>)] = &[
    ("good.TextGrid", Ok(24)),
    ("good.tsv", Ok(24)),
    ("good.pgo", Ok(24)),
    (
        "unknown-phone.TextGrid",
        Err(": unknown phone \"QX\" (not in the CMU ARPAbet table of visemes.md)"),
    ),
    (
        "overlapping.TextGrid",
        Err(":20: 0.4 s overlaps or precedes the previous item (ends 0.5 s)"),
    ),
    (
        "unsorted.TextGrid",
        Err(":20: 0 s overlaps or precedes the previous item (ends 1 s)"),
    ),
    (
        "end-before-start.TextGrid",
        Err(":20: interval ends (0.5 s) before it starts (0.6 s)"),
    ),
    (
        "outside-tier.TextGrid",
        Err(":20: 0.5..1.5 s is outside tier \"phones\" (0..1 s)"),
    ),
    (
        "no-phones-tier.TextGrid",
        Err(": no interval tier named \"phones\" (tiers: \"words\")"),
    ),
    (
        "truncated.TextGrid",
        Err(":17: file ends where an interval end was expected"),
    ),
    (
        "binary.TextGrid",
        Err(":1: binary TextGrids are not supported"),
    ),
    (
        "empty.TextGrid",
        Err(":1: file ends where the file type \"ooTextFile\" was expected"),
    ),
    (
        "unknown-shape.tsv",
        Err(": shape \"Q\" is not a shape of the 12-viseme, Rhubarb (A-H, X) or Preston Blair charts"),
    ),
    (
        "mixed-charts.tsv",
        Err(": shapes \"X\" and \"Ah\" are from different charts; a file must use one"),
    ),
    (
        "unsorted.tsv",
        Err(":3: time 0.2 s is before the previous cue's 0.5 s (cues must be in order)"),
    ),
    (
        "negative-time.tsv",
        Err(":1: start time -0.1 is not a non-negative number of seconds"),
    ),
    ("nan-time.tsv", Err(":2: bad time \"NaN\"")),
    ("no-tab.tsv", Err(":1: expected `time<TAB>shape`")),
    ("empty.tsv", Err(":1: no cues in the file")),
    ("not-utf8.tsv", Err(":2: the file is not valid UTF-8 text")),
    ("unknown-shape.json", Err(": shape \"Q\" is not a shape")),
    (
        "overlapping.json",
        Err(":5: cue at 0.5 s overlaps the previous cue (ends 0.6 s)"),
    ),
    ("unsorted.json", Err(":4: the first cue starts at 0.5 s, not 0")),
    ("truncated.json", Err(":4: EOF while parsing a value")),
    ("unknown-shape.xml", Err(": shape \"Q\" is not a shape")),
    (
        "overlapping.xml",
        Err(":9: cue at 0.5 s overlaps the previous cue (ends 0.6 s)"),
    ),
    ("unclosed.xml", Err(":5: <mouthCues> is never closed")),
    ("deep-nesting.xml", Err(":3: elements nested more than 64 deep")),
    (
        "large-overlap-at-end.xml",
        Err(":20007: cue at 999.9 s overlaps the previous cue (ends 999.95 s)"),
    ),
    ("unknown-shape.dat", Err(": shape \"Q\" is not a shape")),
    (
        "unsorted.dat",
        Err(":4: time 0.21 s is before the previous cue's 0.46 s (cues must be in order)"),
    ),
    (
        "no-header.dat",
        Err(":1: expected the header \"MohoSwitch1\", found \"1 X\""),
    ),
    ("frame-zero.dat", Err(":2: bad frame number \"0\"")),
    ("unknown-phoneme.pgo", Err(": shape \"ZZ\" is not a shape")),
    (
        "unsorted.pgo",
        Err(":15: phoneme at frame 4 is before the previous one"),
    ),
    ("no-voice.pgo", Err(": the Papagayo project has no voice")),
    ("zero-fps.pgo", Err(":3: bad frame rate 0")),
    (
        "not-papagayo.pgo",
        Err(":1: expected \"lipsync version 1\", found \"hello\""),
    ),
];

/// Label files go through [`reference_track`], the path training and evaluation take.
#[test]
fn every_bad_label_file_has_its_expected_outcome() {
    let dir = bad("labels");
    assert_covers(&dir, LABELS.iter().map(|(f, _)| *f));
    let mut failures = Vec::new();
    for (file, want) in LABELS {
        let labels = dir.join(file);
        let label_kind = match labels.extension().and_then(|e| e.to_str()) {
            Some("TextGrid") => LabelKind::TextGrid,
            Some("dat") => LabelKind::Moho,
            Some("pgo") => LabelKind::Papagayo,
            _ => LabelKind::Rhubarb,
        };
        let item = CorpusItem {
            audio: labels.with_extension("wav"),
            labels: labels.clone(),
            label_kind,
            rel: PathBuf::from(file),
            speaker: "S".into(),
            gender: None,
            sentence: "1".into(),
        };
        let got = reference_track(&item, 24, AnimatorStyle::Default)
            .map(|t| t.frames.len())
            .map_err(|e| e.to_string());
        let name = labels.display().to_string();
        let fine = match (&got, want) {
            (Ok(n), Ok(m)) => n == m,
            (Err(msg), Err(want)) => {
                msg == &format!("{name}{want}") || msg.starts_with(&format!("{name}{want}"))
            }
            _ => false,
        };
        if !fine {
            failures.push(format!("{file}: got {got:?}, expected {want:?}"));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}
