//! `--input FILE`: a file decoded as it plays, through the same ring buffer as a microphone, in
//! blocks the size of an audio callback, paced by the clock (or as fast as the engine goes).
//!
//! The file is streamed ([`mouthpiece_io::stream_audio`]), never loaded whole: memory stays the
//! same for a file of any length.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use mouthpiece_io::audio::TARGET_RATE;
use mouthpiece_io::AudioError;

use crate::error::{LiveError, Result};
use crate::notes::Notes;
use crate::ring::{segment, InputStats, SampleWriter, Segment};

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

/// What the file reader thread needs.
pub struct FileSource {
    /// The file.
    pub path: PathBuf,
    /// How to play it.
    pub playback: Playback,
    /// Where the new segment goes (the engine).
    pub segments: Sender<Segment>,
    /// The input counters.
    pub stats: Arc<InputStats>,
    /// Set to stop early.
    pub stop: Arc<AtomicBool>,
    /// Where the decoder's warnings and a failure part-way go.
    pub notes: Notes,
}

/// Starts decoding and playing the file into a new segment sent on `segments`. Returns once
/// the first block is decoded, so a file that cannot be opened or decoded is an error here;
/// problems found later (damage part-way, the decoder's warnings) go to `notes`. After `stop`
/// the engine is let go at once; the thread may decode on to the end of the file without
/// playing it, so a caller that stopped need not join it.
pub fn spawn(source: FileSource) -> Result<JoinHandle<()>> {
    let name = source.path.display().to_string();
    let (writer, reader) = segment(
        TARGET_RATE,
        1,
        Duration::from_secs(2),
        name,
        source.stats.clone(),
    );
    source
        .segments
        .send(reader)
        .map_err(|_| LiveError::Internal("the engine stopped before the file started".into()))?;
    let (started_tx, started) = sync_channel::<Result<(), AudioError>>(1);
    let thread = std::thread::Builder::new()
        .name("mouthpiece-file".into())
        .spawn(move || {
            let mut player = Player::new(writer, &source);
            let result = mouthpiece_io::stream_audio(&source.path, |block| {
                if !player.started {
                    player.started = true;
                    let _ = started_tx.try_send(Ok(()));
                }
                player.push(block);
            });
            player.finish();
            match result {
                Ok(info) => info.warnings.iter().for_each(|w| source.notes.warn(w)),
                Err(e) if player.started => {
                    source.notes.warn(format!("{e}; the rest is not played"))
                }
                Err(e) => {
                    let _ = started_tx.try_send(Err(e));
                }
            }
            let _ = started_tx.try_send(Ok(()));
        })
        .map_err(LiveError::io("cannot start the file reader thread"))?;
    match started.recv() {
        Ok(Err(e)) => Err(e.into()),
        _ => Ok(thread),
    }
}

/// Cuts the decoder's blocks into callback-sized ones and writes them, paced or not.
struct Player {
    writer: Option<SampleWriter>,
    pending: Vec<f32>,
    block: usize,
    realtime: bool,
    stop: Arc<AtomicBool>,
    /// Samples written so far, for pacing.
    written: u64,
    start: Instant,
    started: bool,
}

impl Player {
    fn new(writer: SampleWriter, source: &FileSource) -> Player {
        let block = ((TARGET_RATE as f64 * source.playback.block.as_secs_f64()) as usize).max(1);
        Player {
            writer: Some(writer),
            pending: Vec::with_capacity(block),
            block,
            realtime: source.playback.realtime,
            stop: source.stop.clone(),
            written: 0,
            start: Instant::now(),
            started: false,
        }
    }

    fn push(&mut self, mut samples: &[f32]) {
        while !samples.is_empty() && self.writer.is_some() {
            let take = (self.block - self.pending.len()).min(samples.len());
            self.pending.extend_from_slice(&samples[..take]);
            samples = &samples[take..];
            if self.pending.len() == self.block {
                self.flush();
            }
        }
    }

    /// Writes the pending block; drops the writer (ending the segment) once stopped or
    /// abandoned by the engine.
    fn flush(&mut self) {
        let Some(writer) = self.writer.as_mut() else {
            return;
        };
        let done = self.stop.load(Ordering::Relaxed) || writer.is_abandoned();
        let delivered = !done
            && if self.realtime {
                // Like a callback: the block is delivered once its last sample was "recorded".
                let end = (self.written + self.pending.len() as u64) as f64 / TARGET_RATE as f64;
                sleep_until(self.start + Duration::from_secs_f64(end));
                writer.write(&self.pending, Instant::now(), |s| s);
                true
            } else {
                writer.write_all(&self.pending, Instant::now)
            };
        self.written += self.pending.len() as u64;
        self.pending.clear();
        if !delivered {
            self.writer = None;
        }
    }

    /// Plays the last, partial block and ends the segment.
    fn finish(&mut self) {
        if !self.pending.is_empty() {
            self.flush();
        }
        self.writer = None;
    }
}

fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if deadline > now {
        std::thread::sleep(deadline - now);
    }
}

/// Checks, before a session starts, that `path` can be opened (the decoder checks the rest
/// when the file starts playing).
pub fn check(path: &Path) -> Result<()> {
    let name = path.display().to_string();
    match std::fs::File::open(path) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            Err(AudioError::NotFound { name }.into())
        }
        Err(e) => Err(AudioError::Unreadable {
            name,
            detail: e.to_string(),
        }
        .into()),
    }
}
