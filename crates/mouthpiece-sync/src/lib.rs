//! # mouthpiece-sync
//!
//! Offline lip sync as a library: what `mouthpiece sync`, the C library (`mouthpiece-capi`) and
//! the Python package (`bindings/python`) all run, so that they give the same cues for the same
//! file.
//!
//! - [`model`]: the model to run, the one built into the library or a model file.
//! - [`pipeline`]: audio (a file, a decoder's blocks or a buffer) through the engine into a
//!   [`CueTrack`](mouthpiece_io::CueTrack) in a chosen mouth chart; or decoded whole
//!   ([`decode_stream`] → [`Decoded`]) for work that reads all of it first, as transcript mode
//!   does, then lip-synced with [`sync_frames`] and [`Decoded::track`].
//! - [`recognition`]: lip sync by phone recognition, the default for files
//!   ([`sync_recognised`]): the phones the phone models hear, rule-animated.
//! - [`transcript`]: transcript mode, a decoded clip and its script ([`sync_transcript`]): the
//!   script's phones where the audio fits them, the audio-only model over the stretches that
//!   fall back.
//!
//! Nothing here prints: warnings come back as data ([`Synced::audio`]'s `warnings`), errors as
//! [`SyncError`], each naming the file.

pub mod model;
pub mod pipeline;
pub mod recognition;
pub mod transcript;

pub use model::{
    builtin_model, load_file_engine, load_model, load_phone_models, read_model_file, FileEngine,
    ModelSourceError,
};
/// The parsed script transcript mode aligns ([`read_script`], [`script_from_utf8`]).
pub use mouthpiece_align::Script;
pub use pipeline::{
    decode_buffer, decode_file, decode_stream, first_bad_sample, frame_cue_starts, sync_buffer,
    sync_file, sync_frames, sync_stream, CueStarts, Decoded, SyncError, SyncOptions, Synced,
};
pub use recognition::{
    recognise_frames, sync_recognised, Recogniser, RECOGNITION_CLOSED_LIPS_BIAS,
};
pub use transcript::{
    read_script, recognise_phones, script_from_utf8, sync_transcript, sync_transcript_recognised,
    sync_transcript_with, warnings, Dialog, Transcribed, FALLBACK_MARGIN_S,
};
