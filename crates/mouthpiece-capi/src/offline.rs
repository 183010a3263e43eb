//! Whole files: decoding, lip-syncing a file into cue-file text, and cue files from streamed
//! events.

use std::ffi::{c_char, CStr, CString};
use std::path::Path;

use mouthpiece_core::{Viseme, VisemeSet};
use mouthpiece_io::audio::load_audio;
use mouthpiece_io::cues::{cues_to_string, CueFormat, CueTrack, WriteOptions};
use mouthpiece_sync::{
    decode_file, load_phone_models, script_from_utf8, sync_file, sync_recognised, sync_transcript,
    sync_transcript_recognised, CueStarts, Decoded, Dialog, Recogniser, Script, SyncError,
    SyncOptions, Transcribed,
};

use crate::model::{builtin, MpModel};
use crate::status::{
    guard, infallible, non_null, non_null_mut, utf8, write_out, Failure, MpStatus,
};
use crate::{frame_rate, viseme_set, MpEvent};

/// A cue file format, byte-compatible with Rhubarb Lip Sync 1.14. Functions take it as a
/// `uint32_t`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MpCueFormat {
    /// `start<TAB>shape` lines, then the end time with the rest shape.
    Tsv = 0,
    /// Rhubarb's JSON.
    Json = 1,
    /// Rhubarb's XML.
    Xml = 2,
    /// Moho / OpenToonz switch data, frames at the fps given.
    Dat = 3,
}

/// The format an `MpCueFormat` value names.
fn cue_format(format: u32) -> Result<CueFormat, Failure> {
    [
        (MpCueFormat::Tsv, CueFormat::Tsv),
        (MpCueFormat::Json, CueFormat::Json),
        (MpCueFormat::Xml, CueFormat::Xml),
        (MpCueFormat::Dat, CueFormat::Dat),
    ]
    .into_iter()
    .find(|&(c, _)| c as u32 == format)
    .map(|(_, format)| format)
    .ok_or_else(|| {
        Failure::new(
            MpStatus::InvalidArgument,
            format!("cue format {format} is not an MpCueFormat (0 to 3)"),
        )
    })
}

/// Decoded audio: mono samples at 16 kHz. Free with mp_audio_free.
#[repr(C)]
#[derive(Debug)]
pub struct MpAudio {
    /// `len` samples, nominally in [-1, 1].
    pub samples: *mut f32,
    /// The number of samples.
    pub len: usize,
    /// Always 16000.
    pub sample_rate: u32,
    /// The clip's duration in seconds.
    pub duration: f64,
}

/// Decodes the audio file at `path` (WAV, FLAC, MP3, Ogg Vorbis; any rate and channel count)
/// to 16 kHz mono into `*out`, as `mouthpiece sync` decodes it. A truncated or damaged file
/// is refused.
#[no_mangle]
pub extern "C" fn mp_audio_load(path: *const c_char, out: *mut MpAudio) -> MpStatus {
    guard(|| {
        let path = utf8(path, "path")?;
        let audio = load_audio(Path::new(path)).map_err(|e| Failure::new(MpStatus::Audio, e))?;
        if audio.incomplete {
            return Err(Failure::new(MpStatus::Audio, audio.warnings.join("; ")));
        }
        let samples = Box::into_raw(audio.samples.into_boxed_slice());
        write_out(
            out,
            "out",
            MpAudio {
                len: samples.len(),
                samples: samples.cast(),
                sample_rate: audio.sample_rate,
                duration: audio.duration_s,
            },
        )
    })
}

/// Frees the samples of audio from mp_audio_load and zeroes it (NULL or freed audio is ignored).
#[no_mangle]
pub extern "C" fn mp_audio_free(audio: *mut MpAudio) {
    // SAFETY: NULL or audio filled by mp_audio_load.
    let Some(audio) = (unsafe { audio.as_mut() }) else {
        return;
    };
    if !audio.samples.is_null() {
        let slice = std::ptr::slice_from_raw_parts_mut(audio.samples, audio.len);
        // SAFETY: the boxed slice made by mp_audio_load, freed once (the pointer is cleared).
        drop(unsafe { Box::from_raw(slice) });
    }
    audio.samples = std::ptr::null_mut();
    audio.len = 0;
}

