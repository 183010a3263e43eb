//! The offline pipeline: files, decoded buffers and streams give the same cues; damaged,
//! silent and bad input are handled as `mouthpiece sync` handles them.

use std::path::{Path, PathBuf};

use mouthpiece_core::{Fps, VisemeSet};
use mouthpiece_io::audio::load_audio;
use mouthpiece_sync::{
    builtin_model, first_bad_sample, load_model, sync_buffer, sync_file, SyncError, SyncOptions,
};

fn fixture(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(path)
}

#[test]
fn a_file_and_its_decoded_samples_give_the_same_track() {
    let model = builtin_model().unwrap();
    let clip = fixture("librivox/austen-0870.flac");
    for set in VisemeSet::ALL {
        let options = SyncOptions {
            set,
            fps: Fps::from(30),
            ..Default::default()
        };
        let file = sync_file(&model, &clip, &options).unwrap();
        assert_eq!(file.track.sound_file, "austen-0870.flac");
        assert!(file.track.cues.len() > 20, "{set}");
        let audio = load_audio(&clip).unwrap();
        let buffer = sync_buffer(
            &model,
            &options,
            &audio.samples,
            16_000,
            1,
            "austen-0870.flac",
        )
        .unwrap();
        assert_eq!(buffer.track, file.track, "{set}");
        // Two identical channels average to the same mono signal.
        let stereo: Vec<f32> = audio.samples.iter().flat_map(|&x| [x, x]).collect();
        let both = sync_buffer(&model, &options, &stereo, 16_000, 2, "austen-0870.flac").unwrap();
        assert_eq!(both.track, file.track, "{set}");
    }
}

#[test]
fn damaged_files_are_refused_unless_allowed() {
    let model = builtin_model().unwrap();
    let damaged = fixture("bad/audio/truncated.flac");
    let refused = sync_file(&model, &damaged, &SyncOptions::default()).unwrap_err();
    let SyncError::Incomplete { reasons } = &refused else {
        panic!("{refused}");
    };
    assert!(reasons.contains("truncated.flac"), "{reasons}");
    assert!(!reasons.contains("; using "), "{reasons}");
    let allowed = SyncOptions {
        allow_incomplete: true,
        ..Default::default()
    };
    let partial = sync_file(&model, &damaged, &allowed).unwrap();
    assert!(partial.audio.incomplete);
    assert!(!partial.track.cues.is_empty());
}

#[test]
fn silence_is_one_rest_cue_and_bad_buffers_are_errors() {
    let model = builtin_model().unwrap();
    let options = SyncOptions {
        set: VisemeSet::Rhubarb,
        ..Default::default()
    };
    let silent = sync_buffer(&model, &options, &vec![0.0; 48_000], 48_000, 1, "quiet").unwrap();
    assert_eq!(silent.track.cues.len(), 1);
    assert_eq!(silent.track.cues[0].shape, "X");
    assert_eq!(silent.track.duration, 1.0);
    assert!(silent.audio.warnings[0].starts_with("quiet: the audio is silent"));

    let nan = sync_buffer(&model, &options, &[0.0, f32::NAN], 16_000, 1, "buf").unwrap_err();
    assert!(nan.to_string().starts_with("buf: sample 1"), "{nan}");
    let odd = sync_buffer(&model, &options, &[0.0; 3], 16_000, 2, "buf").unwrap_err();
    assert!(
        odd.to_string()
            .contains("not a whole number of frames of 2 channels"),
        "{odd}"
    );
    let empty = sync_buffer(&model, &options, &[], 16_000, 1, "buf").unwrap_err();
    assert!(empty.to_string().contains("no audio samples"), "{empty}");
    let fps = SyncOptions {
        fps: Fps::from(23),
        ..Default::default()
    };
    let refused = sync_buffer(&model, &fps, &[0.0; 16], 16_000, 1, "buf").unwrap_err();
    assert!(matches!(refused, SyncError::Engine(_)), "{refused}");

    assert_eq!(first_bad_sample(&[0.0, 0.5, -1.0]), None);
    assert_eq!(first_bad_sample(&[0.0, 2000.0]), Some((1, 2000.0)));
}

#[test]
fn model_files_are_loaded_or_refused_by_name() {
    let file = load_model(Some(&fixture("../models/default.safetensors"))).unwrap();
    assert_eq!(file.latency_ms(), builtin_model().unwrap().latency_ms());
    let missing = load_model(Some(Path::new("no/model.safetensors"))).unwrap_err();
    assert!(
        missing
            .to_string()
            .starts_with("cannot read model file no/model.safetensors: "),
        "{missing}"
    );
    let not_a_model = load_model(Some(&fixture("librivox/austen-0870.flac"))).unwrap_err();
    assert!(
        not_a_model
            .to_string()
            .contains("austen-0870.flac is not a usable model file: "),
        "{not_a_model}"
    );
}
