//! `--serve`: the OBS page and the `/ws` event stream.
//!
//! Each WebSocket client gets its own task and its own receiver on the event channel. A client
//! that reads slowly only delays its own task; once it is [`HUB_CAPACITY`] events behind, it
//! skips ahead (the skipped count is in its `end` message), and one whose socket accepts nothing
//! for [`SEND_TIMEOUT`] is dropped. The engine and the other clients never wait for it.
//!
//! Access ([`access`]): every endpoint but the built-in static assets checks the request's
//! `Host` and `Origin` and, when the server has a token, the token. Nothing a client sends
//! changes anything, except in the hidden test mode (`debug_reports`), which therefore needs a
//! token; with `--wait-client` the first connection starts the input, as asked.
//!
//! [`HUB_CAPACITY`]: crate::event::HUB_CAPACITY

use std::net::{Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::error::{LiveError, Result};
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Request, State};
use axum::http::{header, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use futures_util::stream::{SplitSink, SplitStream};
use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use tokio::sync::broadcast::error::RecvError;
use tokio::sync::broadcast::{Receiver, WeakSender};
use tokio::sync::{oneshot, Notify};
use tokio::task::JoinHandle;

use super::access::{self, Access, Origin, RequestParts, Verdict};
use crate::event::{end_json, hello_json, LiveEvent};
use crate::status::Status;
use crate::web::{self, HasMouths, MouthImages};

/// A client whose socket takes nothing for this long is disconnected.
pub const SEND_TIMEOUT: Duration = Duration::from_secs(5);
/// After the stream ends, how long a debug-mode page has to send its report.
const REPORT_WAIT: Duration = Duration::from_secs(15);

/// The largest message a client may send (a debug-mode report of a long session fits).
const MAX_CLIENT_MESSAGE: usize = 1 << 20;
/// More WebSocket clients than this are refused (503), so that connections cannot exhaust
/// memory or tasks.
pub const MAX_CLIENTS: usize = 1000;

/// Default address of `--serve`: loopback only.
pub const DEFAULT_ADDR: &str = "127.0.0.1:7890";
const DEFAULT_PORT: u16 = 7890;

/// Server settings.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// Where to listen.
    pub addr: SocketAddr,
    /// A folder of the user's mouth images.
    pub mouths: Option<PathBuf>,
    /// Test/debug mode: pages report what they displayed, written here as `client-N.json`.
    /// It lets clients write files, so it needs a token.
    pub debug_reports: Option<PathBuf>,
    /// The access token clients must present; required to listen beyond loopback.
    pub token: Option<String>,
    /// Origins besides the server's own whose pages may use it (`--allow-origin`).
    pub allow_origins: Vec<Origin>,
}

impl ServeOptions {
    /// Serving on `addr`, without mouths, token or extra origins.
    pub fn new(addr: SocketAddr) -> Self {
        ServeOptions {
            addr,
            mouths: None,
            debug_reports: None,
            token: None,
            allow_origins: vec![],
        }
    }

    /// Refuses settings that would expose the stream or let strangers write files.
    pub fn check(&self) -> Result<()> {
        if let Some(token) = &self.token {
            access::check_token(token)?;
        }
        access::check_bind(self.addr, self.token.as_deref())?;
        if self.debug_reports.is_some() && self.token.is_none() {
            return Err(LiveError::Usage(
                "debug reports let clients write files: they need an access token".into(),
            ));
        }
        Ok(())
    }
}

impl Default for ServeOptions {
    /// [`DEFAULT_ADDR`].
    fn default() -> Self {
        ServeOptions::new(SocketAddr::from((Ipv4Addr::LOCALHOST, DEFAULT_PORT)))
    }
}

struct AppState {
    hub: WeakSender<Arc<LiveEvent>>,
    hello: String,
    config: Value,
    mouths: MouthImages,
    status: Arc<Status>,
    debug: Option<PathBuf>,
    access: Access,
    next_id: AtomicU64,
    changed: Notify,
}

impl HasMouths for AppState {
    fn mouths(&self) -> &MouthImages {
        &self.mouths
    }
}

