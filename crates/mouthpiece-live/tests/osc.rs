//! OSC out: a UDP socket receives and decodes our own messages, the VMC bundle and the VRChat
//! avatar parameters, with configurable addresses.

mod common;

use std::net::UdpSocket;
use std::sync::Arc;
use std::time::{Duration, Instant};

use mouthpiece_core::Viseme;
use mouthpiece_live::latency::Timing;
use mouthpiece_live::outputs::osc::{self, OscAddresses, OscFormat, OscTarget};
use mouthpiece_live::LiveEvent;
use rosc::{OscPacket, OscType};
use tokio::sync::broadcast;

fn event(frame: u64, viseme: Viseme) -> Arc<LiveEvent> {
    let now = Instant::now();
    let mut probabilities = [0.0; 12];
    probabilities[viseme.index()] = 1.0;
    Arc::new(LiveEvent {
        flushed: false,
        frame,
        time: frame as f64 / 24.0,
        viseme,
        probabilities,
        timing: Timing {
            arrival: now,
            dequeued: now,
            algorithmic_ms: 122.5,
        },
    })
}

/// Every message received, bundles flattened, with whether it came in a bundle.
fn receive(socket: &UdpSocket, until: Duration) -> Vec<(bool, rosc::OscMessage)> {
    socket
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let end = Instant::now() + until;
    let mut out = vec![];
    let mut buf = [0u8; 4096];
    while Instant::now() < end {
        let Ok(n) = socket.recv(&mut buf) else {
            continue;
        };
        match rosc::decoder::decode_udp(&buf[..n]).unwrap().1 {
            OscPacket::Message(m) => out.push((false, m)),
            OscPacket::Bundle(b) => {
                for p in b.content {
                    if let OscPacket::Message(m) = p {
                        out.push((true, m));
                    }
                }
            }
        }
    }
    out
}

#[test]
fn osc_messages_arrive_decoded_in_all_three_dialects() {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = socket.local_addr().unwrap();
    let targets = [OscFormat::Mouthpiece, OscFormat::Vmc, OscFormat::Vrchat]
        .map(|format| OscTarget { format, addr })
        .to_vec();
    let names = OscAddresses {
        mouthpiece: "/mp".into(),
        vrchat: "/avatar/parameters/Lips".into(),
        ..Default::default()
    };
    let rt = tokio::runtime::Runtime::new().unwrap();
    let (hub, rx) = broadcast::channel(16);
    let task = rt.spawn(osc::run(targets, names, rx, Default::default()));
    std::thread::sleep(Duration::from_millis(100));
    hub.send(event(7, Viseme::Oh)).unwrap();
    let got = receive(&socket, Duration::from_millis(800));
    drop(hub);
    rt.block_on(task).unwrap().unwrap();

    let find = |addr: &str| {
        got.iter()
            .find(|(_, m)| m.addr == addr)
            .unwrap_or_else(|| panic!("no {addr} in {got:?}"))
    };
    let (_, viseme) = find("/mp/viseme");
    assert_eq!(
        viseme.args,
        vec![
            OscType::String("Oh".into()),
            OscType::Int(7),
            OscType::Int(7),
            OscType::Float(7.0 / 24.0)
        ]
    );
    assert_eq!(find("/mp/probabilities").1.args.len(), 12);
    assert!(matches!(find("/mp/open").1.args[..], [OscType::Float(x)] if x > 0.5));

    // VMC: A I U E O values, then Apply, all in one bundle.
    let vmc: Vec<_> = got
        .iter()
        .filter(|(bundled, _)| *bundled)
        .map(|(_, m)| m)
        .collect();
    assert_eq!(vmc.len(), 6, "{vmc:?}");
    let shapes: Vec<_> = vmc[..5]
        .iter()
        .map(|m| (m.addr.as_str(), m.args[0].clone()))
        .collect();
    for ((addr, name), want) in shapes.iter().zip(["A", "I", "U", "E", "O"]) {
        assert_eq!(*addr, "/VMC/Ext/Blend/Val");
        assert_eq!(*name, OscType::String(want.into()));
    }
    assert_eq!(vmc[4].args[1], OscType::Float(1.0), "Oh is the O shape");
    assert_eq!(vmc[5].addr, "/VMC/Ext/Blend/Apply");

    assert_eq!(
        find("/avatar/parameters/LipsViseme").1.args,
        vec![OscType::Int(7)]
    );
    assert!(
        matches!(find("/avatar/parameters/LipsForm").1.args[..], [OscType::Float(x)] if x < 0.0)
    );
}
