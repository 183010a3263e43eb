//! Events as the live outputs see them, and their JSON wire format (schema version 1).
//!
//! The engine thread publishes each [`LiveEvent`] once on a broadcast channel (the [`Hub`]);
//! every output subscribes. A broadcast send never waits, and a receiver that falls more than
//! the channel's capacity behind skips to the newest events, so no output can stall the engine
//! or another output.

use std::sync::Arc;
use std::time::Instant;

use mouthpiece_core::{Viseme, NUM_VISEMES};
use serde::Serialize;
use tokio::sync::broadcast;

use crate::latency::{LatencyBreakdown, Timing};

/// The version of the JSON messages (`"v"`); bumped on any incompatible change.
pub const SCHEMA_VERSION: u32 = 1;

/// One output frame of the live stream.
#[derive(Debug, Clone)]
pub struct LiveEvent {
    /// Output frame index since the start of the session.
    pub frame: u64,
    /// Frame start in seconds of session time (`frame / fps`).
    pub time: f64,
    /// The viseme to show from this frame on.
    pub viseme: Viseme,
    /// The model's class probabilities for the frame, in viseme index order.
    pub probabilities: [f32; NUM_VISEMES],
    /// When its audio arrived and was taken off the ring, for the latency figures.
    pub timing: Timing,
    /// Emitted when the input ended (end of file, Ctrl-C) by feeding silence through the
    /// lookahead: no audio was waited for, so its latency is not a live one and is neither sent
    /// nor counted.
    pub flushed: bool,
}

/// Sender side of the event channel.
pub type Hub = broadcast::Sender<Arc<LiveEvent>>;

/// How many events a receiver may fall behind before it skips (about 5 s at 24 fps).
pub const HUB_CAPACITY: usize = 128;

#[derive(Serialize)]
struct WireViseme<'a> {
    v: u32,
    #[serde(rename = "type")]
    kind: &'static str,
    frame: u64,
    time: f64,
    viseme: &'a str,
    index: usize,
    probabilities: [f32; NUM_VISEMES],
    #[serde(skip_serializing_if = "Option::is_none")]
    latency_ms: Option<LatencyBreakdown>,
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    flushed: bool,
}

impl LiveEvent {
    /// The event's JSON message, with latency measured as of `out` (just before it is sent);
    /// a flushed event says so instead.
    pub fn to_json(&self, out: Instant) -> String {
        let wire = WireViseme {
            v: SCHEMA_VERSION,
            kind: "viseme",
            frame: self.frame,
            time: round(self.time, 1e6),
            viseme: self.viseme.name(),
            index: self.viseme.index(),
            probabilities: self.probabilities.map(|p| round(p as f64, 1e4) as f32),
            latency_ms: (!self.flushed).then(|| round_breakdown(self.timing.breakdown(out))),
            flushed: self.flushed,
        };
        serde_json::to_string(&wire).unwrap_or_default()
    }
}

/// The first message on a WebSocket: what the stream is.
pub fn hello_json(fps: u32, algorithmic_ms: f64) -> String {
    let names: Vec<&str> = Viseme::ALL.iter().map(|v| v.name()).collect();
    serde_json::json!({
        "v": SCHEMA_VERSION,
        "type": "hello",
        "fps": fps,
        "visemes": names,
        "rest": Viseme::REST.name(),
        "algorithmic_latency_ms": round(algorithmic_ms, 10.0),
    })
    .to_string()
}

/// The last message on a WebSocket: the input ended; `skipped` events were dropped for this
/// client because it read too slowly.
pub fn end_json(skipped: u64) -> String {
    serde_json::json!({"v": SCHEMA_VERSION, "type": "end", "skipped": skipped}).to_string()
}

/// A change of the input's state (`--json`): `problem` is what is wrong with it now (a lost
/// device, retried), or `None` once it delivers audio again.
pub fn input_json(problem: Option<&str>) -> String {
    let mut message =
        serde_json::json!({"v": SCHEMA_VERSION, "type": "input", "ok": problem.is_none()});
    if let Some(p) = problem {
        message["problem"] = p.into();
    }
    message.to_string()
}

