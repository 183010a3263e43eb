//! `mouthpiece view AUDIO CUES...`: the paper's judgement interface. A page plays the audio with
//! one character per cue file side by side, each with its own player and the viseme name under
//! it, so two models (or a model and Rhubarb) can be compared by eye and ear.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{LiveError, Result};

use crate::notes::Notes;
use axum::extract::State;
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use mouthpiece_core::VisemeSet;
use mouthpiece_io::CueTrack;
use serde_json::{json, Value};

use crate::web::{self, HasMouths, MouthImages};

/// What to show.
#[derive(Debug, Clone)]
pub struct ViewOptions {
    /// The audio file the cue files are for.
    pub audio: PathBuf,
    /// The cue files to compare, one character each.
    pub cues: Vec<PathBuf>,
    /// Where to serve the page.
    pub addr: SocketAddr,
    /// The chart of letter-named cue files (Rhubarb's unless told; Toon Boom's letters overlap).
    pub set: Option<VisemeSet>,
    /// A folder of the user's mouth images.
    pub mouths: Option<PathBuf>,
    /// Where warnings about the mouth images go.
    pub notes: Notes,
}

/// Everything the view server hands out.
pub struct ViewState {
    audio: Vec<u8>,
    audio_type: &'static str,
    data: Value,
    mouths: MouthImages,
}

impl HasMouths for ViewState {
    fn mouths(&self) -> &MouthImages {
        &self.mouths
    }
}

/// Reads and checks the audio and every cue file.
pub fn prepare(opts: &ViewOptions) -> Result<ViewState> {
    // The decoder's errors name the file.
    let decoded = mouthpiece_io::load_audio(&opts.audio)?;
    let audio = std::fs::read(&opts.audio).map_err(LiveError::io(format!(
        "cannot read {}",
        opts.audio.display()
    )))?;
    let mut tracks = vec![];
    for path in &opts.cues {
        tracks.push(track_json(path, opts.set)?);
    }
    let mouths = match &opts.mouths {
        Some(dir) => {
            let (m, warnings) = MouthImages::scan(dir)?;
            warnings.iter().for_each(|w| opts.notes.warn(w));
            m
        }
        None => MouthImages::default(),
    };
    let data = json!({
        "v": crate::event::SCHEMA_VERSION,
        "audio": "/audio",
        "audio_name": file_name(&opts.audio),
        "duration": decoded.duration_s,
        "tracks": tracks,
        "mouths": mouths.urls(),
    });
    Ok(ViewState {
        audio,
        audio_type: audio_mime(&opts.audio),
        data,
        mouths,
    })
}

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    )
}

fn audio_mime(p: &Path) -> &'static str {
    let ext = p
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "wav" => "audio/wav",
        "mp3" => "audio/mpeg",
        "ogg" | "oga" => "audio/ogg",
        "flac" => "audio/flac",
        _ => "application/octet-stream",
    }
}

/// One cue file as the page wants it: each cue with its shape and the 12-set viseme drawn.
fn track_json(path: &Path, set: Option<VisemeSet>) -> Result<Value> {
    // The reader's errors name the file already.
    let track = mouthpiece_io::read_cues_file(path)?;
    let set = set.unwrap_or_else(|| guess_set(&track));
    let mut cues = vec![];
    for cue in &track.cues {
        let Some(viseme) = set.representative(&cue.shape) else {
            return Err(LiveError::BadFile(format!(
                "{}: shape {:?} at {:.2} s is not a {set} shape (pass --set to choose the chart)",
                path.display(),
                cue.shape,
                cue.start
            )));
        };
        cues.push(json!({
            "start": cue.start,
            "end": cue.end,
            "shape": cue.shape,
            "viseme": viseme.name(),
        }));
    }
    Ok(json!({
        "name": file_name(path),
        "set": set.id(),
        "duration": track.duration,
        "cues": cues,
    }))
}

