//! `--json`: one JSON object per viseme event (the WebSocket schema) on stdout, or any writer.

use std::io::Write;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

use anyhow::{Context, Result};

use crate::notes::Notes;
use tokio::sync::broadcast::error::RecvError;
use tokio::sync::broadcast::Receiver;

use crate::event::LiveEvent;

/// Where JSON lines go.
pub type JsonSink = Box<dyn Write + Send>;

/// Writes every event as a line, flushing each (a reader downstream wants it now). A writer
/// that cannot keep up skips events rather than holding up the engine; the count is reported.
pub fn spawn(
    mut events: Receiver<Arc<LiveEvent>>,
    mut out: JsonSink,
    notes: Notes,
) -> Result<JoinHandle<u64>> {
    std::thread::Builder::new()
        .name("mouthpiece-json".into())
        .spawn(move || {
            let mut skipped = 0;
            loop {
                match events.blocking_recv() {
                    Ok(ev) => {
                        let line = ev.to_json(Instant::now());
                        if writeln!(out, "{line}").and_then(|_| out.flush()).is_err() {
                            // The reader went away (a closed pipe): nothing more to do.
                            break;
                        }
                    }
                    Err(RecvError::Lagged(n)) => skipped += n,
                    Err(RecvError::Closed) => break,
                }
            }
            if skipped > 0 {
                notes.warn(format!(
                    "--json skipped {skipped} events: its reader was too slow"
                ));
            }
            skipped
        })
        .context("cannot start the JSON writer thread")
}
