//! Transcript mode as a library: decoded audio and its script in, the mouths of the script's
//! aligned phones out where the audio fits it, the audio-only model's elsewhere. What
//! `mouthpiece sync --dialog`, `rhubarb --dialogFile`, the C library and the Python package
//! all run.
//!
//! The audio-only model runs only over the stretches that fall back, each widened by
//! [`FALLBACK_MARGIN_S`] of context either side, so a script that fits almost everywhere costs
//! almost nothing beyond the phone model. A script refused for the whole file runs it over the
//! whole file, which gives exactly the audio-only cues.

use std::ops::Range;
use std::path::Path;

use mouthpiece_align::{align, recognise, AlignConfig, Alignment, PhonePosteriors, Script};
use mouthpiece_core::posteriors::{feature_frames, posteriors, posteriors_of_frames, Posteriors};
use mouthpiece_core::{Model, Viseme};
use mouthpiece_io::audio::TARGET_RATE;
use mouthpiece_io::cues::CueTrack;

use crate::pipeline::{sync_frames, Decoded, SyncError, SyncOptions};
use crate::recognition::{recognised_frames, Recogniser};

/// Audio-only context either side of a stretch that falls back, in seconds. A window's first
/// and last frames differ from a whole-file run's: the input's gain control starts afresh (its
/// release takes 1 s), the bidirectional model's backward pass starts at the window's end, and
/// the noise filter has no history. A second is the gain's release time constant, and on the
/// dev set it is enough: every cue file is byte for byte the whole-file run's
/// (docs/transcript.md, "How it works").
pub const FALLBACK_MARGIN_S: f64 = 1.0;

/// The audio's model steps, in samples at [`TARGET_RATE`]: a window starts on a step so that
/// its steps are the whole file's.
const STEP_SAMPLES: u64 = 160;

/// A script and the phone models that align it: what transcript mode adds to a lip sync.
#[derive(Clone, Copy, Debug)]
pub struct Dialog<'a> {
    /// The script, parsed ([`read_script`], [`script_from_utf8`] or [`Script::parse`]).
    pub script: &'a Script,
    /// One phone model or several ([`crate::load_phone_models`]): the aligner reads the mean of
    /// their probabilities.
    pub phone_models: &'a [Model],
}

/// A clip lip-synced through its phones: with its script, or from the phones heard
/// ([`crate::sync_recognised`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Transcribed {
    /// The viseme of every output frame.
    pub frames: Vec<Viseme>,
    /// The cue track of the frames in the options' chart.
    pub track: CueTrack,
    /// The aligned words and phones (for `--phones`; the recognised phones and no words
    /// without a script), the stretches that fell back, and the notes: the script's (unknown words, stage directions) and the alignment's (each
    /// stretch that fell back, a script refused). [`warnings`] words them.
    pub alignment: Alignment,
}

/// Lip-syncs `decoded` with its script: the script's phones where the audio fits them,
/// `model`'s visemes over the stretches that fall back (and over the whole file where the
/// script is refused: then the cues are those of the audio alone). Whole frame rates only.
pub fn sync_transcript(
    model: &Model,
    dialog: Dialog<'_>,
    decoded: &Decoded,
    options: &SyncOptions,
) -> Result<Transcribed, SyncError> {
    let samples = &decoded.samples;
    sync_transcript_with(
        dialog,
        decoded,
        options,
        |_| {},
        |range| sync_frames(model, options.fps, &samples[range]),
    )
}

/// [`sync_transcript`] with the audio-only model run by `audio_only`, which is given a range
/// of `decoded.samples` and returns the viseme of every output frame that starts in it (as
/// [`sync_frames`] of those samples does). `progress` is told the share done, 0 to 1, rising:
/// after the alignment and after each window.
pub fn sync_transcript_with(
    dialog: Dialog<'_>,
    decoded: &Decoded,
    options: &SyncOptions,
    mut progress: impl FnMut(f64),
    mut audio_only: impl FnMut(Range<usize>) -> Result<Vec<Viseme>, SyncError>,
) -> Result<Transcribed, SyncError> {
    let fps = options
        .fps
        .as_whole()
        .ok_or(SyncError::TranscriptFps(options.fps))?;
    let alignment = align_samples(dialog, decoded)?;
    let frame_count = decoded.frame_count(options.fps);
    let samples = decoded.samples.len();
    let frames = alignment.visemes_with(frame_count, fps, |falls_back| {
        let windows = fallback_windows(falls_back, fps, samples);
        // The phone model's two passes weigh as much as one audio-only run over the file.
        let total = 1.0
            + windows.iter().map(|w| w.samples.len()).sum::<usize>() as f64 / samples.max(1) as f64;
        let mut done = 1.0;
        progress(done / total);
        let mut frames = vec![Viseme::REST; frame_count];
        for window in windows {
            let share = window.samples.len() as f64 / samples.max(1) as f64;
            let run = audio_only(window.samples)?;
            for (k, v) in window.frames.zip(run) {
                frames[k] = v;
            }
            done += share;
            progress(done / total);
        }
        Ok::<_, SyncError>(frames)
    })?;
    progress(1.0);
    Ok(Transcribed {
        track: decoded.track(options, &frames),
        frames,
        alignment,
    })
}

