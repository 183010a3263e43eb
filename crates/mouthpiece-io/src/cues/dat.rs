//! Moho switch data (`.dat`), also read by OpenToonz: `frame shape` keys after a header.

use std::io::Write;

use mouthpiece_core::viseme::{rhubarb_to_preston_blair, PRESTON_BLAIR};
use mouthpiece_core::Fps;

use super::time::Timeline;
use super::track::assemble_keys;
use super::{CueError, CueTrack, ReadOptions, WriteOptions};

pub(crate) const HEADER: &str = "MohoSwitch1";

/// Longer than any animation; also keeps the centisecond arithmetic far from the range where
/// `f64` loses whole centiseconds (the fuzzer hung the reader with a 15-digit frame number).
const MAX_HOURS: u64 = 100;

/// Rhubarb's frame numbering: 1-based, frame = 1 + floor(fps · t) with `t` the centisecond
/// time as seconds. Whole rates compute it in `f64` exactly as Rhubarb does (so ties like
/// 0.70 s at 30 fps land on the same frame). Rhubarb has no NTSC rates, so nothing to match
/// there: they count exactly, ⌊cs · num / (100 · den)⌋ in integers (at 29.97 fps, 10.01 s is
/// frame 301, where `f64` could land either side).
fn frame_number(fps: Fps, cs: i64) -> i64 {
    match fps.as_whole() {
        Some(whole) => 1 + (f64::from(whole) * (cs as f64 / 100.0)) as i64,
        None => 1 + (cs * i64::from(fps.num())).div_euclid(100 * i64::from(fps.den())),
    }
}

/// The first centisecond that [`frame_number`] puts in `frame`: reading a key there keeps the
/// time on Rhubarb's centisecond grid (so TSV/JSON output stays exact) and makes writing the
/// track back to DAT reproduce the same frame, which the exact frame start `(frame - 1) / fps`
/// would not always do (at 24 fps, 1/24 s rounds to 0.04 s, which is still frame 1).
///
/// Rhubarb's floating-point numbering skips a few frames at high rates (at 100 fps, 0.29 s is
/// frame 29 and 0.30 s frame 31); a key on a skipped frame reads as the next reachable one.
fn frame_start_cs(fps: Fps, frame: u64) -> i64 {
    let target = frame as i64;
    let mut cs = ((frame - 1) as f64 * 100.0 / fps.as_f64()).ceil() as i64;
    while cs > 0 && frame_number(fps, cs - 1) >= target {
        cs -= 1;
    }
    while frame_number(fps, cs) < target {
        cs += 1;
    }
    cs
}

/// Rhubarb itself accepts 24 to 100 fps; lower rates are allowed here because animation on
/// twos (12 fps) is common and the numbering is just as well defined there.
fn check_fps(fps: Fps) -> Result<(), CueError> {
    if fps.num() > 0 && fps.num() <= 100 * fps.den() {
        Ok(())
    } else {
        Err(CueError::BadFrameRate { fps })
    }
}

fn shape_name<'a>(shape: &'a str, opts: &WriteOptions<'_>) -> Result<&'a str, CueError> {
    if !opts.dat_preston_blair {
        return Ok(shape);
    }
    rhubarb_to_preston_blair(shape).ok_or_else(|| CueError::NoPrestonBlairName {
        shape: shape.into(),
    })
}

pub(crate) fn write(
    timeline: &Timeline<'_>,
    opts: &WriteOptions<'_>,
    out: &mut Vec<u8>,
) -> Result<(), CueError> {
    check_fps(opts.dat_fps)?;
    writeln!(out, "{HEADER}")?;
    // A cue that starts on the frame of the one before it would replace it on that frame: the
    // earlier cue wins and the later one is dropped, as in Rhubarb.
    let mut last_frame = 0;
    for cue in &timeline.cues {
        let frame = frame_number(opts.dat_fps, cue.start);
        if frame == last_frame {
            continue;
        }
        writeln!(out, "{frame} {}", shape_name(cue.shape, opts)?)?;
        last_frame = frame;
    }
    let mut frame = frame_number(opts.dat_fps, timeline.end);
    if frame == last_frame {
        frame += 1;
    }
    writeln!(out, "{frame} {}", shape_name(opts.rest_shape, opts)?)?;
    Ok(())
}

