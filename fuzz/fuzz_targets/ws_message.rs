//! What the `--serve` server takes from the network, and what its clients parse:
//! - selector 0: a WebSocket text message from a client (the only one read is a debug report);
//! - selector 1: a handshake's Host, Origin, Authorization and query (split at 0xFF bytes),
//!   through the access rules, with and without a token;
//! - selector 2: a schema-v1 `viseme` event built from the bytes, written as the server sends
//!   it and read back as a strictly typed client would.
#![no_main]

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use libfuzzer_sys::fuzz_target;
use mouthpiece_core::Viseme;
use mouthpiece_live::latency::Timing;
use mouthpiece_live::outputs::access::{self, Access, Origin, RequestParts, Verdict};
use mouthpiece_live::outputs::server::parse_report;
use mouthpiece_live::LiveEvent;
use serde::Deserialize;

const TOKEN: &str = "fuzz-token+1/%";

fuzz_target!(|data: &[u8]| {
    let Some((&selector, bytes)) = data.split_first() else {
        return;
    };
    match selector % 3 {
        0 => client_message(bytes),
        1 => handshake(bytes),
        _ => event_round_trip(bytes),
    }
});

fn client_message(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    if let Some(displayed) = parse_report(&text) {
        let value: serde_json::Value = serde_json::from_str(&text).expect("a report is JSON");
        assert_eq!(value["type"], "report");
        assert_eq!(value["displayed"], displayed);
    }
}

fn handshake(bytes: &[u8]) {
    let mut parts = bytes.split(|&b| b == 0xFF);
    let mut next = || parts.next().filter(|p| !p.is_empty());
    let (host, origin, authorization) = (next(), next(), next());
    let query = next().and_then(|q| std::str::from_utf8(q).ok());
    let req = RequestParts {
        host,
        origin,
        authorization,
        query,
    };
    let extra: Vec<Origin> = origin
        .and_then(|o| std::str::from_utf8(o).ok())
        .and_then(Origin::parse)
        .into_iter()
        .collect();
    let local: SocketAddr = "127.0.0.1:7890".parse().unwrap();
    let any: SocketAddr = "0.0.0.0:7890".parse().unwrap();
    let open = Access::new(local, None, &[]);
    let _ = open.check(&req);
    // An origin that is explicitly allowed is never refused for being foreign.
    let allowing = Access::new(local, None, &extra);
    if !extra.is_empty() {
        assert_ne!(allowing.check(&req), Verdict::ForeignOrigin);
    }
    let guarded = Access::new(any, Some(TOKEN.into()), &extra);
    if guarded.check(&req) == Verdict::Allowed {
        let by_header = authorization.and_then(access::bearer_token) == Some(TOKEN.as_bytes());
        let by_query = query.and_then(access::query_token).as_deref() == Some(TOKEN.as_bytes());
        assert!(by_header || by_query, "allowed without the token: {req:?}");
    }
    origin_round_trip(origin);
    if let Some(q) = query {
        let decoded = access::query_token(&format!("token={}", access::percent_encode(q)));
        assert_eq!(decoded.as_deref(), Some(q.as_bytes()));
    }
}

fn origin_round_trip(origin: Option<&[u8]>) {
    let Some(o) = origin.and_then(|o| std::str::from_utf8(o).ok()) else {
        return;
    };
    if let Some(parsed) = Origin::parse(o) {
        assert_eq!(Origin::parse(&parsed.to_string()), Some(parsed));
    }
}

/// The `viseme` message as a client that trusts the schema reads it: every number a number.
#[derive(Deserialize)]
#[allow(dead_code)]
struct ClientViseme {
    v: u32,
    #[serde(rename = "type")]
    kind: String,
    frame: u64,
    time: f64,
    viseme: String,
    index: usize,
    probabilities: [f32; 12],
    latency_ms: ClientLatency,
}

#[derive(Deserialize)]
#[allow(dead_code)]
struct ClientLatency {
    total: f64,
    algorithmic: f64,
    buffering: f64,
    processing: f64,
}

fn take<const N: usize>(bytes: &mut &[u8]) -> [u8; N] {
    let mut out = [0; N];
    let n = bytes.len().min(N);
    out[..n].copy_from_slice(&bytes[..n]);
    *bytes = &bytes[n..];
    out
}

fn event_round_trip(mut bytes: &[u8]) {
    let frame = u64::from_le_bytes(take(&mut bytes));
    let fps = [24, 25, 30, 60][take::<1>(&mut bytes)[0] as usize % 4];
    let viseme = Viseme::ALL[take::<1>(&mut bytes)[0] as usize % 12];
    let mut probabilities = [0f32; 12];
    for p in &mut probabilities {
        *p = f32::from_le_bytes(take(&mut bytes));
    }
    let algorithmic_ms = f64::from_le_bytes(take(&mut bytes));
    let [a, b] = take::<2>(&mut bytes);
    let arrival = Instant::now();
    let dequeued = arrival + Duration::from_micros(a as u64 * 100);
    let out = dequeued + Duration::from_micros(b as u64 * 100);
    let event = LiveEvent {
        flushed: false,
        frame,
        time: frame as f64 / fps as f64,
        viseme,
        probabilities,
        timing: Timing {
            arrival,
            dequeued,
            algorithmic_ms,
        },
    };
    let json = event.to_json(out);
    let read: ClientViseme =
        serde_json::from_str(&json).unwrap_or_else(|e| panic!("a client cannot read {json}: {e}"));
    assert_eq!((read.v, read.kind.as_str()), (1, "viseme"));
    assert_eq!(read.frame, frame);
    assert_eq!(
        (read.viseme.as_str(), read.index),
        (viseme.name(), viseme.index())
    );
    for (sent, got) in probabilities.iter().zip(read.probabilities) {
        if sent.is_finite() && sent.abs() < 1e30 {
            assert!(
                (sent - got).abs() <= 1e-4 + sent.abs() * 1e-6,
                "{sent} sent as {got}"
            );
        }
    }
}