/// Lip-syncs `decoded` with `script`, aligned by the recogniser's phone models; the stretches
/// that fall back (and the whole file where the script is refused) are animated from the
/// phones the recogniser hears ([`crate::sync_recognised`], whose cues a refused script gives
/// byte for byte). One pass of the phone models serves both. Whole frame rates only.
pub fn sync_transcript_recognised(
    recogniser: &Recogniser,
    script: &Script,
    decoded: &Decoded,
    options: &SyncOptions,
) -> Result<Transcribed, SyncError> {
    let fps = options
        .fps
        .as_whole()
        .ok_or(SyncError::TranscriptFps(options.fps))?;
    let config = recogniser.config();
    let clip = decoded.clip();
    let (alignment, heard) = with_posteriors(&recogniser.phone_models, clip, |posteriors| {
        let aligned = align(script, posteriors, &config);
        (aligned, recognise(posteriors, &config))
    })?;
    let frame_count = decoded.frame_count(options.fps);
    let frames = alignment.visemes(&recognised_frames(&heard, frame_count, options.fps), fps);
    Ok(Transcribed {
        track: decoded.track(options, &frames),
        frames,
        alignment,
    })
}

/// Aligns the script to the decoded audio through the phone model.
fn align_samples(dialog: Dialog<'_>, decoded: &Decoded) -> Result<Alignment, SyncError> {
    with_posteriors(dialog.phone_models, decoded.clip(), |posteriors| {
        align(dialog.script, posteriors, &AlignConfig::default())
    })
}

/// The phones the phone models hear in the decoded audio, with no script and no bias
/// ([`mouthpiece_align::recognise`]): what `mouthpiece label` writes.
pub fn recognise_phones(phone_models: &[Model], decoded: &Decoded) -> Result<Alignment, SyncError> {
    with_posteriors(phone_models, decoded.clip(), |posteriors| {
        recognise(posteriors, &AlignConfig::default())
    })
}

/// Runs `then` on the mean phone posteriors of 16 kHz samples (named `audio` in errors).
pub(crate) fn with_posteriors<T>(
    phone_models: &[Model],
    (samples, audio): (&[f32], &str),
    then: impl FnOnce(&PhonePosteriors<'_>) -> T,
) -> Result<T, SyncError> {
    let unusable = |detail: String| SyncError::PhoneModel {
        audio: audio.to_string(),
        detail,
    };
    let p = mean_posteriors(phone_models, samples).map_err(unusable)?;
    let posteriors = PhonePosteriors::new(p.classes, p.step_ms, &p.probs)
        .map_err(|e| unusable(e.to_string()))?;
    Ok(then(&posteriors))
}

/// The mean of the phone models' probabilities for every step of `samples`. Members with the
/// first one's feature configuration and temporal shift reuse its feature frames.
fn mean_posteriors(models: &[Model], samples: &[f32]) -> Result<Posteriors, String> {
    let (first, rest) = models.split_first().ok_or("no phone model given")?;
    let (frames, steps) = feature_frames(first, samples).map_err(|e| e.to_string())?;
    let same_frames = |m: &Model| {
        m.metadata().features == first.metadata().features && m.shift() == first.shift()
    };
    let mut mean = posteriors_of_frames(first, frames.clone(), steps);
    for model in rest {
        let p = match same_frames(model) {
            true => posteriors_of_frames(model, frames.clone(), steps),
            false => posteriors(model, samples).map_err(|e| e.to_string())?,
        };
        if (p.classes, p.frames) != (mean.classes, mean.frames) {
            return Err(format!(
                "the phone models disagree: {} × {} probabilities against {} × {}",
                p.frames, p.classes, mean.frames, mean.classes
            ));
        }
        mean.probs
            .iter_mut()
            .zip(&p.probs)
            .for_each(|(m, x)| *m += x);
    }
    let share = 1.0 / models.len() as f32;
    mean.probs.iter_mut().for_each(|m| *m *= share);
    Ok(mean)
}

/// Where the audio-only model runs: the output frames it fills and the samples it reads.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Window {
    frames: Range<usize>,
    samples: Range<usize>,
}

