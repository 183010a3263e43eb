//! Phone recognition, the default for files, through the library: the rule animator's
//! mouths of the phones heard, at every frame rate; in transcript mode the stretches that fall
//! back take them, and a script refused whole gives them byte for byte; closures rise with the
//! closed-lips bias.

mod common;

use common::{decoded, script_of};
use mouthpiece_align::Script;
use mouthpiece_core::{Fps, Viseme};
use mouthpiece_sync::{
    builtin_model, load_phone_models, recognise_frames, sync_recognised, sync_transcript,
    sync_transcript_recognised, Dialog, Recogniser, SyncOptions, RECOGNITION_CLOSED_LIPS_BIAS,
};

fn recogniser() -> Recogniser {
    Recogniser::new(load_phone_models(&[]).unwrap())
}

#[test]
fn recognition_animates_the_phones_heard_at_every_rate() {
    let phones = recogniser();
    let clip = decoded("austen-0880");
    for fps in [Fps::from(24), Fps::ntsc(30), Fps::from(60)] {
        let options = SyncOptions {
            fps,
            ..SyncOptions::default()
        };
        let heard = sync_recognised(&phones, &clip, &options).unwrap();
        assert_eq!(heard.frames.len(), clip.frame_count(fps), "{fps}");
        assert!(heard.alignment.words.is_empty());
        assert!(heard.alignment.phones.len() > 20, "{fps}");
        let shown = |v: Viseme| heard.frames.iter().filter(|&&f| f == v).count();
        assert!(shown(Viseme::REST) < heard.frames.len() / 2, "{fps}");
        assert!(shown(Viseme::M) > 0, "{fps}: the clip has closed lips");
        assert_eq!(heard, sync_recognised(&phones, &clip, &options).unwrap());
        let frames = recognise_frames(&phones, &clip.samples, "austen-0880.flac", fps).unwrap();
        assert_eq!(frames, heard.frames);
    }
}

#[test]
fn closures_rise_with_the_bias() {
    let clip = decoded("austen-0890");
    let shown = |bias: f32| {
        let recogniser = Recogniser {
            closed_lips_bias: bias,
            ..recogniser()
        };
        let heard = sync_recognised(&recogniser, &clip, &SyncOptions::default()).unwrap();
        heard.frames.iter().filter(|&&v| v == Viseme::M).count()
    };
    assert_eq!(recogniser().closed_lips_bias, RECOGNITION_CLOSED_LIPS_BIAS);
    let (none, default, more) = (shown(0.0), shown(RECOGNITION_CLOSED_LIPS_BIAS), shown(4.0));
    assert!(none <= default && default < more, "{none} {default} {more}");
}

#[test]
fn a_script_refused_whole_gives_the_recognised_cues() {
    let phones = recogniser();
    let clip = decoded("austen-0870");
    let options = SyncOptions::default();
    let heard = sync_recognised(&phones, &clip, &options).unwrap();
    for script in [script_of("austen-0930"), Script::parse(" \n")] {
        let t = sync_transcript_recognised(&phones, &script, &clip, &options).unwrap();
        assert!(!t.alignment.fallback.is_empty(), "{:?}", t.alignment.notes);
        assert_eq!(t.frames, heard.frames);
        assert_eq!(t.track, heard.track);
    }
}

#[test]
fn a_script_that_fits_needs_no_fallback_engine() {
    let phones = recogniser();
    let live = builtin_model().unwrap();
    let clip = decoded("austen-0880");
    let script = script_of("austen-0880");
    let dialog = Dialog {
        script: &script,
        phone_models: &phones.phone_models,
    };
    let options = SyncOptions::default();
    let recognised = sync_transcript_recognised(&phones, &script, &clip, &options).unwrap();
    assert!(recognised.alignment.fallback.is_empty());
    assert_eq!(
        recognised,
        sync_transcript(&live, dialog, &clip, &options).unwrap()
    );
}

#[test]
fn transcript_mode_with_recognition_refuses_rates_that_are_not_whole() {
    let clip = decoded("austen-0880");
    let options = SyncOptions {
        fps: Fps::ntsc(30),
        ..SyncOptions::default()
    };
    let err = sync_transcript_recognised(&recogniser(), &script_of("austen-0880"), &clip, &options)
        .unwrap_err();
    assert!(err.to_string().contains("whole frame rates"), "{err}");
}