/// Lip-syncs the audio file at `path` and writes the cue file `mouthpiece sync` writes for it
/// (`--fps fps --set set -f format`; `set` is an MpVisemeSet, `format` an MpCueFormat) into
/// `*out`, a NUL-terminated string to free with mp_string_free. `model` NULL runs the built-in
/// model.
#[no_mangle]
pub extern "C" fn mp_sync_file(
    model: *const MpModel,
    path: *const c_char,
    fps: u32,
    set: u32,
    format: u32,
    out: *mut *mut c_char,
) -> MpStatus {
    let no_dialog = std::ptr::null();
    let no_warnings = std::ptr::null_mut();
    mp_sync_file_dialog(model, path, no_dialog, fps, set, format, out, no_warnings)
}

/// mp_sync_file in transcript mode: `dialog` is the text of the clip's script (UTF-8,
/// NUL-terminated; NULL: none, which is mp_sync_file), aligned with the built-in phone models
/// as `mouthpiece sync --dialog` aligns it. The mouths follow the script's phones where the
/// audio fits them and come from `model` elsewhere (everywhere, when the script does not fit
/// the audio at all). A script that is not UTF-8 fails with MP_STATUS_SCRIPT. `warnings` NULL
/// ignores the warnings; otherwise `*warnings` is a string to free with mp_string_free: the
/// decoder's and the script's warnings (words guessed, stretches that did not fit the script),
/// one a line, "" when there are none. Whole frame rates only, as for every function here.
#[no_mangle]
#[allow(clippy::too_many_arguments)] // a C signature: the options are its arguments
pub extern "C" fn mp_sync_file_dialog(
    model: *const MpModel,
    path: *const c_char,
    dialog: *const c_char,
    fps: u32,
    set: u32,
    format: u32,
    out: *mut *mut c_char,
    warnings: *mut *mut c_char,
) -> MpStatus {
    guard(|| {
        let request = Request::read(path, dialog, fps, set, format)?;
        let options = &request.options;
        // SAFETY: NULL or a model from this library.
        let builtin_model;
        let model = match unsafe { model.as_ref() } {
            Some(model) => &model.0,
            None => {
                builtin_model = builtin()?;
                &builtin_model
            }
        };
        let (track, notes) = match &request.script {
            None => {
                let synced = sync_file(model, request.path, options).map_err(audio_failure)?;
                (synced.track, synced.audio.warnings)
            }
            Some(script) => {
                let phone_models = builtin_phones()?;
                let dialog = Dialog {
                    script,
                    phone_models: &phone_models,
                };
                let decoded = decode_file(request.path, options).map_err(audio_failure)?;
                let transcribed = sync_transcript(model, dialog, &decoded, options)
                    .map_err(transcript_failure)?;
                with_notes(&decoded, transcribed)
            }
        };
        request.write(&track, notes, out, warnings)
    })
}

