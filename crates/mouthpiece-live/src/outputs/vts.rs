//! `--vts`: a VTube Studio plugin (public WebSocket API, default `ws://localhost:8001`).
//!
//! On each connection: authenticate with the token stored from last time, or ask for one
//! (`AuthenticationTokenRequest`: the user clicks "Allow" in VTube Studio) and store it; create
//! the custom parameters (`ParameterCreationRequest`, idempotent for the same plugin); then send
//! `InjectParameterDataRequest` for every frame, and again at least every [`KEEPALIVE`] when no
//! frames come, because VTube Studio drops a parameter that is not refreshed within a second.
//! A lost connection is retried with back-off; the stream never waits for VTube Studio.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::error::{LiveError, Result};
use futures_util::{SinkExt, StreamExt};
use mouthpiece_core::Viseme;
use serde_json::{json, Value};
use tokio::net::TcpStream;
use tokio::sync::broadcast::error::RecvError;
use tokio::sync::broadcast::Receiver;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

use crate::event::LiveEvent;
use crate::mouth;
use crate::notes::Notes;

/// VTube Studio's default API address.
pub const DEFAULT_URL: &str = "ws://localhost:8001";
/// The plugin name VTube Studio shows when asking for access.
pub const PLUGIN_NAME: &str = "Mouthpiece";
/// The developer name VTube Studio shows when asking for access.
pub const PLUGIN_DEVELOPER: &str = "Mouthpiece contributors";
/// Values are re-sent at least this often (VTube Studio's limit is one second).
pub const KEEPALIVE: Duration = Duration::from_millis(400);
/// Prefix of the custom parameters: `MouthpieceAh`, …, `MouthpieceOpen`, `MouthpieceForm`.
pub const PARAM_PREFIX: &str = "Mouthpiece";
/// How long the user has to click "Allow" in VTube Studio.
const TOKEN_WAIT: Duration = Duration::from_secs(120);
const REPLY_WAIT: Duration = Duration::from_secs(10);
const MAX_RETRY: Duration = Duration::from_secs(10);

/// How to reach VTube Studio and where the token lives.
#[derive(Debug, Clone)]
pub struct VtsOptions {
    /// VTube Studio's API WebSocket URL.
    pub url: String,
    /// Where the authentication token is kept between sessions.
    pub token_file: PathBuf,
    /// Sent as `faceFound`: true makes VTube Studio treat the face as tracked while we send.
    pub face_found: bool,
}

/// `<config dir>/mouthpiece/vtube-studio-token`.
pub fn default_token_file() -> Option<PathBuf> {
    dirs::config_dir().map(|d| d.join("mouthpiece").join("vtube-studio-token"))
}

/// The custom parameters: one per viseme (1 while it is shown), then mouth open and form.
pub fn parameters() -> Vec<(String, &'static str, f32, f32)> {
    let mut out: Vec<_> = Viseme::ALL
        .iter()
        .map(|&v| {
            let name = format!("{PARAM_PREFIX}{}", mouth::ident(v));
            (
                name,
                "1 while Mouthpiece shows this viseme, else 0",
                0.0,
                1.0,
            )
        })
        .collect();
    out.push((
        format!("{PARAM_PREFIX}Open"),
        "Mouth opening from Mouthpiece lip sync (0 closed, 1 wide open)",
        0.0,
        1.0,
    ));
    out.push((
        format!("{PARAM_PREFIX}Form"),
        "Mouth form from Mouthpiece lip sync (-1 round, 1 wide)",
        -1.0,
        1.0,
    ));
    out
}

/// The injected values for the viseme being shown.
fn values(v: Viseme) -> Value {
    let mut list: Vec<Value> = Viseme::ALL
        .iter()
        .map(|&w| {
            let id = format!("{PARAM_PREFIX}{}", mouth::ident(w));
            json!({"id": id, "value": if w == v { 1.0 } else { 0.0 }})
        })
        .collect();
    list.push(json!({"id": format!("{PARAM_PREFIX}Open"), "value": mouth::open(v)}));
    list.push(json!({"id": format!("{PARAM_PREFIX}Form"), "value": mouth::form(v)}));
    Value::Array(list)
}

/// Runs the plugin until the event stream ends, reconnecting as needed.
pub async fn run(
    opts: VtsOptions,
    mut events: Receiver<Arc<LiveEvent>>,
    notes: Notes,
) -> Result<()> {
    let mut delay = Duration::from_secs(1);
    // The viseme last seen, so that a reconnection picks up where the stream is.
    let mut current = Viseme::REST;
    loop {
        let started = Instant::now();
        match session(&opts, &mut events, &mut current, &notes).await {
            Ok(()) => return Ok(()),
            Err(e) => notes.warn(format!("VTube Studio ({}): {e}; retrying", opts.url)),
        }
        if started.elapsed() > Duration::from_secs(30) {
            delay = Duration::from_secs(1);
        }
        if closed_while_waiting(&mut events, delay, &mut current).await {
            return Ok(());
        }
        delay = (delay * 2).min(MAX_RETRY);
    }
}

