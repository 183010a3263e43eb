//! The OBS page in headless Chromium, with `--input FILE --serve`: the sequence of visemes the
//! page displayed (read back from its drawing) equals the sequence the server sent, and
//! screenshots of the characters are saved under target/ for a person to look at.

mod common;

use std::net::SocketAddr;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::{chromium, chromium_args, fixture, screenshot, seeded_model, SharedBuf};
use mouthpiece_live::outputs::server::ServeOptions;
use mouthpiece_live::{Input, LiveOptions, Playback};

/// The server's access token (with characters that must be escaped in a URL).
const TOKEN: &str = "browser+test/token";

struct Browser(Child);

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn page_displays_exactly_the_visemes_the_server_sent() {
    let Some(chrome) = chromium() else { return };
    let reports = tempfile::tempdir().unwrap();
    let json = SharedBuf::default();
    let mut opts = LiveOptions::new(Input::File {
        path: fixture("audio/clip-16k.wav"),
        playback: Playback::default(),
    });
    opts.json = Some(Box::new(json.clone()));
    // Debug reports need a token; the page is given it in its URL only, as OBS would be, so
    // this also checks that the page passes it on to /api/config and /ws.
    let mut serve = ServeOptions::new(SocketAddr::from(([127, 0, 0, 1], 0)));
    serve.debug_reports = Some(reports.path().to_path_buf());
    serve.token = Some(TOKEN.into());
    opts.serve = Some(serve);
    opts.wait_for_client = true;
    let (tx, rx) = mpsc::channel();
    opts.on_ready = Some(Box::new(move |addr| tx.send(addr).unwrap()));
    let model = seeded_model(64);
    let session = std::thread::spawn(move || mouthpiece_live::run(model, opts));
    let addr = rx.recv_timeout(Duration::from_secs(30)).unwrap().unwrap();

    // Static screenshots first: they do not connect, so the stream has not started yet.
    let shots = [
        ("sheet-pip.png", "/?sheet=1&size=200", (1150, 780)),
        (
            "sheet-bolt.png",
            "/?sheet=1&size=200&character=bolt",
            (1150, 780),
        ),
        (
            "pose-ah.png",
            "/?pose=Ah&size=400&names=1&bg=00b140",
            (340, 440),
        ),
    ];
    for (file, path, size) in shots {
        let url = format!("http://{addr}{path}&token={TOKEN}");
        let shot = screenshot(&chrome, &url, file, size);
        eprintln!(
            "screenshot: {:?}",
            shot.expect("chromium took a screenshot")
        );
    }

    let profile = tempfile::tempdir().unwrap();
    let _browser = Browser(
        Command::new(&chrome)
            .args(chromium_args(profile.path()))
            .arg("--remote-debugging-port=0")
            .arg(format!("http://{addr}/?size=300&token={TOKEN}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let deadline = Instant::now() + Duration::from_secs(90);
    while !session.is_finished() {
        assert!(Instant::now() < deadline, "the session did not end");
        std::thread::sleep(Duration::from_millis(100));
    }
    let report = session.join().unwrap().unwrap();

    let path = reports.path().join("client-1.json");
    let text = std::fs::read_to_string(&path).expect("the page sent its report");
    let r: serde_json::Value = serde_json::from_str(&text).unwrap();
    let seq = |v: &serde_json::Value| -> Vec<(u64, String)> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|e| {
                (
                    e["frame"].as_u64().unwrap(),
                    e["viseme"].as_str().unwrap().to_string(),
                )
            })
            .collect()
    };
    let sent = seq(&r["sent"]);
    let displayed = seq(&r["displayed"]);
    let emitted: Vec<(u64, String)> = json
        .lines()
        .iter()
        .map(|l| {
            (
                l["frame"].as_u64().unwrap(),
                l["viseme"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(
        sent.len() as u64,
        report.engine.events,
        "nothing was skipped"
    );
    assert_eq!(displayed, sent, "the page displayed what the server sent");
    assert_eq!(sent, emitted, "the server sent what the engine emitted");
    let distinct: std::collections::BTreeSet<_> = displayed.iter().map(|d| &d.1).collect();
    assert!(distinct.len() > 1, "the mouth moved: {distinct:?}");
    eprintln!("{report}");
}