/// mp_sync_file_dialog by phone recognition, `mouthpiece sync`'s default for files: the
/// built-in phone models hear the phones, which the rule animator animates, and where a script
/// is given (`dialog`, NULL for none) its phones replace them wherever the audio fits it. The
/// cue file is the one `mouthpiece sync` (with `--dialog`) writes; the arguments and
/// `warnings` are mp_sync_file_dialog's.
#[no_mangle]
pub extern "C" fn mp_sync_file_recognised(
    path: *const c_char,
    dialog: *const c_char,
    fps: u32,
    set: u32,
    format: u32,
    out: *mut *mut c_char,
    warnings: *mut *mut c_char,
) -> MpStatus {
    guard(|| {
        let request = Request::read(path, dialog, fps, set, format)?;
        let options = &request.options;
        let recogniser = Recogniser::new(builtin_phones()?);
        let decoded = decode_file(request.path, options).map_err(audio_failure)?;
        let (track, notes) = match &request.script {
            None => {
                let heard =
                    sync_recognised(&recogniser, &decoded, options).map_err(transcript_failure)?;
                (heard.track, decoded.audio.warnings.clone())
            }
            Some(script) => {
                let transcribed =
                    sync_transcript_recognised(&recogniser, script, &decoded, options)
                        .map_err(transcript_failure)?;
                with_notes(&decoded, transcribed)
            }
        };
        request.write(&track, notes, out, warnings)
    })
}

/// What a whole-file call asks for: the file, its script, the options and the format.
struct Request<'a> {
    path: &'a Path,
    script: Option<Script>,
    options: SyncOptions,
    format: CueFormat,
    fps: u32,
}

impl<'a> Request<'a> {
    /// Reads a whole-file call's arguments; a script that is not UTF-8 is MP_STATUS_SCRIPT.
    fn read(
        path: *const c_char,
        dialog: *const c_char,
        fps: u32,
        set: u32,
        format: u32,
    ) -> Result<Request<'a>, Failure> {
        let path = Path::new(utf8(path, "path")?);
        let format = cue_format(format)?;
        let options = SyncOptions {
            fps: frame_rate(fps),
            set: viseme_set(set)?,
            allow_incomplete: false,
        };
        let script = match dialog.is_null() {
            true => None,
            // SAFETY: the caller passes a NUL-terminated string.
            false => Some(
                script_from_utf8(unsafe { CStr::from_ptr(dialog) }.to_bytes(), "dialog")
                    .map_err(|e| Failure::new(MpStatus::Script, e))?,
            ),
        };
        Ok(Request {
            path,
            script,
            options,
            format,
            fps,
        })
    }

    /// Writes the cue file into `*out` and, unless `warnings` is NULL, the notes one a line
    /// into `*warnings`.
    fn write(
        &self,
        track: &CueTrack,
        notes: Vec<String>,
        out: *mut *mut c_char,
        warnings: *mut *mut c_char,
    ) -> Result<(), Failure> {
        let text = write_track(track, self.options.set, self.format, self.fps)?;
        write_out(out, "out", text.into_raw())?;
        match warnings.is_null() {
            true => Ok(()),
            false => {
                // No NUL inside: the library's messages are text.
                let lines = CString::new(notes.join("\n").replace('\0', " ")).unwrap_or_default();
                write_out(warnings, "warnings", lines.into_raw())
            }
        }
    }
}

/// The track, with the decoder's warnings and then the script's (words guessed, stretches
/// that did not fit).
fn with_notes(decoded: &Decoded, transcribed: Transcribed) -> (CueTrack, Vec<String>) {
    let mut notes = decoded.audio.warnings.clone();
    notes.extend(mouthpiece_sync::warnings(
        &transcribed.alignment,
        "dialog",
        &decoded.sound_file,
    ));
    (transcribed.track, notes)
}

/// The built-in phone models.
fn builtin_phones() -> Result<Vec<mouthpiece_core::Model>, Failure> {
    load_phone_models(&[]).map_err(|e| Failure::new(MpStatus::Model, e))
}

fn audio_failure(e: SyncError) -> Failure {
    Failure::new(MpStatus::Audio, e)
}

/// The status of a transcript-mode failure: the phone model's, the engine's at a frame rate
/// transcript mode does not animate, else the audio's.
fn transcript_failure(e: SyncError) -> Failure {
    let status = match &e {
        SyncError::PhoneModel { .. } => MpStatus::Model,
        SyncError::TranscriptFps(_) | SyncError::Engine(_) => MpStatus::Engine,
        _ => MpStatus::Audio,
    };
    Failure::new(status, e)
}

