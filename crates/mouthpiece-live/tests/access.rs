//! Who may use the server: loopback by default, a token to listen anywhere else (401 without
//! it, on HTTP and WebSocket alike, from a header or the URL), 403 for WebSocket handshakes
//! from pages of other sites and for requests to names that could be rebound DNS.

mod common;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use futures_util::StreamExt;
use mouthpiece_live::outputs::access::Origin;
use mouthpiece_live::outputs::server::{self, ServeOptions, Server, StreamInfo, DEFAULT_ADDR};
use mouthpiece_live::ring::InputStats;
use mouthpiece_live::status::Status;
use mouthpiece_live::LiveEvent;
use tokio::runtime::Runtime;
use tokio::sync::broadcast;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::{Error, Message};

const TOKEN: &str = "test-token-0123";

/// A running server and what keeps its stream open.
struct Running {
    rt: Runtime,
    srv: Option<Server>,
    _hub: broadcast::Sender<Arc<LiveEvent>>,
}

impl Running {
    fn addr(&self) -> SocketAddr {
        self.srv.as_ref().map(|s| s.addr).unwrap()
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        if let Some(srv) = self.srv.take() {
            self.rt.block_on(srv.finish(Duration::from_millis(100)));
        }
    }
}

fn try_start(
    opts: &ServeOptions,
) -> (
    mouthpiece_live::Result<Server>,
    Runtime,
    broadcast::Sender<Arc<LiveEvent>>,
) {
    let rt = Runtime::new().unwrap();
    let status = Arc::new(Status::new(Arc::new(InputStats::default())));
    let (hub, _) = broadcast::channel(16);
    let info = StreamInfo {
        fps: 24,
        algorithmic_ms: 122.5,
    };
    let srv = rt.block_on(server::start(opts, info, hub.downgrade(), status));
    (srv, rt, hub)
}

fn start(opts: &ServeOptions) -> Running {
    let (srv, rt, hub) = try_start(opts);
    Running {
        rt,
        srv: Some(srv.unwrap()),
        _hub: hub,
    }
}

fn loopback() -> ServeOptions {
    ServeOptions::new(SocketAddr::from(([127, 0, 0, 1], 0)))
}

fn with_token() -> ServeOptions {
    let mut opts = loopback();
    opts.token = Some(TOKEN.into());
    opts
}

