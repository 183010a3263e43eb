//! `view`: the comparison page's data and audio, and a screenshot of the page.

mod common;

use std::net::SocketAddr;
use std::sync::mpsc;

use common::{chromium, fixture, http_get, screenshot};
use mouthpiece_live::view::{self, ViewOptions};

#[test]
fn view_serves_tracks_audio_and_page() {
    let dir = tempfile::tempdir().unwrap();
    let ch12 = dir.path().join("model.tsv");
    let rhubarb = dir.path().join("rhubarb.tsv");
    std::fs::write(
        &ch12,
        "0.00\tNeutral\n0.40\tAh\n0.90\tW-Oo\n1.50\tM\n2.00\tNeutral\n",
    )
    .unwrap();
    std::fs::write(&rhubarb, "0.00\tX\n0.35\tD\n0.95\tF\n1.40\tA\n2.00\tX\n").unwrap();
    let opts = ViewOptions {
        notes: Default::default(),
        audio: fixture("audio/clip-16k.wav"),
        cues: vec![ch12, rhubarb],
        addr: SocketAddr::from(([127, 0, 0, 1], 0)),
        set: None,
        mouths: None,
    };
    let state = view::prepare(&opts).unwrap();
    let rt = tokio::runtime::Runtime::new().unwrap();
    let (tx, rx) = mpsc::channel();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let server = rt.spawn(async move {
        view::serve(&opts, state, move |a| tx.send(a).unwrap(), async {
            let _ = stop_rx.await;
        })
        .await
    });
    let addr = rx.recv().unwrap();

    let (_, _, body) = http_get(addr, "/api/view", "");
    let data: serde_json::Value = serde_json::from_slice(&body).unwrap();
    let tracks = data["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), 2);
    assert_eq!(tracks[0]["set"], "ch12");
    assert_eq!(tracks[1]["set"], "rhubarb");
    assert_eq!(tracks[1]["cues"][1]["shape"], "D");
    assert_eq!(
        tracks[1]["cues"][1]["viseme"], "Ah",
        "Rhubarb D is drawn as Ah"
    );
    assert!((data["duration"].as_f64().unwrap() - 7.1).abs() < 0.01);

    let wav = std::fs::read(fixture("audio/clip-16k.wav")).unwrap();
    let (status, headers, body) = http_get(addr, "/audio", "Range: bytes=100-199\r\n");
    assert!(status.contains("206"), "{status}");
    assert!(headers.to_lowercase().contains("content-type: audio/wav"));
    assert_eq!(body, wav[100..200]);

    if let Some(chrome) = chromium() {
        let shot = screenshot(&chrome, &format!("http://{addr}/"), "view.png", (700, 520));
        eprintln!(
            "screenshot: {:?}",
            shot.expect("chromium took a screenshot")
        );
    }
    stop_tx.send(()).unwrap();
    rt.block_on(server).unwrap().unwrap();
}

#[test]
fn unknown_shapes_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.tsv");
    std::fs::write(&bad, "0.00\tX\n0.50\tQ\n1.00\tX\n").unwrap();
    let opts = ViewOptions {
        notes: Default::default(),
        audio: fixture("audio/clip-16k.wav"),
        cues: vec![bad],
        addr: SocketAddr::from(([127, 0, 0, 1], 0)),
        set: None,
        mouths: None,
    };
    let err = view::prepare(&opts).err().expect("Q is no shape");
    assert!(format!("{err:#}").contains("\"Q\""), "{err:#}");
}