/// A running server.
pub struct Server {
    /// The address it listens on (the port chosen when 0 was asked).
    pub addr: SocketAddr,
    state: Arc<AppState>,
    shutdown: oneshot::Sender<()>,
    task: JoinHandle<()>,
}

/// What the stream is, for the page's `/api/config` and the `hello` message.
pub struct StreamInfo {
    /// Output frames per second.
    pub fps: u32,
    /// The model's algorithmic latency in milliseconds, for the `hello` message.
    pub algorithmic_ms: f64,
}

/// Binds and starts serving. `hub` is held weakly so that the stream's end (the engine
/// dropping its sender) reaches every client.
pub async fn start(
    opts: &ServeOptions,
    info: StreamInfo,
    hub: WeakSender<Arc<LiveEvent>>,
    status: Arc<Status>,
) -> Result<Server> {
    opts.check()?;
    let mouths = match &opts.mouths {
        Some(dir) => {
            let (m, warnings) = MouthImages::scan(dir)?;
            warnings.iter().for_each(|w| status.notes.warn(w));
            m
        }
        None => MouthImages::default(),
    };
    let config = page_config(&info, &mouths, opts);
    let (listener, addr) = web::listen(opts.addr).await?;
    let state = Arc::new(AppState {
        hub,
        hello: hello_json(info.fps, info.algorithmic_ms),
        config,
        mouths,
        status,
        debug: opts.debug_reports.clone(),
        access: Access::new(addr, opts.token.clone(), &opts.allow_origins),
        next_id: AtomicU64::new(1),
        changed: Notify::new(),
    });
    let app = router(state.clone());
    let notes = state.status.notes.clone();
    let (shutdown, stop) = oneshot::channel::<()>();
    let task = tokio::spawn(async move {
        let serve = axum::serve(listener, app).with_graceful_shutdown(async {
            let _ = stop.await;
        });
        if let Err(e) = serve.await {
            notes.warn(format!("the server failed: {e}"));
        }
    });
    Ok(Server {
        addr,
        state,
        shutdown,
        task,
    })
}

/// What the page reads from `/api/config`.
fn page_config(info: &StreamInfo, mouths: &MouthImages, opts: &ServeOptions) -> Value {
    let names: Vec<&str> = mouthpiece_core::Viseme::ALL
        .iter()
        .map(|v| v.name())
        .collect();
    json!({
        "v": crate::event::SCHEMA_VERSION,
        "fps": info.fps,
        "visemes": names,
        "mouths": mouth_urls(mouths, opts.token.as_deref()),
        "report": opts.debug_reports.is_some(),
    })
}

/// The routes; the static assets are public (they are the same in every copy of the program,
/// and `<script src>` cannot carry a token), everything else goes through [`guard`].
fn router(state: Arc<AppState>) -> Router {
    let guarded = Router::new()
        .route("/", get(web::live_page))
        .route("/mouths/{key}", get(web::mouth::<AppState>))
        .route("/api/config", get(config_handler))
        .route("/ws", get(ws_handler))
        .route_layer(middleware::from_fn_with_state(state.clone(), guard))
        .with_state(state);
    Router::new()
        .route("/assets/{name}", get(web::asset))
        .merge(guarded)
}

/// Mouth image URLs; with a token, they carry it (an `<img src>` cannot send a header, and the
/// config that lists them only goes to holders of the token).
fn mouth_urls(mouths: &MouthImages, token: Option<&str>) -> Value {
    let mut urls = mouths.urls();
    if let (Some(token), Some(map)) = (token, urls.as_object_mut()) {
        let query = format!("?token={}", access::percent_encode(token));
        for url in map.values_mut() {
            if let Some(u) = url.as_str() {
                *url = Value::String(format!("{u}{query}"));
            }
        }
    }
    urls
}

