//! `--json`: one JSON object per viseme event (the WebSocket schema) on stdout, or any writer,
//! and one whenever the input is lost or comes back.

use std::io::Write;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

use tokio::sync::broadcast::error::RecvError;
use tokio::sync::broadcast::Receiver;
use tokio::sync::watch;

use crate::error::{LiveError, Result};
use crate::event::{input_json, LiveEvent};
use crate::notes::Notes;

/// Where JSON lines go.
pub type JsonSink = Box<dyn Write + Send>;

/// Writes every event as a line, flushing each (a reader downstream wants it now), and a line
/// for each change of `input` (see [`Status::watch_note`](crate::status::Status::watch_note)).
/// A writer that cannot keep up skips events rather than holding up the engine; the count is
/// reported.
pub fn spawn(
    events: Receiver<Arc<LiveEvent>>,
    input: watch::Receiver<Option<String>>,
    out: JsonSink,
    notes: Notes,
) -> Result<JoinHandle<u64>> {
    // Its own single-threaded runtime: waiting on both channels at once without polling.
    let rt = tokio::runtime::Builder::new_current_thread()
        .build()
        .map_err(LiveError::io("cannot start the JSON writer's runtime"))?;
    std::thread::Builder::new()
        .name("mouthpiece-json".into())
        .spawn(move || {
            let skipped = rt.block_on(write_lines(events, input, out));
            if skipped > 0 {
                notes.warn(format!(
                    "--json skipped {skipped} events: its reader was too slow"
                ));
            }
            skipped
        })
        .map_err(LiveError::io("cannot start the JSON writer thread"))
}

/// Writes until the stream ends or the reader goes away; returns the events skipped.
async fn write_lines(
    mut events: Receiver<Arc<LiveEvent>>,
    mut input: watch::Receiver<Option<String>>,
    mut out: JsonSink,
) -> u64 {
    let mut skipped = 0;
    let mut input_open = true;
    loop {
        let line = tokio::select! {
            // Events first: an input change is reported after the frames before it.
            biased;
            event = events.recv() => match event {
                Ok(ev) => ev.to_json(Instant::now()),
                Err(RecvError::Lagged(n)) => {
                    skipped += n;
                    continue;
                }
                Err(RecvError::Closed) => break,
            },
            changed = input.changed(), if input_open => match changed {
                Ok(()) => input_json(input.borrow_and_update().as_deref()),
                Err(_) => {
                    input_open = false;
                    continue;
                }
            },
        };
        // The writes block this thread only: a reader that stops reading stalls the JSON
        // output alone, which then skips; the engine and capture never wait for it.
        if writeln!(out, "{line}").and_then(|_| out.flush()).is_err() {
            // The reader went away (a closed pipe): nothing more to do.
            break;
        }
    }
    skipped
}
