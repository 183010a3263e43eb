//! # libmouthpiece
//!
//! Mouthpiece's lip sync behind a C ABI, for hosts that are not Rust: game engines (a Godot
//! GDExtension, a Unity native plugin), C and C++ programs, anything with a C FFI. The header,
//! `include/mouthpiece.h`, is generated from this crate by cbindgen and checked in
//! (`tests/header.rs` fails when it is stale).
//!
//! - [`model`]: load a model file or the built-in model ([`MpModel`]).
//! - [`engine`]: a streaming engine ([`MpEngine`]): push `f32` or `i16` samples at any rate,
//!   pull [`MpEvent`]s (one per output frame), finish, latency.
//! - [`offline`]: decode a file, lip-sync a whole file into cue-file text as `mouthpiece sync`
//!   writes it, and gather streamed events into a cue file ([`MpTrack`]).
//! - [`status`]: every fallible call returns an [`MpStatus`]; [`mp_last_error`] says why in
//!   words. Panics are caught at the boundary and reported as [`MpStatus::Panic`].
//!
//! Thread-safety: an engine or track is used by one thread at a time (calls on it are not
//! synchronised); any number of engines may run in one process, each on its own thread; a model
//! is immutable and may be shared by threads and engines. The last error is kept per thread.

// Every function here is called from C with pointers whose contract its documentation states;
// marking them `unsafe` changes nothing for C callers, and each dereference is commented.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

pub mod engine;
pub mod model;
pub mod offline;
pub mod status;
#[cfg(test)]
mod tests;

pub use engine::MpEngine;
pub use model::MpModel;
pub use offline::{MpAudio, MpTrack};
pub use status::{mp_last_error, MpStatus};

use std::ffi::c_char;

use mouthpiece_core::{Viseme, VisemeSet, NUM_VISEMES};

use crate::status::Failure;

/// The number of visemes: every MpEvent.viseme is below it.
pub const MP_NUM_VISEMES: usize = 12;
const _: () = assert!(MP_NUM_VISEMES == NUM_VISEMES);

/// One output frame of the animation.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpEvent {
    /// Frame index at the output rate, from the start of the stream.
    pub frame: u64,
    /// Start of the frame in seconds of stream time (frame / fps).
    pub time: f64,
    /// The viseme shown, 0..MP_NUM_VISEMES (0 is the rest shape); mp_viseme_name names it.
    pub viseme: u32,
    /// The model's probability of each viseme for this frame's 10 ms step, before the filter.
    pub probabilities: [f32; MP_NUM_VISEMES],
}

/// A mouth chart: the names shapes are given. Functions take it as a `uint32_t`, so that a
/// value out of range is an error rather than undefined behaviour.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MpVisemeSet {
    /// The 12 visemes (Neutral, Ah, D, Ee, F, L, M, Oh, R, S, Uh, W-Oo).
    Ch12 = 0,
    /// Rhubarb Lip Sync's shapes A–H and X.
    Rhubarb = 1,
    /// Toon Boom's shapes A–G and X.
    ToonBoom = 2,
}

/// The chart an `MpVisemeSet` value names.
pub(crate) fn viseme_set(set: u32) -> Result<VisemeSet, Failure> {
    Ok(match set {
        s if s == MpVisemeSet::Ch12 as u32 => VisemeSet::Ch12,
        s if s == MpVisemeSet::Rhubarb as u32 => VisemeSet::Rhubarb,
        s if s == MpVisemeSet::ToonBoom as u32 => VisemeSet::ToonBoom,
        other => {
            return Err(Failure::new(
                MpStatus::InvalidArgument,
                format!("viseme set {other} is not an MpVisemeSet (0 to 2)"),
            ))
        }
    })
}

/// The library's version, e.g. "0.1.0" (a static string).
#[no_mangle]
pub extern "C" fn mp_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// The name of `viseme` in chart `set` (an MpVisemeSet): "Ah", or "D" in Rhubarb's letters; a
/// static string. NULL for a viseme or set out of range.
#[no_mangle]
pub extern "C" fn mp_viseme_name(viseme: u32, set: u32) -> *const c_char {
    use std::ffi::CString;
    use std::sync::OnceLock;
    // Built once: the core's names are Rust strings, without the C terminator.
    static NAMES: OnceLock<Vec<Vec<CString>>> = OnceLock::new();
    let names = NAMES.get_or_init(|| {
        VisemeSet::ALL
            .iter()
            .map(|set| {
                Viseme::ALL
                    .iter()
                    .map(|&v| CString::new(set.shape(v)).expect("shape names have no NUL"))
                    .collect()
            })
            .collect()
    });
    let Ok(set) = viseme_set(set) else {
        return std::ptr::null();
    };
    let row = VisemeSet::ALL.iter().position(|&s| s == set).unwrap_or(0);
    match names[row].get(viseme as usize) {
        Some(name) => name.as_ptr(),
        None => std::ptr::null(),
    }
}

/// The one place the C API turns its frame-rate argument into the engine's: whole frames per
/// second (NTSC rates are not reachable from C yet; they would change this function and the
/// argument type only).
pub(crate) fn frame_rate(fps: u32) -> mouthpiece_core::Fps {
    mouthpiece_core::Fps::from(fps)
}