/// Applies [`Access`] to a request before its handler (and before a WebSocket upgrade).
async fn guard(State(st): State<Arc<AppState>>, req: Request, next: Next) -> Response {
    let headers = req.headers();
    let parts = RequestParts {
        host: headers.get(header::HOST).map(|v| v.as_bytes()),
        origin: headers.get(header::ORIGIN).map(|v| v.as_bytes()),
        authorization: headers.get(header::AUTHORIZATION).map(|v| v.as_bytes()),
        query: req.uri().query(),
    };
    match st.access.check(&parts) {
        Verdict::Allowed => next.run(req).await,
        denied => refusal(denied, &parts),
    }
}

/// A plain-text refusal that says what to do about it.
fn refusal(verdict: Verdict, req: &RequestParts<'_>) -> Response {
    let shown = |v: Option<&[u8]>| {
        let s = String::from_utf8_lossy(v.unwrap_or_default());
        s.chars()
            .take(100)
            .filter(|c| !c.is_control())
            .collect::<String>()
    };
    match verdict {
        Verdict::NoToken => (
            StatusCode::UNAUTHORIZED,
            [(header::WWW_AUTHENTICATE, "Bearer realm=\"mouthpiece\"")],
            "this server needs its access token: add ?token=TOKEN to the URL, or send the \
             header Authorization: Bearer TOKEN\n",
        )
            .into_response(),
        Verdict::ForeignOrigin => (
            StatusCode::FORBIDDEN,
            format!(
                "pages from {} may not use this server (start it with --allow-origin URL to \
                 allow a site)\n",
                shown(req.origin)
            ),
        )
            .into_response(),
        Verdict::UnknownHost | Verdict::Allowed => (
            StatusCode::FORBIDDEN,
            format!(
                "this server does not answer to the name {}: open it by IP address or as \
                 localhost, or allow the name with --allow-origin http://NAME:PORT\n",
                shown(req.host)
            ),
        )
            .into_response(),
    }
}

impl Server {
    /// The access token clients need, if any.
    pub fn token(&self) -> Option<&str> {
        self.state.access.token()
    }

    /// Waits until at least `n` WebSocket clients are connected.
    pub async fn wait_for_clients(&self, n: usize) {
        loop {
            let changed = self.state.changed.notified();
            if self.state.status.client_count() >= n {
                return;
            }
            changed.await;
        }
    }

    /// Waits (at most `limit`) for every client to have received the end of the stream (and,
    /// in debug mode, sent its report), then stops the server.
    pub async fn finish(self, limit: Duration) {
        let deadline = tokio::time::Instant::now() + limit;
        loop {
            let changed = self.state.changed.notified();
            if self.state.status.client_count() == 0 {
                break;
            }
            if tokio::time::timeout_at(deadline, changed).await.is_err() {
                break;
            }
        }
        let _ = self.shutdown.send(());
        let mut task = self.task;
        if tokio::time::timeout(Duration::from_secs(2), &mut task)
            .await
            .is_err()
        {
            task.abort();
        }
    }
}

async fn config_handler(State(st): State<Arc<AppState>>) -> Json<Value> {
    Json(st.config.clone())
}

async fn ws_handler(ws: WebSocketUpgrade, State(st): State<Arc<AppState>>) -> Response {
    if st.status.client_count() >= MAX_CLIENTS {
        return (StatusCode::SERVICE_UNAVAILABLE, "too many clients\n").into_response();
    }
    // Subscribe before the upgrade so that a client counted as connected misses nothing.
    let events = st.hub.upgrade().map(|h| h.subscribe());
    ws.max_message_size(MAX_CLIENT_MESSAGE)
        .max_frame_size(MAX_CLIENT_MESSAGE)
        .on_upgrade(move |socket| client(socket, st, events))
        .into_response()
}