/// Frees a string from this library (NULL is ignored).
#[no_mangle]
pub extern "C" fn mp_string_free(text: *mut c_char) {
    if !text.is_null() {
        // SAFETY: a string from CString::into_raw in this module, freed once.
        drop(unsafe { CString::from_raw(text) });
    }
}

/// Gathers streamed events into cues (opaque), for writing a cue file of a stream.
pub struct MpTrack {
    set: VisemeSet,
    starts: CueStarts,
}

/// A new, empty track naming shapes in chart `set` (an MpVisemeSet). Free it with
/// mp_track_free.
#[no_mangle]
pub extern "C" fn mp_track_new(set: u32, out: *mut *mut MpTrack) -> MpStatus {
    guard(|| {
        let set = viseme_set(set)?;
        let track = MpTrack {
            set,
            starts: CueStarts::new(set),
        };
        write_out(out, "out", Box::into_raw(Box::new(track)))
    })
}

/// Adds the frame `event` (events in order, as mp_engine_pull returns them).
#[no_mangle]
pub extern "C" fn mp_track_push(track: *mut MpTrack, event: *const MpEvent) -> MpStatus {
    guard(|| {
        let track = non_null_mut(track, "track")?;
        let event = non_null(event, "event")?;
        let viseme = Viseme::from_index(event.viseme as usize).ok_or_else(|| {
            Failure::new(
                MpStatus::InvalidArgument,
                format!("viseme {} is not a viseme id", event.viseme),
            )
        })?;
        track.starts.push(&mouthpiece_core::VisemeEvent {
            frame: event.frame,
            time: event.time,
            viseme,
            probabilities: &event.probabilities,
        });
        Ok(())
    })
}

/// Writes the track's cues, for a clip of `duration` seconds called `sound_file` (UTF-8, may be
/// NULL; JSON and XML record it), as a cue file in `format` (an MpCueFormat; DAT at `fps`) into
/// `*out`, a
/// string to free with mp_string_free. For a stream that ran through an engine at `fps`, this
/// is what `mouthpiece sync` writes for the same audio, except for audio under -60 dBFS
/// throughout, which `mouthpiece sync` (and mp_sync_file) write as one rest cue.
#[no_mangle]
pub extern "C" fn mp_track_write(
    track: *const MpTrack,
    duration: f64,
    sound_file: *const c_char,
    format: u32,
    fps: u32,
    out: *mut *mut c_char,
) -> MpStatus {
    guard(|| {
        let track = non_null(track, "track")?;
        let format = cue_format(format)?;
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(Failure::new(
                MpStatus::InvalidArgument,
                format!("duration {duration} is not a length in seconds"),
            ));
        }
        let sound_file = match sound_file.is_null() {
            true => "",
            false => utf8(sound_file, "sound_file")?,
        };
        let starts = track.starts.clone().into_starts();
        let cues = CueTrack::from_starts(sound_file, duration, starts);
        let text = write_track(&cues, track.set, format, fps)?;
        write_out(out, "out", text.into_raw())
    })
}

/// Frees a track (NULL is ignored).
#[no_mangle]
pub extern "C" fn mp_track_free(track: *mut MpTrack) {
    if !track.is_null() {
        // SAFETY: `track` came from mp_track_new and is freed once.
        infallible((), || drop(unsafe { Box::from_raw(track) }));
    }
}

pub(crate) fn write_track(
    track: &CueTrack,
    set: VisemeSet,
    format: CueFormat,
    fps: u32,
) -> Result<CString, Failure> {
    let options = WriteOptions {
        dat_fps: frame_rate(fps),
        dat_preston_blair: false,
        rest_shape: set.shape(Viseme::REST),
    };
    let text =
        cues_to_string(track, format, &options).map_err(|e| Failure::new(MpStatus::Cues, e))?;
    CString::new(text).map_err(|e| Failure::new(MpStatus::Cues, e))
}
