//! The status line on stderr: current viseme, input level, measured latency, overruns,
//! clients, and warnings for silence and clipping. Redrawn in place on a terminal; on a pipe,
//! a plain line every few seconds.

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::error::{LiveError, Result};

use crate::latency::LatencyBreakdown;
use crate::status::{Level, Status, SILENCE_WARN_AFTER};

/// Starts the status thread; it stops (clearing its line) when `stop` is set.
pub fn spawn(status: Arc<Status>, stop: Arc<AtomicBool>) -> Result<JoinHandle<()>> {
    let tty = std::io::stderr().is_terminal();
    let period = if tty {
        Duration::from_millis(100)
    } else {
        Duration::from_secs(5)
    };
    std::thread::Builder::new()
        .name("mouthpiece-status".into())
        .spawn(move || {
            let mut next = Instant::now() + period;
            while !stop.load(Ordering::Relaxed) {
                if Instant::now() >= next {
                    draw(&status, tty);
                    next += period;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            if tty {
                eprint!("\r\x1b[2K");
            }
        })
        .map_err(LiveError::io("cannot start the status thread"))
}

fn draw(status: &Status, tty: bool) {
    let line = status_line(status);
    let mut err = std::io::stderr().lock();
    if tty {
        let _ = write!(err, "\r\x1b[2K{line}");
    } else {
        let _ = writeln!(err, "{line}");
    }
    let _ = err.flush();
}

/// The status line's text.
pub fn status_line(status: &Status) -> String {
    let viseme = status.viseme().map_or("-", |v| v.name());
    let level = status.level();
    let recent = Duration::from_secs(1);
    let latency = status
        .ws_latency
        .recent(recent)
        .or_else(|| status.emit_latency.recent(recent));
    let mut line = format!(
        "{viseme:<7} {} {:>6.1} dBFS  latency {}  overruns {}  clients {}",
        meter(&level),
        level.rms_db.max(-99.9),
        latency.map_or_else(|| "-".to_string(), format_latency),
        status.input.overruns(),
        status.client_count(),
    );
    for flag in flags(&level, status.note()) {
        line.push_str("  ");
        line.push_str(&flag);
    }
    line
}

fn format_latency(b: LatencyBreakdown) -> String {
    format!(
        "{:.0} ms (alg {:.1} + buf {:.1} + proc {:.1})",
        b.total, b.algorithmic, b.buffering, b.processing
    )
}

/// A ten-step bar from −60 to 0 dBFS.
fn meter(level: &Level) -> String {
    let steps = (((level.rms_db + 60.0) / 6.0).clamp(0.0, 10.0)) as usize;
    format!("[{}{}]", "#".repeat(steps), ".".repeat(10 - steps))
}

fn flags(level: &Level, note: Option<String>) -> Vec<String> {
    let mut out = vec![];
    if level.clipping {
        out.push("CLIPPING: lower the input gain".to_string());
    }
    if level.silent_for >= SILENCE_WARN_AFTER {
        out.push(format!(
            "silent for {:.0} s: is the microphone muted?",
            level.silent_for.as_secs_f64()
        ));
    }
    out.extend(note);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ring::InputStats;
    use mouthpiece_core::Viseme;

    #[test]
    fn status_line_shows_viseme_level_latency_and_warnings() {
        let status = Status::new(Arc::new(InputStats::default()));
        status.set_viseme(Viseme::Ah);
        status.set_level(Level {
            rms_db: -20.0,
            peak: 1.0,
            clipping: true,
            silent_for: Duration::ZERO,
        });
        status.emit_latency.record(LatencyBreakdown {
            total: 127.0,
            algorithmic: 122.5,
            buffering: 3.0,
            processing: 1.5,
        });
        let line = status_line(&status);
        assert!(line.starts_with("Ah "), "{line}");
        assert!(line.contains("-20.0 dBFS"), "{line}");
        assert!(
            line.contains("127 ms (alg 122.5 + buf 3.0 + proc 1.5)"),
            "{line}"
        );
        assert!(line.contains("CLIPPING"), "{line}");
        status.set_level(Level {
            rms_db: -90.0,
            silent_for: Duration::from_secs(3),
            ..Default::default()
        });
        assert!(status_line(&status).contains("silent for 3 s"));
    }
}
