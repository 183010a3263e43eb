//! The C API called as C calls it: status codes, messages, ownership. The example program and
//! its comparison with `mouthpiece sync` are in tools/test-bindings.sh.

use std::ffi::{CStr, CString};
use std::ptr::null_mut;

use crate::engine::*;
use crate::model::*;
use crate::offline::*;
use crate::*;

/// Checks that a call returned `expected` and left a last error that says `message`.
fn assert_refused(status: MpStatus, expected: MpStatus, message: &str) {
    assert_eq!(status, expected);
    assert!(last_error().contains(message), "{}", last_error());
}

fn last_error() -> String {
    // SAFETY: mp_last_error returns a NUL-terminated string.
    unsafe { CStr::from_ptr(mp_last_error()) }
        .to_string_lossy()
        .into_owned()
}

fn engine(rate: u32) -> *mut MpEngine {
    let mut engine = null_mut();
    assert_eq!(
        mp_engine_new(std::ptr::null(), rate, 24, &mut engine),
        MpStatus::Ok
    );
    engine
}

/// A vowel-like tone with pauses, so that the visemes change.
fn speechy(rate: u32, seconds: f32) -> Vec<f32> {
    let n = (rate as f32 * seconds) as usize;
    (0..n)
        .map(|i| {
            let t = i as f32 / rate as f32;
            let on = (t * 3.0).fract() < 0.6;
            if on {
                0.3 * (t * 2.0 * std::f32::consts::PI * 220.0).sin()
                    * (1.0 + (t * 2.0 * std::f32::consts::PI * 5.0).sin())
            } else {
                0.0
            }
        })
        .collect()
}

fn pull_all(engine: *mut MpEngine) -> Vec<MpEvent> {
    let mut out = Vec::new();
    let mut buf = [MpEvent {
        frame: 0,
        time: 0.0,
        viseme: 0,
        probabilities: [0.0; MP_NUM_VISEMES],
    }; 7];
    loop {
        let n = mp_engine_pull(engine, buf.as_mut_ptr(), buf.len());
        if n == 0 {
            return out;
        }
        out.extend_from_slice(&buf[..n]);
    }
}

#[test]
fn i16_and_f32_pushes_give_the_same_events_at_any_rate() {
    for rate in [16_000, 44_100] {
        let pcm: Vec<i16> = speechy(rate, 2.0)
            .iter()
            .map(|&x| (x * 32767.0) as i16)
            .collect();
        let floats: Vec<f32> = pcm.iter().map(|&s| f32::from(s) / 32768.0).collect();
        let (a, b) = (engine(rate), engine(rate));
        for ints in pcm.chunks(rate as usize / 100) {
            assert_eq!(
                mp_engine_push_i16(a, ints.as_ptr(), ints.len()),
                MpStatus::Ok
            );
        }
        for fl in floats.chunks(333) {
            assert_eq!(mp_engine_push_f32(b, fl.as_ptr(), fl.len()), MpStatus::Ok);
        }
        assert_eq!(mp_engine_finish(a), MpStatus::Ok);
        assert_eq!(mp_engine_finish(b), MpStatus::Ok);
        assert_eq!(mp_engine_pending(a), 48, "2 s at 24 fps");
        let (ea, eb) = (pull_all(a), pull_all(b));
        assert_eq!(ea, eb);
        assert_eq!(ea.len(), 48);
        assert!(ea.windows(2).all(|w| w[1].frame == w[0].frame + 1));
        assert!(mp_engine_latency_ms(a) >= 122.5);
        mp_engine_free(a);
        mp_engine_free(b);
    }
}

#[test]
fn a_model_with_closed_lips_is_a_new_model_and_bad_biases_are_refused() {
    let mut builtin = null_mut();
    assert_eq!(mp_model_builtin(&mut builtin), MpStatus::Ok);
    let mut raised = null_mut();
    assert_eq!(
        mp_model_with_closed_lips(builtin, 3.0, &mut raised),
        MpStatus::Ok
    );
    // SAFETY: both came from this library and are not freed yet.
    let (plain, more) = unsafe { (&(*builtin).0, &(*raised).0) };
    assert_eq!(more.metadata().closed_lips_bias, 3.0);
    assert_ne!(plain.metadata().closed_lips_bias, 3.0);
    let mut out = null_mut();
    for bad in [9.0, f32::NAN] {
        assert_refused(
            mp_model_with_closed_lips(builtin, bad, &mut out),
            MpStatus::InvalidArgument,
            "closed_lips_bias",
        );
    }
    assert_refused(
        mp_model_with_closed_lips(std::ptr::null(), 1.0, &mut out),
        MpStatus::InvalidArgument,
        "model is NULL",
    );
    assert!(out.is_null());
    mp_model_free(raised);
    mp_model_free(builtin);
}

