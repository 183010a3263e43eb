//! The benchmark's own WebSocket client: connects to `/ws` and reads every message until the
//! stream ends, so that latency is measured where events really leave the server.

use std::net::SocketAddr;

use crate::error::{LiveError, Result};
use futures_util::StreamExt;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::Message;

/// Reads until the `end` message; returns the number of viseme events received. `token`: the
/// server's access token, if it has one.
pub async fn run(addr: SocketAddr, token: Option<String>) -> Result<u64> {
    let peer = |what: &str| {
        let what = what.to_string();
        move |e: &dyn std::fmt::Display| {
            LiveError::Peer(format!("the benchmark client {what}: {e}"))
        }
    };
    let mut request = format!("ws://{addr}/ws")
        .into_client_request()
        .map_err(|e| peer("has a bad address")(&e))?;
    if let Some(token) = token {
        let bearer = HeaderValue::from_str(&format!("Bearer {token}"))
            .map_err(|e| peer("cannot send the token")(&e))?;
        request.headers_mut().insert("authorization", bearer);
    }
    let (mut ws, _) = tokio_tungstenite::connect_async(request)
        .await
        .map_err(|e| peer("cannot connect")(&e))?;
    let mut events = 0;
    while let Some(msg) = ws.next().await {
        let Message::Text(text) = msg.map_err(|e| peer("lost the connection")(&e))? else {
            continue;
        };
        if text.as_str().contains(r#""type":"viseme""#) {
            events += 1;
        } else if text.as_str().contains(r#""type":"end""#) {
            break;
        }
    }
    let _ = ws.close(None).await;
    Ok(events)
}
