//! `--osc`: OSC over UDP, in three dialects.
//!
//! - `mouthpiece` (our own): `{prefix}/viseme ,siif` (name, index, frame, time),
//!   `{prefix}/probabilities` (12 floats), `{prefix}/open ,f` and `{prefix}/form ,f`.
//! - `vmc` (VSeeFace and other VMC receivers): one bundle per frame with `/VMC/Ext/Blend/Val
//!   ,sf` for each VRM vowel blend shape (A, I, U, E, O by default), then `/VMC/Ext/Blend/Apply`.
//! - `vrchat`: avatar parameters `{prefix}Viseme ,i`, `{prefix}Open ,f` and `{prefix}Form ,f`
//!   (prefix `/avatar/parameters/Mouthpiece`); VRChat's own `Viseme` parameter is read-only, so
//!   the avatar needs these custom parameters.

use std::fmt;
use std::net::SocketAddr;
use std::str::FromStr;
use std::sync::Arc;

use crate::error::{LiveError, Result};
use rosc::{OscBundle, OscMessage, OscPacket, OscTime, OscType};
use tokio::net::UdpSocket;
use tokio::sync::broadcast::error::RecvError;
use tokio::sync::broadcast::Receiver;

use crate::event::LiveEvent;
use crate::mouth;
use crate::notes::Notes;

/// Which messages a target gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OscFormat {
    /// Our own messages (`/mouthpiece/...`).
    Mouthpiece,
    /// VMC blend shapes (VSeeFace and other VMC receivers).
    Vmc,
    /// VRChat avatar parameters.
    Vrchat,
}

impl OscFormat {
    /// Where receivers of the format listen by default.
    pub fn default_addr(self) -> &'static str {
        match self {
            OscFormat::Mouthpiece => "127.0.0.1:9100",
            OscFormat::Vmc => "127.0.0.1:39539",
            OscFormat::Vrchat => "127.0.0.1:9000",
        }
    }
}

/// One destination, written `[FORMAT=]HOST:PORT`, or just `FORMAT` for its usual port.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OscTarget {
    /// The dialect sent.
    pub format: OscFormat,
    /// Where to.
    pub addr: SocketAddr,
}

impl FromStr for OscFormat {
    type Err = LiveError;
    fn from_str(s: &str) -> Result<Self> {
        Ok(match s.to_ascii_lowercase().as_str() {
            "mouthpiece" => OscFormat::Mouthpiece,
            "vmc" => OscFormat::Vmc,
            "vrchat" => OscFormat::Vrchat,
            _ => {
                return Err(LiveError::Usage(format!(
                    "unknown OSC format {s:?} (expected mouthpiece, vmc or vrchat)"
                )))
            }
        })
    }
}

impl FromStr for OscTarget {
    type Err = LiveError;
    fn from_str(s: &str) -> Result<Self> {
        let (format, addr) = match s.split_once('=') {
            Some((f, a)) => (f.parse()?, a.to_string()),
            None => match s.parse::<OscFormat>() {
                Ok(f) => (f, f.default_addr().to_string()),
                Err(_) => (OscFormat::Mouthpiece, s.to_string()),
            },
        };
        let addr = resolve(&addr)?;
        Ok(OscTarget { format, addr })
    }
}

fn resolve(addr: &str) -> Result<SocketAddr> {
    use std::net::ToSocketAddrs;
    let usage = |detail: String| LiveError::Usage(format!("OSC address {addr:?} {detail}"));
    addr.to_socket_addrs()
        .map_err(|e| usage(format!("is not HOST:PORT ({e})")))?
        .next()
        .ok_or_else(|| usage("resolves to nothing".into()))
}

impl fmt::Display for OscTarget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?} → {}", self.format, self.addr)
    }
}

/// The OSC addresses used, all configurable.
#[derive(Debug, Clone)]
pub struct OscAddresses {
    /// Prefix of our own messages (`/mouthpiece`).
    pub mouthpiece: String,
    /// Prefix of the VRChat avatar parameters (`/avatar/parameters/Mouthpiece`).
    pub vrchat: String,
    /// The VMC blend-shape names for the vowels A, I, U, E, O.
    pub vmc_shapes: [String; 5],
}