pub(crate) fn read(text: &str, name: &str, opts: &ReadOptions) -> Result<CueTrack, CueError> {
    check_fps(opts.dat_fps)?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    match lines.next() {
        Some((_, HEADER)) => {}
        Some((line, other)) => {
            return Err(CueError::syntax(
                name,
                line,
                format!("expected the header {HEADER:?}, found {other:?}"),
            ))
        }
        None => return Err(CueError::syntax(name, 1, "empty file")),
    }
    let mut keys = Vec::new();
    let mut last_line = 1;
    for (line, raw) in lines {
        last_line = line;
        keys.push(parse_key(raw, name, line, opts)?);
    }
    assemble_keys(&keys, name, last_line)
}

fn parse_key<'a>(
    raw: &'a str,
    name: &str,
    line: usize,
    opts: &ReadOptions,
) -> Result<(f64, &'a str, usize), CueError> {
    let (frame, shape) = raw
        .split_once(char::is_whitespace)
        .ok_or_else(|| CueError::syntax(name, line, "expected `frame shape`"))?;
    let frame: u64 = frame
        .parse()
        .ok()
        .filter(|&f| f >= 1)
        .ok_or_else(|| CueError::syntax(name, line, format!("bad frame number {frame:?}")))?;
    if frame > opts.dat_fps.frames_in(MAX_HOURS * 3600, 1) {
        return Err(CueError::syntax(
            name,
            line,
            format!(
                "frame {frame} is more than {MAX_HOURS} hours in at {} fps",
                opts.dat_fps
            ),
        ));
    }
    let shape = shape.trim();
    let shape = if opts.dat_preston_blair {
        // Exact names here, as Rhubarb and Papagayo write them.
        PRESTON_BLAIR
            .iter()
            .find(|(_, pb)| *pb == shape)
            .map(|(letter, _)| *letter)
            .ok_or_else(|| {
                CueError::syntax(
                    name,
                    line,
                    format!("{shape:?} is not a Preston Blair shape"),
                )
            })?
    } else {
        shape
    };
    let cs = frame_start_cs(opts.dat_fps, frame);
    Ok((cs as f64 / 100.0, shape, line))
}

#[cfg(test)]
mod tests {
    use super::super::{cues_to_string, read_cues_with, refusal, CueFormat};
    use super::*;

    /// Matching write and read options for DAT at `fps`.
    fn options(fps: Fps, preston_blair: bool) -> (WriteOptions<'static>, ReadOptions) {
        let write = WriteOptions {
            dat_fps: fps,
            dat_preston_blair: preston_blair,
            ..WriteOptions::default()
        };
        let read = ReadOptions {
            dat_fps: fps,
            dat_preston_blair: preston_blair,
        };
        (write, read)
    }

    #[test]
    fn frame_numbers_follow_rhubarb() {
        let n = |fps: u32, cs| frame_number(Fps::from(fps), cs);
        assert_eq!(n(24, 0), 1);
        assert_eq!(n(24, 10), 3);
        assert_eq!(n(30, 70), 22);
        assert_eq!(n(30, 115), 35);
    }

    /// At 29.97 fps frame k (0-based) starts at k · 1001/30000 s: 10.01 s starts frame 300
    /// exactly, DAT's 301, and 10.00 s is still in DAT frame 300; 33.40 s, where 30 fps is at
    /// DAT frame 1003, is 1001 (0-based frame 1001 starts just after, at 33.400033 s).
    #[test]
    fn ntsc_frames_are_numbered_exactly() {
        let fps = Fps::ntsc(30);
        assert_eq!(frame_number(fps, 1001), 301);
        assert_eq!(frame_number(fps, 1000), 300);
        assert_eq!(frame_number(fps, 3340), 1001);
        assert_eq!(frame_number(fps, 3341), 1002);
        assert_eq!(frame_number(Fps::from(30), 3340), 1003);
        assert_eq!(frame_number(Fps::ntsc(24), 1001), 241);
        assert_eq!(frame_number(Fps::ntsc(24), 1000), 240);
        assert_eq!(frame_start_cs(fps, 301), 1001);
    }

