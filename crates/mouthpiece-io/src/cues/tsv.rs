//! Rhubarb's TSV: `start<TAB>shape` per cue, then `end<TAB>rest`.

use std::io::Write;

use super::time::{format_cs, Timeline};
use super::track::assemble_keys;
use super::{CueError, CueTrack, WriteOptions};

pub(crate) fn write(
    timeline: &Timeline<'_>,
    opts: &WriteOptions<'_>,
    out: &mut Vec<u8>,
) -> Result<(), CueError> {
    for cue in &timeline.cues {
        writeln!(out, "{}\t{}", format_cs(cue.start), cue.shape)?;
    }
    writeln!(out, "{}\t{}", format_cs(timeline.end), opts.rest_shape)?;
    Ok(())
}

pub(crate) fn read(text: &str, name: &str) -> Result<CueTrack, CueError> {
    let mut keys = Vec::new();
    let mut last_line = 0;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        last_line = line;
        let raw = raw.trim_end_matches('\r');
        if raw.trim().is_empty() {
            continue;
        }
        keys.push(parse_line(raw, name, line)?);
    }
    assemble_keys(&keys, name, last_line.max(1))
}

fn parse_line<'a>(
    raw: &'a str,
    name: &str,
    line: usize,
) -> Result<(f64, &'a str, usize), CueError> {
    let (time, shape) = raw
        .split_once('\t')
        .ok_or_else(|| CueError::syntax(name, line, "expected `time<TAB>shape`"))?;
    let time = time.trim();
    let t: f64 = time
        .parse()
        .ok()
        .filter(|t: &f64| t.is_finite())
        .ok_or_else(|| CueError::syntax(name, line, format!("bad time {time:?}")))?;
    let shape = shape.trim();
    if shape.is_empty() || shape.contains('\t') {
        return Err(CueError::syntax(
            name,
            line,
            "expected one shape name after the time",
        ));
    }
    Ok((t, shape, line))
}

#[cfg(test)]
mod tests {
    use super::super::{read_cues, refusal, CueFormat};

    #[test]
    fn reads_and_reports_lines() {
        let t = read_cues("0.00\tX\n0.10\tB\n\n0.30\tX\n", CueFormat::Tsv, "a.tsv").unwrap();
        assert_eq!(t.cues.len(), 2);
        assert_eq!(t.duration, 0.3);
        assert_eq!(t.cues[1].shape, "B");

        let cases = [
            ("0.00\tX\n0.1x\tB\n", "a.tsv:2: bad time"),
            ("0.00 X\n", "a.tsv:1: expected"),
            (
                "0.00\tX\n0.20\tB\n0.10\tX\n",
                "a.tsv:3: time 0.1 s is before",
            ),
            ("0.05\tX\n0.20\tX\n", "a.tsv:1: the first cue starts"),
            ("", "a.tsv:1: no cues"),
            ("0.00\t\n", "a.tsv:1: expected one shape"),
            ("0.00\tX\nNaN\tB\n1.00\tX\n", "a.tsv:2: bad time \"NaN\""),
            ("0.00\tX\ninf\tB\n", "a.tsv:2: bad time \"inf\""),
        ];
        for (text, want) in cases {
            let err = refusal(text, CueFormat::Tsv, "a.tsv");
            assert!(err.starts_with(want), "{text:?}: {err}");
        }
    }

    #[test]
    fn crlf_and_final_line_only() {
        let t = read_cues("0.00\tX\r\n0.50\tX\r\n", CueFormat::Tsv, "w.tsv").unwrap();
        assert_eq!(t.cues.len(), 1);
        let t = read_cues("0.00\tX\n", CueFormat::Tsv, "e.tsv").unwrap();
        assert!(t.cues.is_empty() && t.duration == 0.0);
    }
}
