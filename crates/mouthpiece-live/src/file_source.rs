//! `--input FILE`: a decoded file played through the same ring buffer as a microphone, in
//! blocks the size of an audio callback, paced by the clock (or as fast as the engine goes).

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

use crate::notes::Notes;
use mouthpiece_io::Audio;

use crate::ring::{segment, InputStats, Segment};

/// How a file is played.
#[derive(Debug, Clone, Copy)]
pub struct Playback {
    /// Real time (a block becomes available when it would have been recorded), or as fast as
    /// the engine takes it.
    pub realtime: bool,
    /// Block ("callback buffer") length.
    pub block: Duration,
}

impl Default for Playback {
    fn default() -> Self {
        Playback {
            realtime: true,
            block: Duration::from_millis(10),
        }
    }
}

/// Decodes `path` (to 16 kHz mono); its warnings go to `notes`.
pub fn load(path: &Path, notes: &Notes) -> Result<Audio> {
    let audio = mouthpiece_io::load_audio(path)?;
    audio.warnings.iter().for_each(|w| notes.warn(w));
    Ok(audio)
}

/// Starts playing `audio` into a new segment sent on `segments`; stops early when `stop` is set.
pub fn spawn(
    audio: Audio,
    name: String,
    playback: Playback,
    segments: Sender<Segment>,
    stats: Arc<InputStats>,
    stop: Arc<AtomicBool>,
) -> Result<JoinHandle<()>> {
    let (mut writer, reader) = segment(audio.sample_rate, 1, Duration::from_secs(2), name, stats);
    segments
        .send(reader)
        .ok()
        .context("the engine stopped before the file started")?;
    let block = ((audio.sample_rate as f64 * playback.block.as_secs_f64()) as usize).max(1);
    std::thread::Builder::new()
        .name("mouthpiece-file".into())
        .spawn(move || {
            let start = Instant::now();
            for (k, chunk) in audio.samples.chunks(block).enumerate() {
                if stop.load(Ordering::Relaxed) || writer.is_abandoned() {
                    break;
                }
                if playback.realtime {
                    // Like a callback: the block is delivered once its last sample was "recorded".
                    let end = (k * block + chunk.len()) as f64 / audio.sample_rate as f64;
                    sleep_until(start + Duration::from_secs_f64(end));
                    writer.write(chunk, Instant::now(), |s| s);
                } else if !writer.write_all(chunk, Instant::now) {
                    break;
                }
            }
        })
        .context("cannot start the file reader thread")
}

fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if deadline > now {
        std::thread::sleep(deadline - now);
    }
}