/// What a debug-mode client was sent: (frame, viseme name).
type SentLog = Arc<Mutex<Vec<(u64, &'static str)>>>;

enum Outcome {
    /// The stream ended and the client got the `end` message.
    Ended,
    /// The client went away or stopped reading.
    Gone,
}

async fn client(socket: WebSocket, st: Arc<AppState>, events: Option<Receiver<Arc<LiveEvent>>>) {
    let id = st.next_id.fetch_add(1, Ordering::Relaxed);
    st.status.clients.fetch_add(1, Ordering::Relaxed);
    st.changed.notify_waiters();
    let log: Option<SentLog> = st.debug.as_ref().map(|_| Default::default());
    let (mut sink, stream) = socket.split();
    let mut reader = tokio::spawn(read_client(stream, st.clone(), id, log.clone()));
    let outcome = send_events(&mut sink, &st, events, log.as_ref(), &mut reader).await;
    if matches!(outcome, Outcome::Ended) && st.debug.is_some() {
        let _ = tokio::time::timeout(REPORT_WAIT, &mut reader).await;
    }
    reader.abort();
    // Closing flushes: bounded, since a stalled client would otherwise hold its task forever.
    let _ = tokio::time::timeout(Duration::from_secs(1), sink.close()).await;
    st.status.clients.fetch_sub(1, Ordering::Relaxed);
    st.changed.notify_waiters();
}

async fn send_text(sink: &mut SplitSink<WebSocket, Message>, text: String) -> bool {
    matches!(
        tokio::time::timeout(SEND_TIMEOUT, sink.send(Message::Text(text.into()))).await,
        Ok(Ok(()))
    )
}

async fn send_events(
    sink: &mut SplitSink<WebSocket, Message>,
    st: &AppState,
    events: Option<Receiver<Arc<LiveEvent>>>,
    log: Option<&SentLog>,
    reader: &mut JoinHandle<()>,
) -> Outcome {
    if !send_text(sink, st.hello.clone()).await {
        return Outcome::Gone;
    }
    let Some(mut events) = events else {
        // The stream was already over when this client came.
        send_text(sink, end_json(0)).await;
        return Outcome::Ended;
    };
    let mut skipped = 0;
    loop {
        tokio::select! {
            ev = events.recv() => match ev {
                Ok(ev) => {
                    if !send_text(sink, ev.to_json(Instant::now())).await {
                        return Outcome::Gone;
                    }
                    if !ev.flushed {
                        st.status.ws_latency.record(ev.timing.breakdown(Instant::now()));
                    }
                    if let Some(log) = log {
                        if let Ok(mut log) = log.lock() {
                            log.push((ev.frame, ev.viseme.name()));
                        }
                    }
                }
                Err(RecvError::Lagged(n)) => skipped += n,
                Err(RecvError::Closed) => {
                    send_text(sink, end_json(skipped)).await;
                    return Outcome::Ended;
                }
            },
            _ = &mut *reader => return Outcome::Gone,
        }
    }
}

/// Reads what the page sends: only debug-mode reports matter; anything else is ignored.
async fn read_client(
    mut stream: SplitStream<WebSocket>,
    st: Arc<AppState>,
    id: u64,
    log: Option<SentLog>,
) {
    while let Some(Ok(msg)) = stream.next().await {
        let text = match msg {
            Message::Text(t) => t,
            Message::Close(_) => break,
            _ => continue,
        };
        let (Some(dir), Some(log)) = (&st.debug, &log) else {
            continue;
        };
        if let Some(displayed) = parse_report(text.as_str()) {
            write_report(dir, id, log, &displayed, &st.status.notes);
        }
    }
}

/// What a debug-mode page reported it displayed: `{"type":"report","displayed":…}`. Anything
/// else a client sends is ignored.
pub fn parse_report(text: &str) -> Option<Value> {
    let mut value = serde_json::from_str::<Value>(text).ok()?;
    if value.get("type")? != "report" {
        return None;
    }
    Some(value.get_mut("displayed").map_or(Value::Null, Value::take))
}

fn write_report(
    dir: &std::path::Path,
    id: u64,
    log: &SentLog,
    displayed: &Value,
    notes: &crate::notes::Notes,
) {
    let sent: Vec<Value> = log
        .lock()
        .map(|l| {
            l.iter()
                .map(|(f, v)| json!({"frame": f, "viseme": v}))
                .collect()
        })
        .unwrap_or_default();
    let body = json!({"client": id, "sent": sent, "displayed": displayed});
    let path = dir.join(format!("client-{id}.json"));
    if let Err(e) = std::fs::write(&path, body.to_string()) {
        notes.warn(format!("cannot write {}: {e}", path.display()));
    }
}
