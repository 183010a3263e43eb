//! The live path end to end on a file: the same events as offline sync, and latency measured.

mod common;

use std::time::Duration;

use common::{fixture, seeded_model, SharedBuf};
use mouthpiece_core::{sync_samples, EngineConfig};
use mouthpiece_live::{Input, LiveOptions, Playback};

fn file_input(realtime: bool) -> Input {
    Input::File {
        path: fixture("audio/clip-16k.wav"),
        playback: Playback {
            realtime,
            block: Duration::from_millis(10),
        },
    }
}

/// The ring buffer, engine thread and JSON output change nothing: a file played with `--fast`
/// gives exactly the visemes `sync` computes offline.
#[test]
fn fast_file_gives_the_offline_visemes_as_json() {
    let model = seeded_model(32);
    let json = SharedBuf::default();
    let mut opts = LiveOptions::new(file_input(false));
    opts.json = Some(Box::new(json.clone()));
    let report = mouthpiece_live::run(model.clone(), opts).unwrap();

    let audio = mouthpiece_io::load_audio(&fixture("audio/clip-16k.wav")).unwrap();
    let offline = sync_samples(&model, EngineConfig::default(), &audio.samples).unwrap();
    let lines = json.lines();
    assert_eq!(lines.len(), offline.len());
    assert_eq!(report.engine.events as usize, offline.len());
    for (line, ev) in lines.iter().zip(&offline) {
        assert_eq!(line["v"], 1);
        assert_eq!(line["type"], "viseme");
        assert_eq!(line["frame"], ev.frame);
        assert_eq!(line["viseme"], ev.viseme.name());
        assert_eq!(line["index"], ev.viseme.index());
        assert_eq!(line["probabilities"].as_array().unwrap().len(), 12);
        // The last frames are flushed at the end of the file: marked, and without a latency.
        match line["flushed"].as_bool() {
            Some(true) => assert!(line.get("latency_ms").is_none()),
            _ => assert!(line["latency_ms"]["algorithmic"].as_f64().unwrap() > 100.0),
        }
    }
    let flushed = lines.iter().filter(|l| l["flushed"] == true).count();
    assert!(
        (1..=12).contains(&flushed),
        "{flushed} flushed frames (the lookahead is about 3 frames)"
    );
    assert_eq!(report.overrun_frames, 0);
}

/// In real time, with the paper-sized model, latency is measured from sample arrival to the
/// event leaving the WebSocket, and its parts add up.
#[test]
fn realtime_file_measures_latency_at_the_websocket() {
    let model = seeded_model(200);
    let mut opts = LiveOptions::new(file_input(true));
    opts.bench = true;
    let report = mouthpiece_live::run(model.clone(), opts).unwrap();
    eprintln!("{report}");
    let ws = report.ws.expect("the benchmark client received events");
    assert_eq!(report.probe_events, Some(report.engine.events));
    // The frames flushed at the end of the file are not live frames: not counted.
    let flushed = report.engine.events - ws.count as u64;
    assert!((1..=12).contains(&flushed), "{flushed} flushed frames");
    let m = ws.mean;
    // Audio arrives before the events drawn from it: no live frame has negative buffering.
    assert!(m.buffering >= 0.0, "{ws}");
    assert!((m.algorithmic - model.latency_ms()).abs() < 1e-6);
    assert!((m.total - m.algorithmic - m.buffering - m.processing).abs() < 1e-6);
    // Loose bounds: the machine running the tests may be busy.
    assert!(m.total >= m.algorithmic - 5.0, "{ws}");
    assert!(
        m.processing >= 0.0 && m.total < m.algorithmic + 250.0,
        "{ws}"
    );
    assert!(report.wall >= Duration::from_secs(6), "real time, not fast");
}