/// `x` to the nearest 1/`scale`. JSON has no NaN or infinity (serde_json writes `null`, which a
/// client reading numbers refuses), so a non-finite value is sent as 0; found by the
/// `ws_message` fuzz target.
fn round(x: f64, scale: f64) -> f64 {
    let r = (x * scale).round() / scale;
    match (r.is_finite(), x.is_finite()) {
        (true, _) => r,
        (false, true) => x,
        (false, false) => 0.0,
    }
}

fn round_breakdown(b: LatencyBreakdown) -> LatencyBreakdown {
    LatencyBreakdown {
        total: round(b.total, 100.0),
        algorithmic: round(b.algorithmic, 100.0),
        buffering: round(b.buffering, 100.0),
        processing: round(b.processing, 100.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn input_messages_say_whether_the_input_works_and_what_is_wrong() {
        let lost: serde_json::Value = serde_json::from_str(&input_json(Some("lost"))).unwrap();
        assert_eq!(
            lost,
            serde_json::json!({"v": 1, "type": "input", "ok": false, "problem": "lost"})
        );
        let back: serde_json::Value = serde_json::from_str(&input_json(None)).unwrap();
        assert_eq!(
            back,
            serde_json::json!({"v": 1, "type": "input", "ok": true})
        );
    }

    #[test]
    fn a_flushed_event_is_marked_and_carries_no_latency() {
        let t0 = Instant::now();
        let ev = LiveEvent {
            flushed: true,
            frame: 3,
            time: 0.125,
            viseme: Viseme::REST,
            probabilities: [0.0; NUM_VISEMES],
            timing: Timing {
                arrival: t0,
                dequeued: t0,
                algorithmic_ms: 122.5,
            },
        };
        let v: serde_json::Value = serde_json::from_str(&ev.to_json(t0)).unwrap();
        assert_eq!(v["flushed"], true);
        assert!(v.get("latency_ms").is_none(), "{v}");
    }

    #[test]
    fn viseme_message_follows_schema_v1() {
        let t0 = Instant::now();
        let mut probabilities = [0.0; NUM_VISEMES];
        probabilities[1] = 0.912_345;
        let ev = LiveEvent {
            flushed: false,
            frame: 12,
            time: 0.5,
            viseme: Viseme::Ah,
            probabilities,
            timing: Timing {
                arrival: t0,
                dequeued: t0 + Duration::from_millis(125),
                algorithmic_ms: 122.5,
            },
        };
        let json = ev.to_json(t0 + Duration::from_millis(126));
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["v"], 1);
        assert_eq!(v["type"], "viseme");
        assert_eq!(v["frame"], 12);
        assert_eq!(v["time"], 0.5);
        assert_eq!(v["viseme"], "Ah");
        assert_eq!(v["index"], 1);
        assert_eq!(v["probabilities"].as_array().unwrap().len(), 12);
        assert!((v["probabilities"][1].as_f64().unwrap() - 0.9123).abs() < 1e-6);
        assert_eq!(v["latency_ms"]["total"], 126.0);
        assert_eq!(v["latency_ms"]["algorithmic"], 122.5);
        assert_eq!(v["latency_ms"]["processing"], 1.0);
        assert_eq!(v["latency_ms"]["buffering"], 2.5);
    }

    #[test]
    fn non_finite_numbers_are_sent_as_zero_not_null() {
        let t0 = Instant::now();
        let mut probabilities = [f32::NAN; NUM_VISEMES];
        probabilities[1] = f32::INFINITY;
        probabilities[2] = 3e38;
        let ev = LiveEvent {
            flushed: false,
            frame: 1,
            time: 1.0 / 24.0,
            viseme: Viseme::Ah,
            probabilities,
            timing: Timing {
                arrival: t0,
                dequeued: t0,
                algorithmic_ms: f64::NAN,
            },
        };
        let json = ev.to_json(t0);
        assert!(!json.contains("null"), "{json}");
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["probabilities"][0], 0.0);
        assert_eq!(v["probabilities"][1], 0.0);
        assert!(v["probabilities"][2].as_f64().unwrap() > 2.9e38);
        assert_eq!(v["latency_ms"]["algorithmic"], 0.0);
    }

    #[test]
    fn hello_lists_the_visemes() {
        let v: serde_json::Value = serde_json::from_str(&hello_json(24, 122.5)).unwrap();
        assert_eq!(v["type"], "hello");
        assert_eq!(v["visemes"][11], "W-Oo");
        assert_eq!(v["fps"], 24);
    }
}
