//! Rhubarb's JSON: written by hand, as Rhubarb does, to control the layout exactly.

use std::fmt::Write as _;
use std::io::Write;

use serde::Deserialize;

use super::time::{format_cs, CsCue, Timeline};
use super::track::{assemble_spans, Entry};
use super::{CueError, CueTrack, WriteOptions};

pub(crate) fn write(
    track: &CueTrack,
    timeline: &Timeline<'_>,
    opts: &WriteOptions<'_>,
    out: &mut Vec<u8>,
) -> Result<(), CueError> {
    writeln!(out, "{{")?;
    writeln!(out, "  \"metadata\": {{")?;
    writeln!(out, "    \"soundFile\": \"{}\",", escape(&track.sound_file))?;
    writeln!(out, "    \"duration\": {}", format_cs(timeline.end))?;
    writeln!(out, "  }},")?;
    writeln!(out, "  \"mouthCues\": [")?;
    let cues = super::xml::cues_or_dummy(timeline, opts.rest_shape);
    let lines: Vec<String> = cues.iter().map(cue_line).collect();
    writeln!(out, "{}", lines.join(",\n"))?;
    writeln!(out, "  ]")?;
    writeln!(out, "}}")?;
    Ok(())
}

fn cue_line(cue: &CsCue<'_>) -> String {
    format!(
        "    {{ \"start\": {}, \"end\": {}, \"value\": \"{}\" }}",
        format_cs(cue.start),
        format_cs(cue.end),
        escape(cue.shape)
    )
}

/// Rhubarb's JSON escaping: by UTF-16 unit, with everything outside printable ASCII as
/// `\uXXXX` (lowercase hex), so the output is pure ASCII.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for unit in s.encode_utf16() {
        match unit {
            0x22 => out.push_str("\\\""),
            0x5c => out.push_str("\\\\"),
            0x08 => out.push_str("\\b"),
            0x0c => out.push_str("\\f"),
            0x0a => out.push_str("\\n"),
            0x0d => out.push_str("\\r"),
            0x09 => out.push_str("\\t"),
            0x20..=0x7f => out.push(char::from(unit as u8)),
            _ => {
                let _ = write!(out, "\\u{unit:04x}");
            }
        }
    }
    out
}

#[derive(Deserialize)]
struct Doc {
    #[serde(default)]
    metadata: Option<Metadata>,
    #[serde(rename = "mouthCues")]
    mouth_cues: Vec<JsonCue>,
}

#[derive(Deserialize)]
struct Metadata {
    #[serde(rename = "soundFile", default)]
    sound_file: Option<String>,
    #[serde(default)]
    duration: Option<f64>,
}

#[derive(Deserialize)]
struct JsonCue {
    start: f64,
    end: f64,
    value: String,
}

pub(crate) fn read(text: &str, name: &str) -> Result<CueTrack, CueError> {
    let doc: Doc = serde_json::from_str(text)
        .map_err(|e| CueError::syntax(name, e.line().max(1), json_msg(&e)))?;
    let lines = cue_lines(text);
    let entries = doc
        .mouth_cues
        .iter()
        .enumerate()
        .map(|(i, c)| Entry {
            start: c.start,
            end: c.end,
            shape: &c.value,
            line: lines.get(i).copied().unwrap_or(1),
        })
        .collect();
    let metadata = doc.metadata.unwrap_or(Metadata {
        sound_file: None,
        duration: None,
    });
    let duration = metadata
        .duration
        .unwrap_or_else(|| doc.mouth_cues.last().map_or(0.0, |c| c.end));
    let sound_file = metadata.sound_file.unwrap_or_default();
    let end_line = text.lines().count().max(1);
    assemble_spans(entries, duration, &sound_file, name, end_line)
}

/// serde_json's message without its trailing " at line L column C" (the line is reported in
/// the error's own position).
fn json_msg(e: &serde_json::Error) -> String {
    let msg = e.to_string();
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg,
    }
}

/// The line of each cue's `"start"` key, in order: serde does not keep positions, and every
/// JSON cue file seen in practice has one `"start"` per cue.
fn cue_lines(text: &str) -> Vec<usize> {
    let cues_at = text.find("\"mouthCues\"").unwrap_or(0);
    let mut line = 1 + text[..cues_at].matches('\n').count();
    let mut lines = Vec::new();
    let mut rest = &text[cues_at..];
    while let Some(i) = rest.find("\"start\"") {
        line += rest[..i].matches('\n').count();
        lines.push(line);
        rest = &rest[i + 1..];
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::super::{read_cues, refusal, CueFormat};
    use super::*;

    #[test]
    fn escaping_matches_rhubarb() {
        assert_eq!(escape("a\"b\\c\n\t"), "a\\\"b\\\\c\\n\\t");
        assert_eq!(escape("caf\u{e9} \u{1}"), "caf\\u00e9 \\u0001");
        assert_eq!(escape("\u{1f600}"), "\\ud83d\\ude00");
    }

    #[test]
    fn errors_name_the_line() {
        let text = "{\n  \"mouthCues\": [\n    { \"start\": 0.00, \"end\": 0.10, \"value\": \"X\" },\n    { \"start\": 0.20, \"end\": 0.30, \"value\": \"B\" }\n  ]\n}\n";
        let err = refusal(text, CueFormat::Json, "a.json");
        assert!(err.starts_with("a.json:4: gap"), "{err}");

        let err = refusal(
            "{\n  \"mouthCues\": [ { \"start\": \"x\" } ]\n}",
            CueFormat::Json,
            "b.json",
        );
        assert!(err.starts_with("b.json:2: invalid type"), "{err}");
    }

    #[test]
    fn metadata_is_optional() {
        let text = r#"{"mouthCues": [{"start": 0, "end": 0.5, "value": "A"}]}"#;
        let t = read_cues(text, CueFormat::Json, "m.json").unwrap();
        assert_eq!((t.duration, t.sound_file.as_str()), (0.5, ""));
    }
}
