//! Transcript mode through the library: the audio-only model is asked only for the windows
//! around the stretches that fall back, not at all where the script fits, and for the whole
//! file where the script is refused, whose cues are then those of the audio alone.

mod common;

use std::cell::RefCell;
use std::ops::Range;

use common::{decoded, fixture, script_of};
use mouthpiece_align::{Note, Script};
use mouthpiece_core::{Fps, Model, Viseme};
use mouthpiece_io::cues::{cues_to_string, CueFormat, WriteOptions};
use mouthpiece_sync::{
    builtin_model, load_phone_models, sync_file, sync_frames, sync_transcript,
    sync_transcript_with, Decoded, Dialog, SyncError, SyncOptions, Transcribed, FALLBACK_MARGIN_S,
};

/// austen-0870's script with a word the reader does not say ("how much banana there"): a
/// stretch that must fall back whatever the phone models.
fn ad_lib_script() -> Script {
    mouthpiece_sync::read_script(&fixture("../dialog/austen-0870-ad-lib.txt")).unwrap()
}

struct Models {
    visemes: Model,
    phones: Vec<Model>,
}

fn models() -> Models {
    Models {
        visemes: builtin_model().unwrap(),
        phones: load_phone_models(&[]).unwrap(),
    }
}

/// Transcript mode with an audio-only runner that records the sample ranges it is asked for
/// and answers as `sync_frames` does.
fn recorded(
    models: &Models,
    script: &Script,
    clip: &Decoded,
) -> (Transcribed, Vec<Range<usize>>, Vec<f64>) {
    let asked = RefCell::new(Vec::new());
    let shares = RefCell::new(Vec::new());
    let dialog = Dialog {
        script,
        phone_models: &models.phones,
    };
    let options = SyncOptions::default();
    let transcribed = sync_transcript_with(
        dialog,
        clip,
        &options,
        |share| shares.borrow_mut().push(share),
        |range| {
            asked.borrow_mut().push(range.clone());
            sync_frames(&models.visemes, options.fps, &clip.samples[range])
        },
    )
    .unwrap();
    (transcribed, asked.into_inner(), shares.into_inner())
}

/// The frames (24 fps) whose centre falls back.
fn fallback_frames(t: &Transcribed, frames: usize) -> Vec<usize> {
    let mask = t.alignment.falls_back(frames, 24);
    (0..frames).filter(|&k| mask[k]).collect()
}

#[test]
fn the_audio_only_model_runs_only_around_the_stretches_that_fall_back() {
    let models = models();
    let clip = decoded("austen-0870");
    let (t, asked, shares) = recorded(&models, &ad_lib_script(), &clip);
    let frames = clip.frame_count(Fps::from(24));
    let falling = fallback_frames(&t, frames);
    assert!(!falling.is_empty(), "{:?}", t.alignment.notes);
    assert!(falling.len() < frames / 2);
    assert!(!asked.is_empty());
    let asked_samples: usize = asked.iter().map(|r| r.len()).sum();
    assert!(
        asked_samples < clip.samples.len(),
        "{asked:?} is not less than the file's {} samples",
        clip.samples.len()
    );
    for pair in asked.windows(2) {
        assert!(pair[0].end < pair[1].start, "disjoint, in order: {asked:?}");
    }
    for range in &asked {
        assert_eq!(range.start % 160, 0, "{range:?} starts on a model step");
    }
    // Every frame that falls back has the margin of context either side (or the clip's edge).
    let margin = (FALLBACK_MARGIN_S * 16_000.0) as usize;
    for &k in &falling {
        let start = k * 16_000 / 24;
        let covered = asked.iter().any(|r| {
            (r.start + margin <= start || r.start == 0)
                && (start + 667 + margin <= r.end || r.end == clip.samples.len())
        });
        assert!(covered, "frame {k} ({start}) in {asked:?}");
    }
    // The default runner is this one.
    let options = SyncOptions::default();
    let dialog = Dialog {
        script: &ad_lib_script(),
        phone_models: &models.phones,
    };
    assert_eq!(
        sync_transcript(&models.visemes, dialog, &clip, &options).unwrap(),
        t
    );
    // Progress rises to 1.
    assert!(shares.windows(2).all(|p| p[0] <= p[1]), "{shares:?}");
    assert_eq!(shares.last(), Some(&1.0));
    assert_eq!(shares.len(), asked.len() + 2);
}

#[test]
fn a_script_that_fits_asks_nothing_of_the_audio_only_model() {
    let models = models();
    let clip = decoded("austen-0880");
    let (t, asked, shares) = recorded(&models, &script_of("austen-0880"), &clip);
    assert!(t.alignment.fallback.is_empty(), "{:?}", t.alignment.notes);
    assert!(asked.is_empty(), "{asked:?}");
    assert_eq!(shares, [1.0]);
    assert_eq!(t.frames.len(), clip.frame_count(Fps::from(24)));
    assert!(t.frames.iter().filter(|&&v| v != Viseme::REST).count() > 20);
}

#[test]
fn a_script_refused_whole_gives_the_audio_only_cues_byte_for_byte() {
    let models = models();
    let clip = decoded("austen-0870");
    let audio_only = sync_file(
        &models.visemes,
        &fixture("austen-0870.flac"),
        &SyncOptions::default(),
    )
    .unwrap();
    let write = |track: &mouthpiece_io::cues::CueTrack| {
        let options = WriteOptions {
            dat_fps: Fps::from(24),
            dat_preston_blair: false,
            rest_shape: "Neutral",
        };
        cues_to_string(track, CueFormat::Tsv, &options).unwrap()
    };
    // Another file's script, and an empty one.
    for script in [script_of("austen-0930"), Script::parse(" \n")] {
        let (t, asked, _) = recorded(&models, &script, &clip);
        assert!(
            t.alignment
                .notes
                .iter()
                .any(|n| matches!(n, Note::ScriptMismatch { .. } | Note::EmptyScript)),
            "{:?}",
            t.alignment.notes
        );
        assert_eq!(asked, vec![(0..clip.samples.len())]);
        assert_eq!(t.track, audio_only.track);
        assert_eq!(write(&t.track), write(&audio_only.track));
    }
}

#[test]
fn the_same_clip_and_script_give_the_same_track() {
    let models = models();
    let clip = decoded("austen-0930");
    let script = script_of("austen-0930");
    let (first, _, _) = recorded(&models, &script, &clip);
    let (second, _, _) = recorded(&models, &script, &clip);
    assert_eq!(first, second);
}

#[test]
fn transcript_mode_refuses_rates_that_are_not_whole() {
    let models = models();
    let clip = decoded("austen-0880");
    let script = script_of("austen-0880");
    let dialog = Dialog {
        script: &script,
        phone_models: &models.phones,
    };
    let options = SyncOptions {
        fps: Fps::ntsc(30),
        ..SyncOptions::default()
    };
    let err = sync_transcript(&models.visemes, dialog, &clip, &options).unwrap_err();
    assert!(matches!(err, SyncError::TranscriptFps(_)));
    assert_eq!(
        err.to_string(),
        "transcript mode animates whole frame rates only, not 29.97 fps: use 30 fps"
    );
}