/// Waits `delay`, following the events; true if the stream ended meanwhile.
async fn closed_while_waiting(
    events: &mut Receiver<Arc<LiveEvent>>,
    delay: Duration,
    current: &mut Viseme,
) -> bool {
    let until = tokio::time::Instant::now() + delay;
    loop {
        match tokio::time::timeout_at(until, events.recv()).await {
            Err(_) => return false,
            Ok(Err(RecvError::Closed)) => return true,
            Ok(Ok(ev)) => *current = ev.viseme,
            Ok(Err(RecvError::Lagged(_))) => {}
        }
    }
}

type Ws = WebSocketStream<MaybeTlsStream<TcpStream>>;

/// One connection: request/response over the socket.
struct Conn {
    ws: Ws,
    next_id: u64,
}

impl Conn {
    async fn send(&mut self, kind: &str, data: Value) -> Result<String> {
        self.next_id += 1;
        let id = format!("mouthpiece-{}", self.next_id);
        let msg = json!({
            "apiName": "VTubeStudioPublicAPI",
            "apiVersion": "1.0",
            "requestID": id,
            "messageType": kind,
            "data": data,
        });
        self.ws
            .send(Message::text(msg.to_string()))
            .await
            .map_err(|e| peer(format!("cannot send to VTube Studio: {e}")))?;
        Ok(id)
    }

    /// Sends a request and waits for the response with the same `requestID`.
    async fn request(&mut self, kind: &str, data: Value, wait: Duration) -> Result<Value> {
        let id = self.send(kind, data).await?;
        let deadline = tokio::time::Instant::now() + wait;
        loop {
            let msg = tokio::time::timeout_at(deadline, self.ws.next())
                .await
                .map_err(|_| peer(format!("no answer to {kind} within {} s", wait.as_secs())))?;
            let reply = parse(msg)?;
            let Some(reply) = reply else { continue };
            if reply["requestID"].as_str() != Some(id.as_str()) {
                continue;
            }
            return api_result(kind, reply);
        }
    }
}

fn peer(message: String) -> LiveError {
    LiveError::Peer(message)
}

/// A text message as JSON; `None` for control frames and non-JSON text.
fn parse(
    msg: Option<Result<Message, tokio_tungstenite::tungstenite::Error>>,
) -> Result<Option<Value>> {
    match msg {
        None | Some(Ok(Message::Close(_))) => {
            Err(peer("VTube Studio closed the connection".into()))
        }
        Some(Err(e)) => Err(peer(format!("connection to VTube Studio failed: {e}"))),
        Some(Ok(Message::Text(t))) => Ok(serde_json::from_str(t.as_str()).ok()),
        Some(Ok(Message::Binary(b))) => Ok(serde_json::from_slice(&b).ok()),
        Some(Ok(_)) => Ok(None),
    }
}

fn api_result(kind: &str, reply: Value) -> Result<Value> {
    if reply["messageType"] == "APIError" {
        return Err(peer(format!(
            "{kind} failed: {} (error {})",
            reply["data"]["message"].as_str().unwrap_or("no message"),
            reply["data"]["errorID"]
        )));
    }
    Ok(reply["data"].clone())
}

async fn session(
    opts: &VtsOptions,
    events: &mut Receiver<Arc<LiveEvent>>,
    current: &mut Viseme,
    notes: &Notes,
) -> Result<()> {
    let (ws, _) = tokio_tungstenite::connect_async(opts.url.as_str())
        .await
        .map_err(|e| {
            peer(format!(
                "cannot connect (is VTube Studio running, with \"Start API\" switched on?): {e}"
            ))
        })?;
    let mut conn = Conn { ws, next_id: 0 };
    authenticate(&mut conn, &opts.token_file, notes).await?;
    create_parameters(&mut conn).await?;
    notes.status(format!(
        "VTube Studio: connected; sending {PARAM_PREFIX}* parameters"
    ));
    let result = inject(&mut conn, opts, events, current, notes).await;
    let _ = conn.ws.close(None).await;
    result
}