/// Opens `/ws{query}` with extra headers: the first message's type, or the refusal's status.
fn ws(run: &Running, query: &str, headers: &[(&'static str, &str)]) -> Result<String, u16> {
    let mut request = format!("ws://{}/ws{query}", run.addr())
        .into_client_request()
        .unwrap();
    for (name, value) in headers {
        request
            .headers_mut()
            .insert(*name, HeaderValue::from_str(value).unwrap());
    }
    run.rt.block_on(async {
        match tokio_tungstenite::connect_async(request).await {
            Ok((mut ws, _)) => match ws.next().await {
                Some(Ok(Message::Text(t))) => {
                    let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
                    Ok(v["type"].as_str().unwrap_or_default().to_string())
                }
                other => panic!("no first message: {other:?}"),
            },
            Err(Error::Http(response)) => Err(response.status().as_u16()),
            Err(e) => panic!("handshake failed: {e}"),
        }
    })
}

fn status_of(addr: SocketAddr, path: &str, extra: &str) -> u16 {
    let (line, _, _) = common::http_get(addr, path, extra);
    line.split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0)
}

#[test]
fn the_default_address_is_loopback() {
    assert!(ServeOptions::default().addr.ip().is_loopback());
    assert_eq!(ServeOptions::default().addr.to_string(), DEFAULT_ADDR);
    assert!(ServeOptions::default().check().is_ok());
}

#[test]
fn serving_beyond_loopback_needs_a_token() {
    let mut opts = ServeOptions::new(SocketAddr::from(([0, 0, 0, 0], 0)));
    let (refused, _rt, _hub) = try_start(&opts);
    let err = refused.err().expect("refused without a token").to_string();
    assert!(err.contains("--token") && err.contains("0.0.0.0"), "{err}");

    opts.token = Some(TOKEN.into());
    let run = start(&opts);
    let port = run.addr().port();
    let local = SocketAddr::from(([127, 0, 0, 1], port));
    assert_eq!(status_of(local, "/", ""), 401);
    assert_eq!(status_of(local, &format!("/?token={TOKEN}"), ""), 200);
}

#[test]
fn weak_tokens_and_tokenless_debug_reports_are_refused() {
    let mut opts = loopback();
    opts.token = Some("short".into());
    assert!(try_start(&opts).0.is_err());
    let mut opts = loopback();
    opts.debug_reports = Some(std::env::temp_dir());
    let err = try_start(&opts).0.err().expect("refused").to_string();
    assert!(err.contains("token"), "{err}");
}

#[test]
fn http_endpoints_need_the_token() {
    let run = start(&with_token());
    let addr = run.addr();
    let (line, headers, body) = common::http_get(addr, "/", "");
    assert!(line.contains("401"), "{line}");
    assert!(headers.to_lowercase().contains("www-authenticate: bearer"));
    assert!(String::from_utf8_lossy(&body).contains("?token=TOKEN"));
    assert_eq!(status_of(addr, "/api/config", ""), 401);
    assert_eq!(status_of(addr, "/mouths/Ah", ""), 401);
    assert_eq!(
        status_of(addr, "/", "Authorization: Bearer wrong-token-0123\r\n"),
        401
    );
    assert_eq!(status_of(addr, "/?token=wrong-token-0123", ""), 401);
    assert_eq!(status_of(addr, "/?token=", ""), 401);
    let bearer = format!("Authorization: Bearer {TOKEN}\r\n");
    assert_eq!(status_of(addr, "/", &bearer), 200);
    assert_eq!(status_of(addr, "/api/config", &bearer), 200);
    assert_eq!(
        status_of(addr, &format!("/?size=300&token={TOKEN}"), ""),
        200
    );
    // The built-in scripts are public: a <script src> cannot carry the token.
    assert_eq!(status_of(addr, "/assets/live.js", ""), 200);
}

#[test]
fn the_websocket_needs_the_token() {
    let run = start(&with_token());
    assert_eq!(ws(&run, "", &[]), Err(401));
    assert_eq!(ws(&run, "?token=wrong-token-0123", &[]), Err(401));
    let wrong = [("authorization", "Bearer wrong-token-0123")];
    assert_eq!(ws(&run, "", &wrong), Err(401));
    assert_eq!(
        ws(&run, &format!("?token={TOKEN}"), &[]),
        Ok("hello".into())
    );
    let right = format!("Bearer {TOKEN}");
    assert_eq!(
        ws(&run, "", &[("authorization", &right)]),
        Ok("hello".into())
    );
    // The token, percent-encoded as a page would send it.
    let run = start(&ServeOptions {
        token: Some("a+b/c%d&e".into()),
        ..loopback()
    });
    assert_eq!(
        ws(&run, "?token=a%2Bb%2Fc%25d%26e", &[]),
        Ok("hello".into())
    );
    assert_eq!(ws(&run, "?token=a+b/c%25d%26e", &[]), Ok("hello".into()));
}

#[test]
fn websocket_handshakes_from_other_sites_are_refused() {
    let mut opts = loopback();
    opts.allow_origins = vec!["http://studio.example:8000".parse::<Origin>().unwrap()];
    let run = start(&opts);
    let port = run.addr().port();
    let origin = |o: &str| ws(&run, "", &[("origin", o)]);
    assert_eq!(origin("http://evil.example"), Err(403));
    assert_eq!(origin("https://evil.example"), Err(403));
    assert_eq!(origin("null"), Err(403));
    assert_eq!(origin(&format!("http://127.0.0.1:{}", port + 1)), Err(403));
    assert_eq!(
        origin(&format!("http://127.0.0.1:{port}")),
        Ok("hello".into())
    );
    assert_eq!(
        origin(&format!("http://localhost:{port}")),
        Ok("hello".into())
    );
    assert_eq!(origin("http://studio.example:8000"), Ok("hello".into()));
    assert_eq!(
        ws(&run, "", &[]),
        Ok("hello".into()),
        "no Origin: OBS, native clients"
    );
}

#[test]
fn a_rebound_dns_name_is_refused() {
    let run = start(&loopback());
    let addr = run.addr();
    let host = |h: &str| format!("Host: {h}\r\n");
    // http_get sends its own Host first; a second one makes the request invalid, so send raw.
    assert_eq!(
        raw_status(addr, &host(&format!("evil.example:{}", addr.port()))),
        403
    );
    assert_eq!(
        raw_status(addr, &host(&format!("localhost:{}", addr.port()))),
        200
    );
    assert_eq!(raw_status(addr, &host(&addr.to_string())), 200);
}

/// GET / with exactly the given headers.
fn raw_status(addr: SocketAddr, headers: &str) -> u16 {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(s, "GET / HTTP/1.1\r\n{headers}Connection: close\r\n\r\n").unwrap();
    let mut raw = vec![];
    s.read_to_end(&mut raw).unwrap();
    let head = String::from_utf8_lossy(&raw);
    head.split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0)
}

#[test]
fn mouth_image_urls_carry_the_token() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("Neutral.svg"), "<svg/>").unwrap();
    let mut opts = with_token();
    opts.mouths = Some(dir.path().to_path_buf());
    let run = start(&opts);
    let addr = run.addr();
    let (_, _, body) = common::http_get(addr, &format!("/api/config?token={TOKEN}"), "");
    let config: serde_json::Value = serde_json::from_slice(&body).unwrap();
    let url = config["mouths"]["Ah"].as_str().unwrap().to_string();
    assert_eq!(url, format!("/mouths/Ah?token={TOKEN}"));
    assert_eq!(status_of(addr, &url, ""), 200);
    assert_eq!(status_of(addr, "/mouths/Ah", ""), 401);
}
