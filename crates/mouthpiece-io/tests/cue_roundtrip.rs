//! Every cue format reads back what it wrote.

use mouthpiece_core::Fps;
use proptest::prelude::*;

use mouthpiece_io::cues::{
    cues_to_string, read_cues, read_cues_file, read_cues_with, sample_at_frames, CueFormat,
    CueTrack, ReadOptions, WriteOptions,
};

const SHAPES: [&str; 9] = ["A", "B", "C", "D", "E", "F", "G", "H", "X"];

/// A track on the centisecond grid, `step_cs` apart at the finest, with no two neighbouring
/// cues of the same shape: exactly what Rhubarb's formats can represent.
fn track_strategy(step_cs: u32) -> impl Strategy<Value = CueTrack> {
    prop::collection::vec((1u32..40, 0usize..8), 0..40).prop_map(move |steps| {
        let mut starts = Vec::new();
        let mut at = 0u32;
        let mut prev = 8; // "X" first, as Rhubarb starts
        for (len, pick) in steps {
            starts.push((f64::from(at) / 100.0, SHAPES[prev]));
            at += len * step_cs;
            prev = if pick >= prev { pick + 1 } else { pick };
        }
        let duration = f64::from(at) / 100.0;
        CueTrack::from_starts("clip.wav", duration, starts)
    })
}

fn round_trip(track: &CueTrack, format: CueFormat, fps: Fps) -> CueTrack {
    let write = WriteOptions {
        dat_fps: fps,
        ..WriteOptions::default()
    };
    let read = ReadOptions {
        dat_fps: fps,
        ..ReadOptions::default()
    };
    let text = cues_to_string(track, format, &write).unwrap();
    read_cues_with(&text, format, "rt", &read).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn assert_same_times(a: &CueTrack, b: &CueTrack) {
    assert_eq!(a.cues.len(), b.cues.len(), "{a:?}\n{b:?}");
    assert!((a.duration - b.duration).abs() < 1e-9);
    for (x, y) in a.cues.iter().zip(&b.cues) {
        assert_eq!(x.shape, y.shape);
        assert!(
            (x.start - y.start).abs() < 1e-9 && (x.end - y.end).abs() < 1e-9,
            "{x:?} {y:?}"
        );
    }
}

proptest! {
    #[test]
    fn tsv_json_xml_round_trip(track in track_strategy(1)) {
        for format in [CueFormat::Tsv, CueFormat::Json, CueFormat::Xml] {
            let mut back = round_trip(&track, format, Fps::from(24));
            if format == CueFormat::Tsv {
                back.sound_file = track.sound_file.clone();
            }
            if track.duration == 0.0 {
                prop_assert!(back.cues.is_empty());
                continue;
            }
            assert_same_times(&back, &track);
            prop_assert_eq!(&back.sound_file, &track.sound_file);
        }
    }

    /// DAT keeps only frame numbers, computed as Rhubarb does (in floating point, which puts
    /// a few centiseconds a frame early). Reading then writing again changes nothing, and every
    /// cue read back lies within a frame of one written.
    #[test]
    fn dat_round_trip_is_stable(
        track in track_strategy(1),
        fps in prop::sample::select(
            [12, 24, 25, 30, 50, 60, 100].map(Fps::from).into_iter().chain([24, 30, 60].map(Fps::ntsc)).collect::<Vec<_>>()
        ),
    ) {
        let once = round_trip(&track, CueFormat::Dat, fps);
        let twice = round_trip(&once, CueFormat::Dat, fps);
        let opts = WriteOptions { dat_fps: fps, ..WriteOptions::default() };
        prop_assert_eq!(
            cues_to_string(&once, CueFormat::Dat, &opts).unwrap(),
            cues_to_string(&twice, CueFormat::Dat, &opts).unwrap()
        );
        let frame = 1.0 / fps.as_f64();
        for cue in &once.cues {
            prop_assert!(track.cues.iter().any(|c| c.shape == cue.shape
                && (c.start - cue.start).abs() <= frame + 0.011), "{:?}", cue);
        }
        prop_assert!((once.duration - track.duration).abs() <= 2.0 * frame + 0.011);
    }

    /// Cues at least two frames apart all survive, in order.
    #[test]
    fn dat_keeps_cues_two_frames_apart(track in track_strategy(8)) {
        let back = round_trip(&track, CueFormat::Dat, Fps::from(25));
        let shapes = |t: &CueTrack| t.cues.iter().map(|c| c.shape.clone()).collect::<Vec<_>>();
        prop_assert_eq!(shapes(&back), shapes(&track));
    }

    /// Sampling at frame centres agrees with `shape_at`.
    #[test]
    fn sampling_matches_shape_at(track in track_strategy(1)) {
        let n = (track.duration * 100.0).round() as usize;
        let samples = sample_at_frames(&track, 100.0, n);
        for (k, s) in samples.iter().enumerate() {
            let t = (k as f64 + 0.5) / 100.0;
            prop_assert_eq!(Some(*s), track.shape_at(t));
        }
    }
}

#[test]
fn empty_track_is_written_like_rhubarb() {
    let track = CueTrack {
        sound_file: "s.wav".into(),
        duration: 0.0,
        cues: vec![],
    };
    let opts = WriteOptions::default();
    let json = cues_to_string(&track, CueFormat::Json, &opts).unwrap();
    assert!(
        json.contains("    { \"start\": 0.00, \"end\": 0.00, \"value\": \"X\" }\n"),
        "{json}"
    );
    let back = read_cues(&json, CueFormat::Json, "e.json").unwrap();
    assert!(back.cues.is_empty());
    assert_eq!(
        cues_to_string(&track, CueFormat::Tsv, &opts).unwrap(),
        "0.00\tX\n"
    );
    assert_eq!(
        cues_to_string(&track, CueFormat::Dat, &opts).unwrap(),
        "MohoSwitch1\n1 X\n"
    );
}

#[test]
fn repeated_shapes_are_joined_on_write() {
    let track = CueTrack::from_starts("", 0.3, [(0.0, "X"), (0.1, "B"), (0.2, "B")]);
    let text = cues_to_string(&track, CueFormat::Tsv, &WriteOptions::default()).unwrap();
    assert_eq!(text, "0.00\tX\n0.10\tB\n0.30\tX\n");
}

#[test]
fn files_are_read_by_extension_or_content() {
    let dir = std::env::temp_dir().join(format!("mouthpiece-io-cues-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let track = CueTrack::from_starts("a.wav", 0.5, [(0.0, "X"), (0.2, "A")]);
    for format in CueFormat::ALL {
        let text = cues_to_string(&track, format, &WriteOptions::default()).unwrap();
        for file in [
            format!("c.{}", format.extension()),
            format!("{format}.cues"),
        ] {
            let path = dir.join(file);
            std::fs::write(&path, &text).unwrap();
            let back = read_cues_file(&path).unwrap();
            assert_eq!(back.cues.len(), 2, "{}", path.display());
        }
    }
    let path = dir.join("bad.cues");
    std::fs::write(&path, "hello").unwrap();
    let err = read_cues_file(&path).unwrap_err().to_string();
    assert!(
        err.contains("bad.cues") && err.contains("cannot tell"),
        "{err}"
    );
    let err = read_cues_file(&dir.join("missing.tsv"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing.tsv: cannot read"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