async fn authenticate(conn: &mut Conn, token_file: &Path, notes: &Notes) -> Result<()> {
    if let Some(token) = read_token(token_file) {
        if authenticate_with(conn, &token).await? {
            return Ok(());
        }
        notes.status("VTube Studio refused the stored token (access revoked?); asking again");
        let _ = std::fs::remove_file(token_file);
    }
    notes.status("VTube Studio: click \"Allow\" in VTube Studio to let Mouthpiece in");
    let data = json!({"pluginName": PLUGIN_NAME, "pluginDeveloper": PLUGIN_DEVELOPER});
    let reply = conn
        .request("AuthenticationTokenRequest", data, TOKEN_WAIT)
        .await?;
    let token = reply["authenticationToken"]
        .as_str()
        .filter(|t| !t.is_empty())
        .ok_or_else(|| peer("VTube Studio sent no authentication token".into()))?
        .to_string();
    if let Err(e) = save_token(token_file, &token) {
        notes.warn(format!("cannot store the VTube Studio token: {e}"));
    }
    if !authenticate_with(conn, &token).await? {
        return Err(peer(
            "VTube Studio did not accept the token it just issued".into(),
        ));
    }
    Ok(())
}

async fn authenticate_with(conn: &mut Conn, token: &str) -> Result<bool> {
    let data = json!({
        "pluginName": PLUGIN_NAME,
        "pluginDeveloper": PLUGIN_DEVELOPER,
        "authenticationToken": token,
    });
    let reply = conn
        .request("AuthenticationRequest", data, REPLY_WAIT)
        .await?;
    Ok(reply["authenticated"].as_bool() == Some(true))
}

fn read_token(path: &Path) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let token = text.trim();
    (!token.is_empty()).then(|| token.to_string())
}

fn save_token(path: &Path, token: &str) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(LiveError::io(format!("cannot create {}", dir.display())))?;
    }
    std::fs::write(path, token).map_err(LiveError::io(format!("cannot write {}", path.display())))
}

async fn create_parameters(conn: &mut Conn) -> Result<()> {
    for (name, explanation, min, max) in parameters() {
        let data = json!({
            "parameterName": name,
            "explanation": explanation,
            "min": min,
            "max": max,
            "defaultValue": 0.0,
        });
        conn.request("ParameterCreationRequest", data, REPLY_WAIT)
            .await?;
    }
    Ok(())
}

/// Sends the values of every frame, and re-sends the last ones when frames stop coming.
async fn inject(
    conn: &mut Conn,
    opts: &VtsOptions,
    events: &mut Receiver<Arc<LiveEvent>>,
    current: &mut Viseme,
    notes: &Notes,
) -> Result<()> {
    let mut last_sent = Instant::now() - KEEPALIVE;
    let mut tick = tokio::time::interval(KEEPALIVE / 2);
    let mut reported = 0u32;
    loop {
        tokio::select! {
            ev = events.recv() => match ev {
                Ok(ev) => {
                    *current = ev.viseme;
                    send_values(conn, opts, *current).await?;
                    last_sent = Instant::now();
                }
                Err(RecvError::Lagged(_)) => {}
                Err(RecvError::Closed) => return Ok(()),
            },
            _ = tick.tick() => {
                if last_sent.elapsed() >= KEEPALIVE {
                    send_values(conn, opts, *current).await?;
                    last_sent = Instant::now();
                }
            }
            msg = conn.ws.next() => {
                if let Some(reply) = parse(msg)? {
                    if let Err(e) = api_result("InjectParameterDataRequest", reply) {
                        // Errors repeat every frame: show the first few only.
                        if reported < 3 {
                            notes.warn(format!("VTube Studio: {e}"));
                            reported += 1;
                        }
                    }
                }
            }
        }
    }
}

async fn send_values(conn: &mut Conn, opts: &VtsOptions, v: Viseme) -> Result<()> {
    let data = json!({
        "faceFound": opts.face_found,
        "mode": "set",
        "parameterValues": values(v),
    });
    conn.send("InjectParameterDataRequest", data).await?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_names_satisfy_vtube_studio_rules() {
        let params = parameters();
        assert_eq!(params.len(), 14);
        for (name, explanation, min, max) in params {
            assert!((4..=32).contains(&name.len()), "{name}");
            assert!(name.chars().all(|c| c.is_ascii_alphanumeric()), "{name}");
            assert!(explanation.len() < 256);
            assert!(min < max);
        }
    }

    #[test]
    fn values_are_one_hot_plus_open_and_form() {
        let v = values(Viseme::Ah);
        let list = v.as_array().unwrap();
        assert_eq!(list.len(), 14);
        assert_eq!(list[1]["id"], "MouthpieceAh");
        assert_eq!(list[1]["value"], 1.0);
        assert_eq!(list[0]["value"], 0.0);
        assert_eq!(list[12]["id"], "MouthpieceOpen");
        assert_eq!(list[12]["value"], 1.0);
    }
}
