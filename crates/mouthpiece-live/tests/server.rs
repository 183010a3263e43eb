//! The server: a slow reader and a client that leaves never hold up the publisher or a good
//! client; the page and its assets are served.

mod common;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use mouthpiece_core::Viseme;
use mouthpiece_live::latency::Timing;
use mouthpiece_live::outputs::server::{self, ServeOptions, StreamInfo};
use mouthpiece_live::ring::InputStats;
use mouthpiece_live::status::Status;
use mouthpiece_live::LiveEvent;
use tokio::sync::broadcast;
use tokio_tungstenite::tungstenite::Message;

fn event(frame: u64) -> Arc<LiveEvent> {
    let now = Instant::now();
    Arc::new(LiveEvent {
        flushed: false,
        frame,
        time: frame as f64 / 24.0,
        viseme: Viseme::ALL[(frame % 12) as usize],
        probabilities: [1.0 / 12.0; 12],
        timing: Timing {
            arrival: now,
            dequeued: now,
            algorithmic_ms: 122.5,
        },
    })
}

fn serve_opts() -> ServeOptions {
    ServeOptions::new(SocketAddr::from(([127, 0, 0, 1], 0)))
}

/// Reads viseme frames until the `end` message.
async fn read_all(addr: SocketAddr) -> Vec<u64> {
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws"))
        .await
        .unwrap();
    let mut frames = vec![];
    while let Some(Ok(msg)) = ws.next().await {
        let Message::Text(t) = msg else { continue };
        let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
        match v["type"].as_str() {
            Some("viseme") => frames.push(v["frame"].as_u64().unwrap()),
            Some("end") => break,
            _ => {}
        }
    }
    frames
}

/// Connects with a tiny receive buffer and then never reads.
async fn stalled_client(
    addr: SocketAddr,
) -> tokio_tungstenite::WebSocketStream<tokio::net::TcpStream> {
    let socket = tokio::net::TcpSocket::new_v4().unwrap();
    socket.set_recv_buffer_size(4096).unwrap();
    let stream = socket.connect(addr).await.unwrap();
    let (ws, _) = tokio_tungstenite::client_async(format!("ws://{addr}/ws"), stream)
        .await
        .unwrap();
    ws
}

#[test]
fn slow_and_leaving_clients_never_stall_the_stream() {
    let rt = tokio::runtime::Runtime::new().unwrap();
    let status = Arc::new(Status::new(Arc::new(InputStats::default())));
    let (hub, _) = broadcast::channel(4096);
    let info = StreamInfo {
        fps: 24,
        algorithmic_ms: 122.5,
    };
    let srv = rt
        .block_on(server::start(
            &serve_opts(),
            info,
            hub.downgrade(),
            status.clone(),
        ))
        .unwrap();
    let addr = srv.addr;
    let _stalled = rt.block_on(stalled_client(addr));
    let good = rt.spawn(read_all(addr));
    let leaving = rt.spawn(async move {
        let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws"))
            .await
            .unwrap();
        for _ in 0..5 {
            ws.next().await;
        }
    });
    rt.block_on(srv.wait_for_clients(3));

    // 20 000 events (≈ 6 MB) at 4 000 a second: far more than the stalled client's socket
    // buffers hold, so its task must block or skip while the others go on.
    const N: u64 = 20_000;
    let started = Instant::now();
    let mut worst_send = Duration::ZERO;
    for frame in 0..N {
        let t = Instant::now();
        let _ = hub.send(event(frame));
        worst_send = worst_send.max(t.elapsed());
        if frame % 40 == 39 {
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    let publish = started.elapsed();
    drop(hub);

    let frames = rt.block_on(good).unwrap();
    assert_eq!(
        frames,
        (0..N).collect::<Vec<_>>(),
        "the good client got every event in order"
    );
    rt.block_on(leaving).unwrap();
    assert!(
        worst_send < Duration::from_millis(50),
        "a send waited {worst_send:?}"
    );
    assert!(
        publish < Duration::from_secs(15),
        "publishing took {publish:?}"
    );
    assert!(
        status.client_count() >= 1,
        "the stalled client is still connected"
    );
    // The stalled client is dropped after the send timeout; finishing does not hang.
    let t = Instant::now();
    rt.block_on(srv.finish(Duration::from_secs(20)));
    assert!(t.elapsed() < Duration::from_secs(15));
    assert_eq!(status.client_count(), 0);
}

#[test]
fn page_assets_and_config_are_served() {
    let rt = tokio::runtime::Runtime::new().unwrap();
    let status = Arc::new(Status::new(Arc::new(InputStats::default())));
    let (hub, _) = broadcast::channel::<Arc<LiveEvent>>(16);
    let info = StreamInfo {
        fps: 30,
        algorithmic_ms: 122.5,
    };
    let srv = rt
        .block_on(server::start(&serve_opts(), info, hub.downgrade(), status))
        .unwrap();
    let addr = srv.addr;
    let (status_line, _, body) = common::http_get(addr, "/", "");
    assert!(status_line.contains("200"), "{status_line}");
    assert!(String::from_utf8_lossy(&body).contains("/assets/live.js"));
    let (_, headers, body) = common::http_get(addr, "/assets/character.js", "");
    assert!(headers.to_lowercase().contains("text/javascript"));
    assert!(String::from_utf8_lossy(&body).contains("W-Oo"));
    let (_, _, body) = common::http_get(addr, "/api/config", "");
    let config: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(config["fps"], 30);
    assert_eq!(config["mouths"], serde_json::Value::Null);
    let (status_line, _, _) = common::http_get(addr, "/mouths/Ah", "");
    assert!(status_line.contains("404"));
    let (status_line, _, _) = common::http_get(addr, "/assets/../../etc/passwd", "");
    assert!(status_line.contains("404"));
    drop(hub);
    rt.block_on(srv.finish(Duration::from_secs(5)));
}

#[test]
fn user_mouth_images_are_served_by_viseme() {
    let dir = tempfile::tempdir().unwrap();
    for v in Viseme::ALL {
        let name: String = v.name().into();
        std::fs::write(
            dir.path().join(format!("{name}.svg")),
            format!("<svg>{name}</svg>"),
        )
        .unwrap();
    }
    let rt = tokio::runtime::Runtime::new().unwrap();
    let status = Arc::new(Status::new(Arc::new(InputStats::default())));
    let (hub, _) = broadcast::channel::<Arc<LiveEvent>>(16);
    let mut opts = serve_opts();
    opts.mouths = Some(dir.path().to_path_buf());
    let info = StreamInfo {
        fps: 24,
        algorithmic_ms: 122.5,
    };
    let srv = rt
        .block_on(server::start(&opts, info, hub.downgrade(), status))
        .unwrap();
    let (_, _, body) = common::http_get(srv.addr, "/api/config", "");
    let config: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(config["mouths"]["W-Oo"], "/mouths/W-Oo");
    let (_, headers, body) = common::http_get(srv.addr, "/mouths/W-Oo", "");
    assert!(headers.to_lowercase().contains("image/svg+xml"));
    assert_eq!(body, b"<svg>W-Oo</svg>");
    drop(hub);
    rt.block_on(srv.finish(Duration::from_secs(5)));
}