/// The windows that cover every frame `falls_back` marks: each stretch of marked frames widened
/// by [`FALLBACK_MARGIN_S`] either side and clamped to the clip, windows that overlap or touch
/// merged. Each starts on a frame whose first sample is a model step's (so that its frames and
/// steps are the whole file's), and where it covers the whole clip it is the whole clip.
fn fallback_windows(falls_back: &[bool], fps: u32, sample_count: usize) -> Vec<Window> {
    let frame_count = falls_back.len();
    let period = window_start_period(fps);
    let margin = (FALLBACK_MARGIN_S * fps as f64).ceil() as usize;
    let mut windows: Vec<Range<usize>> = Vec::new();
    for stretch in marked_runs(falls_back) {
        let start = stretch.start.saturating_sub(margin) / period * period;
        let end = (stretch.end + margin).min(frame_count);
        match windows.last_mut() {
            Some(last) if start <= last.end => last.end = end,
            _ => windows.push(start..end),
        }
    }
    windows
        .into_iter()
        .map(|frames| {
            let first = frame_sample(frames.start, fps).min(sample_count);
            // Up to the first sample at or after the next frame's start, so that the run gives
            // every frame of the window; the last window reads to the clip's end.
            let last = match frames.end == frame_count {
                true => sample_count,
                false => frame_end_sample(frames.end, fps).min(sample_count),
            };
            Window {
                frames,
                samples: first..last,
            }
        })
        .collect()
}

/// The runs of `true` in `mask`.
fn marked_runs(mask: &[bool]) -> Vec<Range<usize>> {
    let mut runs: Vec<Range<usize>> = Vec::new();
    for (k, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
        match runs.last_mut() {
            Some(run) if run.end == k => run.end = k + 1,
            _ => runs.push(k..k + 1),
        }
    }
    runs
}

/// The first sample of frame `k` at `fps` (exact where the frame starts on a sample).
fn frame_sample(k: usize, fps: u32) -> usize {
    (k as u64 * u64::from(TARGET_RATE) / u64::from(fps)) as usize
}

/// The first sample at or after the start of frame `k` at `fps`.
fn frame_end_sample(k: usize, fps: u32) -> usize {
    (k as u64 * u64::from(TARGET_RATE)).div_ceil(u64::from(fps)) as usize
}

/// The smallest number of frames at `fps` whose duration is a whole number of model steps:
/// window starts are multiples of it (6 frames, 0.25 s, at 24 fps; 1 at 25 or 50 fps).
fn window_start_period(fps: u32) -> usize {
    let frame_units = u64::from(fps) * STEP_SAMPLES;
    (frame_units / gcd(u64::from(TARGET_RATE), frame_units)) as usize
}

fn gcd(a: u64, b: u64) -> u64 {
    match b {
        0 => a,
        _ => gcd(b, a % b),
    }
}

/// Reads a script file: UTF-8 text (a byte-order mark is allowed).
pub fn read_script(path: &Path) -> Result<Script, SyncError> {
    let bytes = std::fs::read(path).map_err(|detail| SyncError::ScriptRead {
        path: path.to_path_buf(),
        detail,
    })?;
    script_from_utf8(&bytes, &path.display().to_string())
}

/// A script from its bytes, which must be UTF-8 text (a byte-order mark is allowed); `name`
/// (the file, or what the caller calls it) is what an error names.
pub fn script_from_utf8(bytes: &[u8], name: &str) -> Result<Script, SyncError> {
    let text = std::str::from_utf8(bytes).map_err(|e| SyncError::ScriptNotUtf8 {
        name: name.to_string(),
        byte: e.valid_up_to(),
    })?;
    Ok(Script::parse(text.strip_prefix('\u{feff}').unwrap_or(text)))
}

