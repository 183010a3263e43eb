//! Byte-for-byte compatibility with Rhubarb Lip Sync 1.14's output files.
//!
//! The track is rebuilt from Rhubarb's TSV, then written in every format and compared with
//! Rhubarb's own files: the copies in `tests/data/rhubarb/` always, the originals in `shared/`
//! when that directory exists.

use std::path::{Path, PathBuf};

use mouthpiece_core::Fps;
use mouthpiece_io::cues::{cues_to_string, read_cues, CueFormat, CueTrack, WriteOptions};

const STEM: &str = "TF2-200012";

/// (file suffix, format, DAT fps, Preston Blair names, rest shape).
const VARIANTS: [(&str, CueFormat, u32, bool, &str); 6] = [
    ("tsv", CueFormat::Tsv, 24, false, "X"),
    ("json", CueFormat::Json, 24, false, "X"),
    ("xml", CueFormat::Xml, 24, false, "X"),
    ("dat", CueFormat::Dat, 24, false, "X"),
    ("30fps.dat", CueFormat::Dat, 30, false, "X"),
    ("prestonblair.dat", CueFormat::Dat, 24, true, "X"),
];

fn local_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rhubarb")
}

fn shared_dir() -> Option<PathBuf> {
    mouthpiece_testkit::shared(
        "reference/rhubarb/format-examples",
        "the originals: comparing with the copies in tests/data/rhubarb only",
    )
}

fn read(dir: &Path, suffix: &str) -> String {
    let path = dir.join(format!("{STEM}.{suffix}"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn track_from_tsv(dir: &Path, suffix: &str) -> CueTrack {
    let mut track = read_cues(&read(dir, suffix), CueFormat::Tsv, suffix).unwrap();
    track.sound_file = format!("{STEM}.wav");
    track
}

fn check_dir(dir: &Path) {
    let track = track_from_tsv(dir, "tsv");
    for (suffix, format, fps, preston_blair, rest) in VARIANTS {
        let opts = WriteOptions {
            dat_fps: Fps::from(fps),
            dat_preston_blair: preston_blair,
            rest_shape: rest,
        };
        let written = cues_to_string(&track, format, &opts).unwrap();
        assert_eq!(written, read(dir, suffix), "{} {suffix}", dir.display());
    }
    // Rhubarb with basic shapes only: its rest shape is A, so the final line says A.
    let basic = track_from_tsv(dir, "basic-shapes.tsv");
    let opts = WriteOptions {
        rest_shape: "A",
        ..WriteOptions::default()
    };
    let written = cues_to_string(&basic, CueFormat::Tsv, &opts).unwrap();
    assert_eq!(written, read(dir, "basic-shapes.tsv"));
}

#[test]
fn writers_match_rhubarb_copies() {
    check_dir(&local_dir());
}

#[test]
fn writers_match_rhubarb_originals_in_shared() {
    if let Some(dir) = shared_dir() {
        check_dir(&dir);
    }
}

#[test]
fn local_copies_are_identical_to_shared() {
    let Some(shared) = shared_dir() else { return };
    for (suffix, ..) in VARIANTS {
        assert_eq!(
            read(&local_dir(), suffix),
            read(&shared, suffix),
            "{suffix}"
        );
    }
}

/// Every Rhubarb file reads back to the same track (DAT up to its frame resolution).
#[test]
fn rhubarb_files_read_back() {
    let dir = local_dir();
    let track = track_from_tsv(&dir, "tsv");
    for suffix in ["json", "xml"] {
        let format: CueFormat = suffix.parse().unwrap();
        let back = read_cues(&read(&dir, suffix), format, suffix).unwrap();
        assert_eq!(back, track, "{suffix}");
    }
    let dat = read_cues(&read(&dir, "dat"), CueFormat::Dat, "dat").unwrap();
    assert_eq!(dat.cues.len(), track.cues.len());
    for (a, b) in dat.cues.iter().zip(&track.cues) {
        assert_eq!(a.shape, b.shape);
        assert!((a.start - b.start).abs() < 1.0 / 24.0, "{a:?} {b:?}");
    }
}