#[test]
fn bad_arguments_are_statuses_with_messages() {
    let e = engine(16_000);
    let bad = [0.0, f32::NAN, 0.0];
    assert_refused(
        mp_engine_push_f32(e, bad.as_ptr(), bad.len()),
        MpStatus::InvalidArgument,
        "sample 1 of the pushed buffer is NaN",
    );
    assert_eq!(
        mp_engine_push_f32(e, std::ptr::null(), 5),
        MpStatus::InvalidArgument
    );
    assert_eq!(last_error(), "samples is NULL");
    assert_eq!(mp_engine_push_f32(e, std::ptr::null(), 0), MpStatus::Ok);
    assert_eq!(
        mp_engine_push_f32(null_mut(), bad.as_ptr(), 1),
        MpStatus::InvalidArgument
    );
    mp_engine_free(e);

    let mut out = null_mut();
    assert_refused(
        mp_engine_new(std::ptr::null(), 16_000, 23, &mut out),
        MpStatus::Engine,
        "unsupported output frame rate 23",
    );
    assert_eq!(
        mp_engine_new(std::ptr::null(), 1, 24, &mut out),
        MpStatus::Engine
    );
    assert!(out.is_null());
    assert_refused(
        mp_track_new(9, &mut null_mut()),
        MpStatus::InvalidArgument,
        "viseme set 9",
    );
    assert!(mp_viseme_name(12, 0).is_null());
    assert!(mp_viseme_name(0, 3).is_null());

    let missing = CString::new("no/such/clip.wav").unwrap();
    let mut model = null_mut();
    assert_eq!(mp_model_load(missing.as_ptr(), &mut model), MpStatus::Model);
    assert!(last_error().starts_with("cannot read model file no/such/clip.wav"));
    let mut audio = MpAudio {
        samples: null_mut(),
        len: 0,
        sample_rate: 0,
        duration: 0.0,
    };
    assert_eq!(mp_audio_load(missing.as_ptr(), &mut audio), MpStatus::Audio);
    assert_eq!(last_error(), "no/such/clip.wav: file not found");
    let mut text = null_mut();
    assert_refused(
        mp_sync_file(std::ptr::null(), missing.as_ptr(), 24, 0, 4, &mut text),
        MpStatus::InvalidArgument,
        "cue format 4",
    );
    mp_audio_free(&mut audio);
}

#[test]
fn names_follow_the_charts() {
    let name = |v, set| {
        unsafe { CStr::from_ptr(mp_viseme_name(v, set)) }
            .to_str()
            .unwrap()
    };
    assert_eq!(name(0, MpVisemeSet::Ch12 as u32), "Neutral");
    assert_eq!(name(0, MpVisemeSet::Rhubarb as u32), "X");
    assert_eq!(name(6, MpVisemeSet::Rhubarb as u32), "A");
    let version = unsafe { CStr::from_ptr(mp_version()) }.to_str().unwrap();
    assert_eq!(version, env!("CARGO_PKG_VERSION"));
}

#[test]
fn a_streamed_track_writes_the_cue_file_of_the_offline_pipeline() {
    let samples = speechy(16_000, 3.0);
    let e = engine(16_000);
    let mut track = null_mut();
    assert_eq!(
        mp_track_new(MpVisemeSet::Rhubarb as u32, &mut track),
        MpStatus::Ok
    );
    for block in samples.chunks(160) {
        assert_eq!(
            mp_engine_push_f32(e, block.as_ptr(), block.len()),
            MpStatus::Ok
        );
    }
    assert_eq!(mp_engine_finish(e), MpStatus::Ok);
    for event in pull_all(e) {
        assert_eq!(mp_track_push(track, &event), MpStatus::Ok);
    }
    let mut text = null_mut();
    let name = CString::new("tone.wav").unwrap();
    assert_eq!(
        mp_track_write(
            track,
            3.0,
            name.as_ptr(),
            MpCueFormat::Json as u32,
            24,
            &mut text
        ),
        MpStatus::Ok
    );
    let streamed = unsafe { CStr::from_ptr(text) }
        .to_str()
        .unwrap()
        .to_string();
    mp_string_free(text);
    mp_track_free(track);
    mp_engine_free(e);

    let model = mouthpiece_sync::builtin_model().unwrap();
    let options = mouthpiece_sync::SyncOptions {
        set: mouthpiece_core::VisemeSet::Rhubarb,
        ..Default::default()
    };
    let synced =
        mouthpiece_sync::sync_buffer(&model, &options, &samples, 16_000, 1, "tone.wav").unwrap();
    let write = mouthpiece_io::cues::WriteOptions::default();
    let offline =
        mouthpiece_io::cues::cues_to_string(&synced.track, mouthpiece_io::CueFormat::Json, &write)
            .unwrap();
    assert_eq!(streamed, offline);
    assert!(streamed.matches("\"value\"").count() > 3, "{streamed}");
}

/// The text of `*text`, freed.
fn take_string(text: *mut std::ffi::c_char) -> String {
    // SAFETY: a string from this library, freed once below.
    let owned = unsafe { CStr::from_ptr(text) }
        .to_str()
        .unwrap()
        .to_string();
    mp_string_free(text);
    owned
}