    /// 29.97 fps as the engine times it: frame k starts at k · 1001/30000 s. Frame 1001 is at
    /// 33.40 s (30 fps would put it at 33.37 s), and 1001 s hold exactly 30 000 frames, so the
    /// key there is frame 30 001 (30 fps would have drifted to 30 031).
    #[test]
    fn ntsc_tracks_are_written_on_the_exact_frame_grid() {
        let fps = Fps::ntsc(30);
        let at = |k| fps.frame_start(k);
        let track = CueTrack::from_starts(
            "",
            at(30_010),
            [(0.0, "X"), (at(1001), "B"), (at(30_000), "C")],
        );
        let tsv = cues_to_string(&track, CueFormat::Tsv, &WriteOptions::default()).unwrap();
        assert_eq!(tsv, "0.00\tX\n33.40\tB\n1001.00\tC\n1001.33\tX\n");
        let (write, read) = options(fps, false);
        let dat = cues_to_string(&track, CueFormat::Dat, &write).unwrap();
        assert_eq!(dat, "MohoSwitch1\n1 X\n1001 B\n30001 C\n30010 X\n");
        let back = read_cues_with(&dat, CueFormat::Dat, "a.dat", &read).unwrap();
        assert_eq!(back.cues[2].start, 1001.0);
    }

    #[test]
    fn frames_read_back_to_their_first_centisecond() {
        let rates = [1, 12, 24, 25, 30, 60, 100].map(Fps::from);
        for fps in rates.into_iter().chain([24, 30, 60].map(Fps::ntsc)) {
            for frame in 1..500 {
                let cs = frame_start_cs(fps, frame);
                assert!(
                    frame_number(fps, cs) >= frame as i64,
                    "fps {fps} frame {frame}"
                );
                assert!(cs == 0 || frame_number(fps, cs - 1) < frame as i64);
            }
        }
        assert_eq!(frame_start_cs(Fps::from(24), 2), 5);
        assert_eq!(frame_start_cs(Fps::from(25), 2), 4);
        assert_eq!(frame_number(Fps::from(100), 29), 29);
        assert_eq!(frame_number(Fps::from(100), 30), 31);
    }

    #[test]
    fn same_frame_cues_are_dropped_and_the_end_is_bumped() {
        let track = CueTrack::from_starts("", 0.06, [(0.0, "X"), (0.02, "B"), (0.05, "C")]);
        let text = cues_to_string(&track, CueFormat::Dat, &WriteOptions::default()).unwrap();
        // 24 fps: 0.02 s is still frame 1; 0.05 s is frame 2; the end (frame 2) moves to 3.
        assert_eq!(text, "MohoSwitch1\n1 X\n2 C\n3 X\n");
    }

    #[test]
    fn preston_blair_names_round_trip() {
        let track = CueTrack::from_starts("", 0.5, [(0.0, "X"), (0.25, "A")]);
        let (opts, read_opts) = options(Fps::from(24), true);
        let text = cues_to_string(&track, CueFormat::Dat, &opts).unwrap();
        assert_eq!(text, "MohoSwitch1\n1 rest\n7 MBP\n13 rest\n");
        let back = read_cues_with(&text, CueFormat::Dat, "a.dat", &read_opts).unwrap();
        assert_eq!(back, track);
        let papagayo = "MohoSwitch1\n1 rest\n3 WQ\n9 rest\n";
        let back = read_cues_with(papagayo, CueFormat::Dat, "p.dat", &read_opts).unwrap();
        assert_eq!(back.cues[1].shape, "F");

        let bad = CueTrack::from_starts("", 0.5, [(0.0, "Ah")]);
        assert!(matches!(
            cues_to_string(&bad, CueFormat::Dat, &opts),
            Err(CueError::NoPrestonBlairName { .. })
        ));
    }

    /// Regression (found by the `cue_files` fuzz target): a huge frame number made
    /// `frame_start_cs` loop for ever.
    #[test]
    fn absurd_frame_numbers_are_errors_not_hangs() {
        let text = "MohoSwitch1\n1 X\n999999999999999 A\n1000000000 X\n";
        let err = refusal(text, CueFormat::Dat, "a.dat");
        assert!(
            err.contains("a.dat:3") && err.contains("100 hours"),
            "{err}"
        );
    }

    #[test]
    fn malformed_files_name_the_line() {
        let opts = ReadOptions::default();
        for (text, want) in [
            ("Moho\n1 X\n", "a.dat:1: expected the header"),
            ("MohoSwitch1\n1 X\n0 B\n", "a.dat:3: bad frame number"),
            ("MohoSwitch1\n1 X\nx\n", "a.dat:3: expected `frame shape`"),
            ("MohoSwitch1\n1 X\n5 B\n3 X\n", "a.dat:4: time"),
        ] {
            let err = read_cues_with(text, CueFormat::Dat, "a.dat", &opts).unwrap_err();
            assert!(err.to_string().starts_with(want), "{text:?}: {err}");
        }
    }
}
