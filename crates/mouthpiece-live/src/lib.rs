//! # mouthpiece-live
//!
//! Live lip sync: a microphone (or a file played in real time) in; a terminal status line,
//! JSON lines, an OBS browser-source page with a WebSocket, a VTube Studio plugin and OSC out.
//!
//! ```text
//! cpal callback / file reader ──(lock-free SPSC ring: samples + arrival marks)──► engine thread
//!   (downmix → LipSync, which resamples) ──(broadcast channel, lagging receivers skip)──►
//!   terminal · --json · --serve (/ws) · --vts · --osc
//! ```
//!
//! The callback only converts and copies; every output has its own receiver, so none of them
//! can stall the engine or each other. Each event carries the arrival time of the audio it
//! stands for, and outputs measure the end-to-end latency when they send it ([`latency`]).
//!
//! `mouthpiece view` ([`view`]) serves the side-by-side comparison page.
//!
//! The library prints nothing: warnings and status changes go to the caller's [`Notes`].

pub mod capture;
mod error;
pub mod event;
pub mod file_source;
pub mod latency;
pub mod mouth;
pub mod notes;
pub mod outputs;
mod probe;
pub mod ring;
pub mod runner;
pub mod session;
pub mod status;
pub mod view;
pub mod web;

pub use error::{LiveError, Result};
pub use event::{LiveEvent, SCHEMA_VERSION};
pub use file_source::Playback;
pub use notes::{Note, Notes};
pub use session::{run, Input, LiveOptions, LiveReport};
