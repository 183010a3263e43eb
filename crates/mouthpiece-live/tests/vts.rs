//! The VTube Studio plugin against a stand-in server that speaks the public API: token request,
//! token stored and reused, authentication, parameter creation, injections at the frame rate
//! and the once-a-second keep-alive.

mod common;

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use mouthpiece_core::Viseme;
use mouthpiece_live::latency::Timing;
use mouthpiece_live::outputs::vts::{self, VtsOptions};
use mouthpiece_live::LiveEvent;
use serde_json::{json, Value};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::broadcast;
use tokio::task::JoinHandle;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::WebSocketStream;

const TOKEN: &str = "stand-in-token-42";

type Ws = WebSocketStream<TcpStream>;

async fn recv(ws: &mut Ws) -> Value {
    loop {
        let msg = tokio::time::timeout(Duration::from_secs(10), ws.next())
            .await
            .expect("the plugin went quiet")
            .expect("the plugin closed the connection")
            .unwrap();
        if let Message::Text(t) = msg {
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            assert_eq!(v["apiName"], "VTubeStudioPublicAPI");
            assert_eq!(v["apiVersion"], "1.0");
            return v;
        }
    }
}

async fn reply(ws: &mut Ws, req: &Value, kind: &str, data: Value) {
    let msg = json!({
        "apiName": "VTubeStudioPublicAPI",
        "apiVersion": "1.0",
        "timestamp": 1625405710728u64,
        "requestID": req["requestID"],
        "messageType": kind,
        "data": data,
    });
    ws.send(Message::text(msg.to_string())).await.unwrap();
}

/// Plays VTube Studio for one connection; returns the injections it received with their times.
async fn stand_in(
    listener: &TcpListener,
    expect_token_request: bool,
    injections: usize,
) -> Vec<(Instant, Value)> {
    let mut ws = accept(listener).await;
    let mut req = recv(&mut ws).await;
    if expect_token_request {
        assert_eq!(req["data"]["pluginName"], vts::PLUGIN_NAME);
        assert_eq!(req["data"]["pluginDeveloper"], vts::PLUGIN_DEVELOPER);
        grant_token(&mut ws, &req).await;
        req = recv(&mut ws).await;
    }
    assert_eq!(req["data"]["pluginName"], vts::PLUGIN_NAME);
    authenticate(&mut ws, &req, TOKEN, true).await;

    let mut created = vec![];
    let expected: Vec<String> = vts::parameters().into_iter().map(|p| p.0).collect();
    while created.len() < expected.len() {
        let req = recv(&mut ws).await;
        assert_eq!(req["messageType"], "ParameterCreationRequest", "{req}");
        let d = &req["data"];
        assert!(d["min"].is_number() && d["max"].is_number() && d["defaultValue"].is_number());
        let name = d["parameterName"].as_str().unwrap().to_string();
        reply(
            &mut ws,
            &req,
            "ParameterCreationResponse",
            json!({"parameterName": name}),
        )
        .await;
        created.push(name);
    }
    assert_eq!(
        created, expected,
        "one parameter per viseme, then open and form"
    );

    let mut got = vec![];
    while got.len() < injections {
        let req = recv(&mut ws).await;
        assert_eq!(req["messageType"], "InjectParameterDataRequest", "{req}");
        assert_eq!(req["data"]["mode"], "set");
        let values = req["data"]["parameterValues"].as_array().unwrap();
        assert_eq!(values.len(), created.len());
        for v in values {
            assert!(created.contains(&v["id"].as_str().unwrap().to_string()));
            assert!(v["value"].is_number());
        }
        reply(&mut ws, &req, "InjectParameterDataResponse", json!({})).await;
        got.push((Instant::now(), req["data"].clone()));
    }
    got
}

fn event(frame: u64, viseme: Viseme) -> Arc<LiveEvent> {
    let now = Instant::now();
    Arc::new(LiveEvent {
        flushed: false,
        frame,
        time: frame as f64 / 24.0,
        viseme,
        probabilities: [0.0; 12],
        timing: Timing {
            arrival: now,
            dequeued: now,
            algorithmic_ms: 122.5,
        },
    })
}

/// A stand-in's listening socket and the plugin, started against it and fed from the sender.
async fn start_plugin(
    token_file: &Path,
) -> (
    TcpListener,
    broadcast::Sender<Arc<LiveEvent>>,
    JoinHandle<mouthpiece_live::Result<()>>,
) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let opts = VtsOptions {
        url: format!("ws://{}", listener.local_addr().unwrap()),
        token_file: token_file.to_path_buf(),
        face_found: false,
    };
    let (hub, rx) = broadcast::channel(64);
    let plugin = tokio::spawn(vts::run(opts, rx, Default::default()));
    (listener, hub, plugin)
}

