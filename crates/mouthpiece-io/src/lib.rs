//! Audio decoding, cue files and label files for Mouthpiece.
//!
//! - [`audio`]: any supported audio file to 16 kHz mono `f32`, with checks for the inputs that
//!   would silently produce a bad animation (NaN, silence, clipping, truncation).
//! - [`cues`]: mouth-cue tracks and their files, written byte-compatible with Rhubarb Lip Sync
//!   1.14 (TSV, JSON, XML, Moho switch DAT) and read back.
//! - [`labels`]: time-aligned labels from other tools (Praat TextGrid, Papagayo `.pgo`).
//!
//! Cue files carry shape *names*; checking them against a chart is left to the caller
//! ([`cues::validate_shapes`]), so this crate reads files of any mouth chart.

pub mod audio;
pub mod corpus;
pub mod cues;
pub mod labels;

pub use audio::{
    decode_audio, load_audio, stream_audio, stream_samples, Audio, AudioError, AudioInfo,
};
pub use cues::{
    read_cues, read_cues_file, sample_at_frames, validate_shapes, write_cues, Cue, CueError,
    CueFormat, CueTrack, ReadOptions, WriteOptions,
};
pub use labels::{read_pgo, read_textgrid, LabelError, Papagayo, TextGrid};