/// Each of the alignment's notes as a warning naming its file: the script's notes name
/// `script` (its path, or what the caller calls it), the alignment's name `audio`.
pub fn warnings(alignment: &Alignment, script: &str, audio: &str) -> Vec<String> {
    alignment
        .notes
        .iter()
        .map(|note| match note.concerns_script() {
            true => format!("{script}: {note}"),
            false => format!("{audio}: {note}"),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `frames` frames, those in the `[start, end)` pairs marked.
    fn mask(frames: usize, marked: &[(usize, usize)]) -> Vec<bool> {
        (0..frames)
            .map(|k| marked.iter().any(|&(start, end)| start <= k && k < end))
            .collect()
    }

    #[test]
    fn several_phone_models_give_the_mean_of_their_probabilities() {
        use mouthpiece_core::ModelOutputs::Phones;
        let models = [1, 2].map(|seed| Model::seeded_with_outputs(Phones, 8, 0, seed));
        let samples: Vec<f32> = (0..8000).map(|i| (i as f32 * 0.05).sin() * 0.3).collect();
        let [a, b] = [&models[0], &models[1]].map(|m| posteriors(m, &samples).unwrap());
        assert_ne!(a.probs, b.probs, "two seeds, two models");
        let one = mean_posteriors(&models[..1], &samples).unwrap();
        assert_eq!(one, a, "one model: its own probabilities, exactly");
        let mean = mean_posteriors(&models, &samples).unwrap();
        assert_eq!((mean.classes, mean.frames), (a.classes, a.frames));
        for ((m, x), y) in mean.probs.iter().zip(&a.probs).zip(&b.probs) {
            assert!((m - (x + y) / 2.0).abs() < 1e-6);
        }
        assert!(mean_posteriors(&[], &samples).is_err());
    }

    #[test]
    fn windows_widen_each_stretch_by_the_margin_from_a_step_aligned_frame() {
        // 10 s at 24 fps; a stretch of frames 100..110 (4.17–4.58 s).
        let samples = 160_000;
        let w = fallback_windows(&mask(240, &[(100, 110)]), 24, samples);
        assert_eq!(w.len(), 1);
        // 100 − 24 = 76, down to a multiple of 6: 72 (3.0 s, sample 48 000, step 300).
        assert_eq!(w[0].frames, 72..134);
        assert_eq!(w[0].samples, 48_000..89_334);
        assert_eq!(w[0].samples.start % STEP_SAMPLES as usize, 0);
    }

    #[test]
    fn windows_that_overlap_merge_and_clamp_to_the_clip() {
        let samples = 160_000;
        let w = fallback_windows(&mask(240, &[(5, 10), (40, 50), (200, 238)]), 24, samples);
        // 5..10 → 0..34 and 40..50 → 12..74 overlap: one window; 200..238 → 174..240 (the end).
        assert_eq!(
            w.iter().map(|w| w.frames.clone()).collect::<Vec<_>>(),
            [0..74, 174..240]
        );
        assert_eq!(w[1].samples.end, samples);
        // Everything: the whole clip.
        let all = fallback_windows(&vec![true; 240], 24, samples + 100);
        assert_eq!(
            all,
            [Window {
                frames: 0..240,
                samples: 0..samples + 100
            }]
        );
    }

    #[test]
    fn window_starts_fall_on_model_steps_at_every_whole_rate() {
        for fps in [12, 24, 25, 30, 50, 60] {
            let period = window_start_period(fps);
            assert_eq!(frame_sample(period, fps) as u64 % STEP_SAMPLES, 0, "{fps}");
            assert_eq!(
                frame_sample(period, fps) as u64 * u64::from(fps),
                period as u64 * u64::from(TARGET_RATE),
                "{fps}: exact"
            );
        }
        assert_eq!(window_start_period(24), 6);
        assert_eq!(window_start_period(25), 1);
    }

    #[test]
    fn a_clean_mask_has_no_windows() {
        assert!(fallback_windows(&[false; 50], 24, 40_000).is_empty());
    }

    #[test]
    fn bad_scripts_are_named() {
        let err = script_from_utf8(b"caf\xe9", "line.txt").unwrap_err();
        assert_eq!(
            err.to_string(),
            "line.txt: the script is not UTF-8 text (byte 3 is not); save it as UTF-8"
        );
        let bom = script_from_utf8("\u{feff}hello there".as_bytes(), "x").unwrap();
        assert_eq!(bom.words.len(), 2);
    }
}