/// Closes the event stream and checks that the plugin then ends cleanly.
async fn stop_plugin(
    hub: broadcast::Sender<Arc<LiveEvent>>,
    plugin: JoinHandle<mouthpiece_live::Result<()>>,
) {
    drop(hub);
    tokio::time::timeout(Duration::from_secs(15), plugin)
        .await
        .unwrap()
        .unwrap()
        .unwrap();
}

/// The plugin's next connection.
async fn accept(listener: &TcpListener) -> Ws {
    let (stream, _) = listener.accept().await.unwrap();
    tokio_tungstenite::accept_async(stream).await.unwrap()
}

/// Checks that `req` authenticates with `token`, and accepts or refuses it.
async fn authenticate(ws: &mut Ws, req: &Value, token: &str, accepted: bool) {
    assert_eq!(req["messageType"], "AuthenticationRequest", "{req}");
    assert_eq!(req["data"]["authenticationToken"], token);
    let reason = if accepted { "ok" } else { "revoked" };
    reply(
        ws,
        req,
        "AuthenticationResponse",
        json!({"authenticated": accepted, "reason": reason}),
    )
    .await;
}

/// Answers a token request with [`TOKEN`].
async fn grant_token(ws: &mut Ws, req: &Value) {
    assert_eq!(req["messageType"], "AuthenticationTokenRequest", "{req}");
    reply(
        ws,
        req,
        "AuthenticationTokenResponse",
        json!({"authenticationToken": TOKEN}),
    )
    .await;
}

#[test]
fn plugin_authenticates_creates_parameters_and_injects() {
    let rt = tokio::runtime::Runtime::new().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let token_file = dir.path().join("config/mouthpiece/vtube-studio-token");
    rt.block_on(async {
        let (listener, hub, plugin) = start_plugin(&token_file).await;

        // Frames at 24 fps while the stand-in records; then silence to see the keep-alive.
        let feeder = tokio::spawn({
            let hub = hub.clone();
            async move {
                for frame in 0..48u64 {
                    let v = if frame < 24 { Viseme::Ah } else { Viseme::WOo };
                    let _ = hub.send(event(frame, v));
                    tokio::time::sleep(Duration::from_millis(1000 / 24)).await;
                }
            }
        });
        let first = stand_in(&listener, true, 30).await;
        feeder.await.unwrap();
        assert_eq!(
            std::fs::read_to_string(&token_file).unwrap(),
            TOKEN,
            "token stored"
        );
        let ah = &first[0].1["parameterValues"];
        let value = |data: &Value, id: &str| {
            data.as_array()
                .unwrap()
                .iter()
                .find(|p| p["id"] == id)
                .unwrap()["value"]
                .as_f64()
                .unwrap()
        };
        assert_eq!(value(ah, "MouthpieceAh"), 1.0);
        assert_eq!(value(ah, "MouthpieceWOo"), 0.0);
        assert!(value(ah, "MouthpieceOpen") > 0.9);

        // The stand-in drops the connection; the plugin comes back, with the stored token this
        // time, and keeps the last values alive with no new frames coming.
        let second = stand_in(&listener, false, 4).await;
        let gaps: Vec<Duration> = second.windows(2).map(|w| w[1].0 - w[0].0).collect();
        assert!(
            gaps.iter().all(|g| *g < Duration::from_millis(1000)),
            "{gaps:?}"
        );
        assert_eq!(value(&second[0].1["parameterValues"], "MouthpieceWOo"), 1.0);

        stop_plugin(hub, plugin).await;
    });
}

#[test]
fn a_refused_token_is_replaced() {
    let rt = tokio::runtime::Runtime::new().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let token_file = dir.path().join("token");
    std::fs::write(&token_file, "revoked").unwrap();
    rt.block_on(async {
        let (listener, hub, plugin) = start_plugin(&token_file).await;
        let mut ws = accept(&listener).await;
        let req = recv(&mut ws).await;
        authenticate(&mut ws, &req, "revoked", false).await;
        let req = recv(&mut ws).await;
        grant_token(&mut ws, &req).await;
        let req = recv(&mut ws).await;
        assert_eq!(req["data"]["authenticationToken"], TOKEN);
        assert_eq!(std::fs::read_to_string(&token_file).unwrap(), TOKEN);
        drop(ws);
        stop_plugin(hub, plugin).await;
    });
}
