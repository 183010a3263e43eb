//! TextGrid and Papagayo readers on real files.

use std::path::{Path, PathBuf};

use mouthpiece_io::labels::{read_pgo, read_textgrid, read_textgrid_str, TextGrid, TierKind};

fn librivox(stem: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/librivox")
        .join(format!("{stem}.TextGrid"))
}

fn temp_file(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mouthpiece-io-labels-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

fn check_alignment(grid: &TextGrid) {
    for tier_name in ["words", "phones"] {
        let tier = grid.tier(tier_name).unwrap();
        assert_eq!(tier.kind, TierKind::Interval);
        assert_eq!(tier.intervals.first().unwrap().start, grid.xmin);
        assert_eq!(tier.intervals.last().unwrap().end, grid.xmax);
        for pair in tier.intervals.windows(2) {
            assert_eq!(pair[0].end, pair[1].start, "{tier_name}");
        }
    }
}

#[test]
fn librivox_alignments_read() {
    for stem in [
        "austen-0870",
        "austen-0880",
        "austen-0890",
        "austen-0920",
        "austen-0930",
    ] {
        let grid = read_textgrid(&librivox(stem)).unwrap();
        check_alignment(&grid);
    }
    let grid = read_textgrid(&librivox("austen-0870")).unwrap();
    assert_eq!(grid.xmax, 7.1);
    let words = grid.tier("words").unwrap();
    assert_eq!(words.intervals.len(), 26);
    assert_eq!(words.intervals[1].text, "and");
}

#[test]
fn vcc2016_alignment_reads_when_shared_is_present() {
    let Some(path) = mouthpiece_testkit::shared(
        "corpora/vcc2016/train/SF1/100001.TextGrid",
        "the VCC2016 alignment",
    ) else {
        return;
    };
    let grid = read_textgrid(&path).unwrap();
    check_alignment(&grid);
    assert_eq!(grid.xmax, 3.519625);
    assert_eq!(grid.tier("words").unwrap().intervals.len(), 14);
}

#[test]
fn utf16_with_bom_reads_like_utf8() {
    let utf8 = std::fs::read_to_string(librivox("austen-0880")).unwrap();
    let expected = read_textgrid_str(&utf8, "u8").unwrap();
    let units: Vec<u16> = utf8.encode_utf16().collect();
    let le: Vec<u8> = [0xfeffu16]
        .iter()
        .chain(&units)
        .flat_map(|u| u.to_le_bytes())
        .collect();
    let be: Vec<u8> = [0xfeffu16]
        .iter()
        .chain(&units)
        .flat_map(|u| u.to_be_bytes())
        .collect();
    for (name, bytes) in [("le.TextGrid", le), ("be.TextGrid", be)] {
        let grid = read_textgrid(&temp_file(name, &bytes)).unwrap();
        assert_eq!(grid, expected, "{name}");
    }
}

/// Praat's short text format: the same values without the `key =` labels.
#[test]
fn short_format_reads_like_long() {
    let long = read_textgrid(&librivox("austen-0930")).unwrap();
    // Every value of the long format, one per line, in the same order.
    let quoted = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    let mut values = vec![
        long.xmin.to_string(),
        long.xmax.to_string(),
        "<exists>".to_string(),
        long.tiers.len().to_string(),
    ];
    for tier in &long.tiers {
        values.extend([
            quoted("IntervalTier"),
            quoted(&tier.name),
            tier.xmin.to_string(),
            tier.xmax.to_string(),
            tier.intervals.len().to_string(),
        ]);
        for i in &tier.intervals {
            values.extend([i.start.to_string(), i.end.to_string(), quoted(&i.text)]);
        }
    }
    let short = format!(
        "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n{}\n",
        values.join("\n")
    );
    assert_eq!(read_textgrid_str(&short, "short").unwrap(), long);
}

#[test]
fn unreadable_files_are_named() {
    let err = read_textgrid(Path::new("/nonexistent/x.TextGrid"))
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("/nonexistent/x.TextGrid: cannot read"),
        "{err}"
    );
    let path = temp_file(
        "bad.TextGrid",
        b"File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0\nx\n",
    );
    let err = read_textgrid(&path).unwrap_err().to_string();
    assert!(
        err.contains("bad.TextGrid:4: file ends where xmax was expected"),
        "{err}"
    );
}

#[test]
fn papagayo_project_reads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/papagayo/hello.pgo");
    let p = read_pgo(&path).unwrap();
    assert_eq!(
        (p.fps, p.duration_frames, p.sound_path.as_str()),
        (24, 36, "hello.wav")
    );
    assert_eq!(p.voices.len(), 2);
    assert_eq!(p.voices[1].name, "Echo");
    assert!(p.voices[1].keys.is_empty());
    let keys: Vec<_> = p.voices[0]
        .keys
        .iter()
        .map(|k| (k.frame, k.phoneme.as_str()))
        .collect();
    assert_eq!(keys[0], (3, "etc"));
    assert_eq!(keys.len(), 8);
    let track = p.to_cue_track(0, "rest").unwrap();
    assert_eq!(track.cues.first().unwrap().shape, "rest");
    assert_eq!(track.cues.last().unwrap().shape, "rest");
    assert!((track.cues.last().unwrap().start - 21.0 / 24.0).abs() < 1e-9);
    assert_eq!(track.duration, 1.5);
    track.validate("hello.pgo").unwrap();
    let silent = p.to_cue_track(1, "rest").unwrap();
    assert_eq!(silent.cues.len(), 1);
}
