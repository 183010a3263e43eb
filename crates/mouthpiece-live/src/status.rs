//! What the status line shows, shared between the engine thread, the input and the outputs.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use mouthpiece_core::Viseme;
use tokio::sync::watch;

use crate::latency::LatencyStats;
use crate::notes::Notes;
use crate::ring::InputStats;

/// Input level over the last metering window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    /// RMS level in dBFS (−inf for digital silence, clamped to −120).
    pub rms_db: f32,
    /// Peak absolute sample value.
    pub peak: f32,
    /// True when the window had samples at full scale.
    pub clipping: bool,
    /// How long the input has been below the silence threshold.
    pub silent_for: Duration,
}

/// Before any audio has been measured the meter is empty, not full.
impl Default for Level {
    fn default() -> Self {
        Level {
            rms_db: -120.0,
            peak: 0.0,
            clipping: false,
            silent_for: Duration::ZERO,
        }
    }
}

/// Below this RMS level the input counts as silent (a muted or unplugged microphone).
pub const SILENCE_DB: f32 = -60.0;
/// After this long the status line says the input is silent.
pub const SILENCE_WARN_AFTER: Duration = Duration::from_secs(2);

#[derive(Debug, Default, Clone)]
struct Snapshot {
    viseme: Option<Viseme>,
    level: Level,
}

/// The live session's state, readable at any time.
#[derive(Default)]
pub struct Status {
    snapshot: Mutex<Snapshot>,
    /// What is wrong with the input now (a lost device, retrying…), watched by the outputs that
    /// report it (`--json`).
    input_problem: watch::Sender<Option<String>>,
    /// The input's counters.
    pub input: Arc<InputStats>,
    /// Latency as measured where events leave the WebSocket.
    pub ws_latency: LatencyStats,
    /// Latency as measured where the engine publishes events (for sessions without a server).
    pub emit_latency: LatencyStats,
    /// Connected WebSocket clients.
    pub clients: AtomicUsize,
    /// Where the input and the outputs report warnings and changes of state.
    pub notes: Notes,
}

impl Status {
    /// A status whose notes are dropped.
    pub fn new(input: Arc<InputStats>) -> Self {
        Status::with_notes(input, Notes::default())
    }

    /// A status whose notes go to `notes`.
    pub fn with_notes(input: Arc<InputStats>, notes: Notes) -> Self {
        Status {
            input,
            notes,
            ..Default::default()
        }
    }

    /// The viseme shown now.
    pub fn set_viseme(&self, v: Viseme) {
        if let Ok(mut s) = self.snapshot.lock() {
            s.viseme = Some(v);
        }
    }

    /// The input level just measured.
    pub fn set_level(&self, level: Level) {
        if let Ok(mut s) = self.snapshot.lock() {
            s.level = level;
        }
    }

    /// A message about the input (device lost, retrying…); `None` clears it.
    pub fn set_note(&self, note: Option<String>) {
        self.input_problem.send_if_modified(|current| {
            let changed = *current != note;
            *current = note;
            changed
        });
    }

    /// Follows [`Status::note`] as it changes.
    pub fn watch_note(&self) -> watch::Receiver<Option<String>> {
        self.input_problem.subscribe()
    }

    /// The viseme shown now, if any yet.
    pub fn viseme(&self) -> Option<Viseme> {
        self.snapshot.lock().ok().and_then(|s| s.viseme)
    }

    /// The latest input level.
    pub fn level(&self) -> Level {
        self.snapshot.lock().map(|s| s.level).unwrap_or_default()
    }

    /// The warning shown on the status line, if any (a lost device).
    pub fn note(&self) -> Option<String> {
        self.input_problem.borrow().clone()
    }

    /// WebSocket clients connected now.
    pub fn client_count(&self) -> usize {
        self.clients.load(Ordering::Relaxed)
    }
}

/// Accumulates the input level over windows of `window` samples.
pub struct LevelMeter {
    window: usize,
    rate: u32,
    count: usize,
    sum_sq: f64,
    peak: f32,
    clipped: usize,
    silent_samples: u64,
}

/// Samples at or above this magnitude count as clipped.
const CLIP: f32 = 0.999;

impl LevelMeter {
    /// A meter reporting every 100 ms at `rate`.
    pub fn new(rate: u32) -> Self {
        LevelMeter {
            window: (rate as usize / 10).max(1),
            rate,
            count: 0,
            sum_sq: 0.0,
            peak: 0.0,
            clipped: 0,
            silent_samples: 0,
        }
    }

    /// Feeds mono samples; calls `report` at the end of each window.
    pub fn push(&mut self, samples: &[f32], mut report: impl FnMut(Level)) {
        for &x in samples {
            self.sum_sq += (x as f64) * (x as f64);
            self.peak = self.peak.max(x.abs());
            self.clipped += (x.abs() >= CLIP) as usize;
            self.count += 1;
            if self.count == self.window {
                report(self.close_window());
            }
        }
    }

    fn close_window(&mut self) -> Level {
        let rms = (self.sum_sq / self.count as f64).sqrt();
        let rms_db = (20.0 * rms.max(1e-6).log10()) as f32;
        if rms_db < SILENCE_DB {
            self.silent_samples += self.count as u64;
        } else {
            self.silent_samples = 0;
        }
        let level = Level {
            rms_db,
            peak: self.peak,
            clipping: self.clipped > 0,
            silent_for: Duration::from_secs_f64(self.silent_samples as f64 / self.rate as f64),
        };
        self.count = 0;
        self.sum_sq = 0.0;
        self.peak = 0.0;
        self.clipped = 0;
        level
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_measured_is_an_empty_meter() {
        let status = Status::default();
        assert_eq!(status.level().rms_db, -120.0);
        assert_eq!(status.level().peak, 0.0);
    }

    #[test]
    fn meter_reports_level_clipping_and_silence() {
        let mut m = LevelMeter::new(1000);
        let mut got = vec![];
        m.push(&[0.5; 100], |l| got.push(l));
        m.push(&[1.0; 100], |l| got.push(l));
        for _ in 0..25 {
            m.push(&[0.0; 100], |l| got.push(l));
        }
        assert!((got[0].rms_db - (-6.02)).abs() < 0.1);
        assert!(!got[0].clipping && got[1].clipping);
        let last = got.last().unwrap();
        assert!(last.silent_for >= SILENCE_WARN_AFTER);
        assert!(last.rms_db <= -119.0);
    }
}