/// The 12-set if every shape is one of its names, else Rhubarb's letters.
fn guess_set(track: &CueTrack) -> VisemeSet {
    let ch12 = VisemeSet::Ch12.shapes();
    if track.cues.iter().all(|c| ch12.contains(&c.shape.as_str())) {
        VisemeSet::Ch12
    } else {
        VisemeSet::Rhubarb
    }
}

/// The router of the view page.
pub fn router(state: Arc<ViewState>) -> Router {
    Router::new()
        .route("/", get(web::view_page))
        .route("/assets/{name}", get(web::asset))
        .route("/mouths/{key}", get(web::mouth::<ViewState>))
        .route("/api/view", get(data_handler))
        .route("/audio", get(audio_handler))
        .with_state(state)
}

async fn data_handler(State(st): State<Arc<ViewState>>) -> Json<Value> {
    Json(st.data.clone())
}

/// The audio file, with single-range support so that the players can seek.
async fn audio_handler(State(st): State<Arc<ViewState>>, headers: HeaderMap) -> Response {
    let len = st.audio.len();
    let range = headers
        .get(header::RANGE)
        .and_then(|v| v.to_str().ok())
        .and_then(|r| parse_range(r, len));
    match range {
        Some((start, end)) => (
            StatusCode::PARTIAL_CONTENT,
            [
                (header::CONTENT_TYPE, st.audio_type.to_string()),
                (header::ACCEPT_RANGES, "bytes".to_string()),
                (header::CONTENT_RANGE, format!("bytes {start}-{end}/{len}")),
            ],
            st.audio[start..=end].to_vec(),
        )
            .into_response(),
        None => (
            [
                (header::CONTENT_TYPE, st.audio_type.to_string()),
                (header::ACCEPT_RANGES, "bytes".to_string()),
            ],
            st.audio.clone(),
        )
            .into_response(),
    }
}

/// `bytes=START-[END]` or `bytes=-SUFFIX` within a body of `len` bytes, inclusive.
fn parse_range(header: &str, len: usize) -> Option<(usize, usize)> {
    let spec = header.strip_prefix("bytes=")?.split(',').next()?.trim();
    let (a, b) = spec.split_once('-')?;
    if len == 0 {
        return None;
    }
    let (start, end) = if a.is_empty() {
        let n: usize = b.parse().ok()?;
        (len.saturating_sub(n), len - 1)
    } else {
        let start: usize = a.parse().ok()?;
        let end = if b.is_empty() {
            len - 1
        } else {
            b.parse::<usize>().ok()?.min(len - 1)
        };
        (start, end)
    };
    (start <= end && start < len).then_some((start, end))
}

/// Serves the view page until `stop` resolves; `ready` gets the bound address.
pub async fn serve(
    opts: &ViewOptions,
    state: ViewState,
    ready: impl FnOnce(SocketAddr),
    stop: impl std::future::Future<Output = ()> + Send + 'static,
) -> Result<()> {
    let (listener, addr) = web::listen(opts.addr).await?;
    ready(addr);
    axum::serve(listener, router(Arc::new(state)))
        .with_graceful_shutdown(stop)
        .await
        .map_err(LiveError::io("the view server failed"))
}

/// `mouthpiece view`: prepares, prints the address and serves until Ctrl-C.
pub fn run(opts: &ViewOptions) -> Result<()> {
    let state = prepare(opts)?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(LiveError::io("cannot start the async runtime"))?;
    rt.block_on(serve(
        opts,
        state,
        |addr| {
            opts.notes.status(format!(
                "view: open http://{addr}/ in a browser (Ctrl-C to stop)"
            ))
        },
        async {
            let _ = tokio::signal::ctrl_c().await;
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse_like_browsers_send_them() {
        assert_eq!(parse_range("bytes=0-", 100), Some((0, 99)));
        assert_eq!(parse_range("bytes=10-19", 100), Some((10, 19)));
        assert_eq!(parse_range("bytes=-10", 100), Some((90, 99)));
        assert_eq!(parse_range("bytes=50-500", 100), Some((50, 99)));
        assert_eq!(parse_range("bytes=200-", 100), None);
        assert_eq!(parse_range("items=0-1", 100), None);
    }
}