#[test]
fn a_script_gives_transcript_mode_and_its_warnings() {
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/librivox");
    let clip = CString::new(fixtures.join("austen-0870.flac").to_str().unwrap()).unwrap();
    let script = std::fs::read_to_string(fixtures.join("austen-0870.txt")).unwrap();
    let dialog = CString::new(script).unwrap();
    let (ch12, tsv) = (MpVisemeSet::Ch12 as u32, MpCueFormat::Tsv as u32);
    let sync = |dialog: *const std::ffi::c_char| {
        let (mut text, mut warnings) = (null_mut(), null_mut());
        let status = mp_sync_file_dialog(
            std::ptr::null(),
            clip.as_ptr(),
            dialog,
            24,
            ch12,
            tsv,
            &mut text,
            &mut warnings,
        );
        assert_eq!(status, MpStatus::Ok, "{}", last_error());
        (take_string(text), take_string(warnings))
    };
    let mut audio_only = null_mut();
    assert_eq!(
        mp_sync_file(
            std::ptr::null(),
            clip.as_ptr(),
            24,
            ch12,
            tsv,
            &mut audio_only
        ),
        MpStatus::Ok
    );
    let audio_only = take_string(audio_only);
    // NULL is no script: mp_sync_file's cues, no warnings.
    assert_eq!(sync(std::ptr::null()), (audio_only.clone(), String::new()));
    // The clip's own script: other cues.
    let (cues, _) = sync(dialog.as_ptr());
    assert_ne!(cues, audio_only);
    // A word the speaker did not say: the stretch that falls back is named, one a line.
    let ad_lib = fixtures.join("../dialog/austen-0870-ad-lib.txt");
    let with_ad_lib = CString::new(std::fs::read_to_string(ad_lib).unwrap()).unwrap();
    let (_, warnings) = sync(with_ad_lib.as_ptr());
    assert!(
        warnings
            .lines()
            .all(|l| l.starts_with("austen-0870.flac: ")),
        "{warnings}"
    );
    assert!(
        warnings.contains("does not fit the script") && warnings.contains("banana"),
        "{warnings}"
    );
    // Another language's script is refused whole: the audio-only cues, and a warning.
    let wrong = CString::new("Guten Morgen, wie geht es dir heute? Ich bin müde.").unwrap();
    let (cues, warnings) = sync(wrong.as_ptr());
    assert_eq!(cues, audio_only);
    assert!(warnings.contains("does not match this audio"), "{warnings}");
    // Not UTF-8: refused, by name.
    let latin1 = CString::new(b"caf\xe9".to_vec()).unwrap();
    let mut text = null_mut();
    assert_refused(
        mp_sync_file_dialog(
            std::ptr::null(),
            clip.as_ptr(),
            latin1.as_ptr(),
            24,
            ch12,
            tsv,
            &mut text,
            null_mut(),
        ),
        MpStatus::Script,
        "dialog: the script is not UTF-8 text (byte 3 is not)",
    );
    assert!(text.is_null());
}

#[test]
fn recognition_gives_the_library_s_recognised_cues_with_and_without_a_script() {
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/librivox");
    let path = fixtures.join("austen-0870.flac");
    let clip = CString::new(path.to_str().unwrap()).unwrap();
    let (ch12, tsv) = (MpVisemeSet::Ch12 as u32, MpCueFormat::Tsv as u32);
    let sync = |dialog: *const std::ffi::c_char| {
        let (mut text, mut warnings) = (null_mut(), null_mut());
        let status = mp_sync_file_recognised(
            clip.as_ptr(),
            dialog,
            24,
            ch12,
            tsv,
            &mut text,
            &mut warnings,
        );
        assert_eq!(status, MpStatus::Ok, "{}", last_error());
        (take_string(text), take_string(warnings))
    };
    let options = mouthpiece_sync::SyncOptions::default();
    let recogniser =
        mouthpiece_sync::Recogniser::new(mouthpiece_sync::load_phone_models(&[]).unwrap());
    let decoded = mouthpiece_sync::decode_file(&path, &options).unwrap();
    let heard = mouthpiece_sync::sync_recognised(&recogniser, &decoded, &options).unwrap();
    let expected = write_track(
        &heard.track,
        options.set,
        mouthpiece_io::cues::CueFormat::Tsv,
        24,
    );
    let expected = expected.ok().unwrap();
    assert_eq!(
        sync(std::ptr::null()),
        (expected.into_string().unwrap(), String::new())
    );
    // Another language's script is refused whole: recognition's cues, and a warning.
    let wrong = CString::new("Guten Morgen, wie geht es dir heute? Ich bin müde.").unwrap();
    let (cues, warnings) = sync(wrong.as_ptr());
    assert_eq!(cues, sync(std::ptr::null()).0);
    assert!(warnings.contains("does not match this audio"), "{warnings}");
}
