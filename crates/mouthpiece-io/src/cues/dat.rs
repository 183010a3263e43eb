//! Moho switch data (`.dat`), also read by OpenToonz: `frame shape` keys after a header.

use std::io::Write;

use mouthpiece_core::viseme::{rhubarb_to_preston_blair, PRESTON_BLAIR};

use super::time::Timeline;
use super::track::assemble_keys;
use super::{CueError, CueTrack, ReadOptions, WriteOptions};

pub(crate) const HEADER: &str = "MohoSwitch1";

/// Longer than any animation; also keeps the centisecond arithmetic far from the range where
/// `f64` loses whole centiseconds (the fuzzer hung the reader with a 15-digit frame number).
const MAX_HOURS: u64 = 100;

/// Rhubarb's frame numbering: 1-based, frame = 1 + floor(fps · t) with `t` the centisecond
/// time as seconds, computed in `f64` exactly as Rhubarb does (so ties like 0.70 s at 30 fps
/// land on the same frame).
fn frame_number(fps: u32, cs: i64) -> i64 {
    1 + (f64::from(fps) * (cs as f64 / 100.0)) as i64
}

/// The first centisecond that [`frame_number`] puts in `frame`: reading a key there keeps the
/// time on Rhubarb's centisecond grid (so TSV/JSON output stays exact) and makes writing the
/// track back to DAT reproduce the same frame, which the exact frame start `(frame - 1) / fps`
/// would not always do (at 24 fps, 1/24 s rounds to 0.04 s, which is still frame 1).
///
/// Rhubarb's floating-point numbering skips a few frames at high rates (at 100 fps, 0.29 s is
/// frame 29 and 0.30 s frame 31); a key on a skipped frame reads as the next reachable one.
fn frame_start_cs(fps: u32, frame: u64) -> i64 {
    let target = frame as i64;
    let mut cs = ((frame - 1) as f64 * 100.0 / f64::from(fps)).ceil() as i64;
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
fn check_fps(fps: u32) -> Result<(), CueError> {
    if (1..=100).contains(&fps) {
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
    if frame > u64::from(opts.dat_fps) * MAX_HOURS * 3600 {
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
    use super::super::{cues_to_string, read_cues_with, CueFormat};
    use super::*;

    #[test]
    fn frame_numbers_follow_rhubarb() {
        assert_eq!(frame_number(24, 0), 1);
        assert_eq!(frame_number(24, 10), 3);
        assert_eq!(frame_number(30, 70), 22);
        assert_eq!(frame_number(30, 115), 35);
    }

    #[test]
    fn frames_read_back_to_their_first_centisecond() {
        for fps in [1, 12, 24, 25, 30, 60, 100] {
            for frame in 1..500 {
                let cs = frame_start_cs(fps, frame);
                assert!(
                    frame_number(fps, cs) >= frame as i64,
                    "fps {fps} frame {frame}"
                );
                assert!(cs == 0 || frame_number(fps, cs - 1) < frame as i64);
            }
        }
        assert_eq!(frame_start_cs(24, 2), 5);
        assert_eq!(frame_start_cs(25, 2), 4);
        assert_eq!(frame_number(100, 29), 29);
        assert_eq!(frame_number(100, 30), 31);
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
        let opts = WriteOptions {
            dat_preston_blair: true,
            ..WriteOptions::default()
        };
        let text = cues_to_string(&track, CueFormat::Dat, &opts).unwrap();
        assert_eq!(text, "MohoSwitch1\n1 rest\n7 MBP\n13 rest\n");
        let read_opts = ReadOptions {
            dat_preston_blair: true,
            ..ReadOptions::default()
        };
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
        let err = read_cues_with(text, CueFormat::Dat, "a.dat", &ReadOptions::default())
            .unwrap_err()
            .to_string();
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