impl Default for OscAddresses {
    fn default() -> Self {
        OscAddresses {
            mouthpiece: "/mouthpiece".into(),
            vrchat: "/avatar/parameters/Mouthpiece".into(),
            vmc_shapes: ["A", "I", "U", "E", "O"].map(String::from),
        }
    }
}

/// The packets one event becomes for one format.
pub fn packets(format: OscFormat, ev: &LiveEvent, names: &OscAddresses) -> Vec<OscPacket> {
    let v = ev.viseme;
    let msg = |addr: String, args: Vec<OscType>| OscPacket::Message(OscMessage { addr, args });
    match format {
        OscFormat::Mouthpiece => {
            let p = &names.mouthpiece;
            vec![
                msg(
                    format!("{p}/viseme"),
                    vec![
                        OscType::String(v.name().into()),
                        OscType::Int(v.index() as i32),
                        OscType::Int(ev.frame.min(i32::MAX as u64) as i32),
                        OscType::Float(ev.time as f32),
                    ],
                ),
                msg(
                    format!("{p}/probabilities"),
                    ev.probabilities
                        .iter()
                        .map(|&x| OscType::Float(x))
                        .collect(),
                ),
                msg(format!("{p}/open"), vec![OscType::Float(mouth::open(v))]),
                msg(format!("{p}/form"), vec![OscType::Float(mouth::form(v))]),
            ]
        }
        OscFormat::Vmc => {
            let mut content: Vec<OscPacket> = names
                .vmc_shapes
                .iter()
                .zip(mouth::aiueo(v))
                .map(|(name, w)| {
                    msg(
                        "/VMC/Ext/Blend/Val".into(),
                        vec![OscType::String(name.clone()), OscType::Float(w)],
                    )
                })
                .collect();
            content.push(msg("/VMC/Ext/Blend/Apply".into(), vec![]));
            vec![OscPacket::Bundle(OscBundle {
                // "Immediately", as the OSC spec defines the time tag 1.
                timetag: OscTime {
                    seconds: 0,
                    fractional: 1,
                },
                content,
            })]
        }
        OscFormat::Vrchat => {
            let p = &names.vrchat;
            vec![
                msg(format!("{p}Viseme"), vec![OscType::Int(v.index() as i32)]),
                msg(format!("{p}Open"), vec![OscType::Float(mouth::open(v))]),
                msg(format!("{p}Form"), vec![OscType::Float(mouth::form(v))]),
            ]
        }
    }
}

/// Sends every event to every target until the stream ends. A send error (nobody listening
/// yet) is not fatal: UDP receivers come and go.
pub async fn run(
    targets: Vec<OscTarget>,
    names: OscAddresses,
    mut events: Receiver<Arc<LiveEvent>>,
    notes: Notes,
) -> Result<()> {
    let socket = UdpSocket::bind("0.0.0.0:0")
        .await
        .map_err(LiveError::io("cannot open a UDP socket for OSC"))?;
    let mut warned = false;
    loop {
        let ev = match events.recv().await {
            Ok(ev) => ev,
            Err(RecvError::Lagged(_)) => continue,
            Err(RecvError::Closed) => return Ok(()),
        };
        for target in &targets {
            for packet in packets(target.format, &ev, &names) {
                let Ok(bytes) = rosc::encoder::encode(&packet) else {
                    continue;
                };
                if let Err(e) = socket.send_to(&bytes, target.addr).await {
                    if !warned {
                        notes.warn(format!("OSC: cannot send to {}: {e}", target.addr));
                        warned = true;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_parse_with_and_without_format() {
        let t: OscTarget = "vmc=127.0.0.1:39540".parse().unwrap();
        assert_eq!(t.format, OscFormat::Vmc);
        assert_eq!(t.addr.port(), 39540);
        let t: OscTarget = "vrchat".parse().unwrap();
        assert_eq!(t.addr.port(), 9000);
        let t: OscTarget = "127.0.0.1:7000".parse().unwrap();
        assert_eq!(t.format, OscFormat::Mouthpiece);
        assert!("midi=127.0.0.1:1".parse::<OscTarget>().is_err());
        assert!("nonsense".parse::<OscTarget>().is_err());
    }
}
