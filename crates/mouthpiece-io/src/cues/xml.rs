//! Rhubarb's XML, laid out as Boost.PropertyTree writes it with two-space indentation.

use std::io::Write;

use super::time::{format_cs, CsCue, Timeline};
use super::track::{assemble_spans, Entry};
use super::xml_tree::{parse, Element};
use super::{CueError, CueTrack, WriteOptions};

pub(crate) fn write(
    track: &CueTrack,
    timeline: &Timeline<'_>,
    opts: &WriteOptions<'_>,
    out: &mut Vec<u8>,
) -> Result<(), CueError> {
    writeln!(out, "<?xml version=\"1.0\" encoding=\"utf-8\"?>")?;
    writeln!(out, "<rhubarbResult>")?;
    writeln!(out, "  <metadata>")?;
    writeln!(
        out,
        "    <soundFile>{}</soundFile>",
        escape(&track.sound_file)
    )?;
    writeln!(out, "    <duration>{}</duration>", format_cs(timeline.end))?;
    writeln!(out, "  </metadata>")?;
    writeln!(out, "  <mouthCues>")?;
    for cue in cues_or_dummy(timeline, opts.rest_shape) {
        writeln!(
            out,
            "    <mouthCue start=\"{}\" end=\"{}\">{}</mouthCue>",
            format_cs(cue.start),
            format_cs(cue.end),
            escape(cue.shape)
        )?;
    }
    writeln!(out, "  </mouthCues>")?;
    writeln!(out, "</rhubarbResult>")?;
    Ok(())
}

/// Rhubarb's JSON and XML exporters never write an empty cue list: an empty animation becomes
/// one zero-length rest cue at 0.
pub(crate) fn cues_or_dummy<'a>(timeline: &Timeline<'a>, rest: &'a str) -> Vec<CsCue<'a>> {
    if timeline.cues.is_empty() {
        vec![CsCue {
            start: 0,
            end: 0,
            shape: rest,
        }]
    } else {
        timeline.cues.clone()
    }
}

/// Boost.PropertyTree's entity encoding, including its rule that a value of spaces only gets
/// its first space written as `&#32;` (so it survives a round trip).
fn escape(s: &str) -> String {
    if !s.is_empty() && s.bytes().all(|b| b == b' ') {
        return format!("&#32;{}", &s[1..]);
    }
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

pub(crate) fn read(text: &str, name: &str) -> Result<CueTrack, CueError> {
    let root = parse(text).map_err(|e| CueError::syntax(name, e.line, e.msg))?;
    if root.name != "rhubarbResult" {
        return Err(CueError::syntax(
            name,
            root.line,
            format!("expected a <rhubarbResult> document, found <{}>", root.name),
        ));
    }
    let metadata = root.child("metadata");
    let sound_file = metadata
        .and_then(|m| m.child("soundFile"))
        .map(|e| e.text.clone())
        .unwrap_or_default();
    let cues_el = root
        .child("mouthCues")
        .ok_or_else(|| CueError::syntax(name, root.line, "no <mouthCues> element"))?;
    let mut entries = Vec::new();
    for cue in cues_el.children.iter().filter(|c| c.name == "mouthCue") {
        entries.push(entry(cue, name)?);
    }
    let duration = match metadata.and_then(|m| m.child("duration")) {
        Some(d) => number(d.text.trim(), "duration", d.line, name)?,
        None => entries.last().map_or(0.0, |e| e.end),
    };
    assemble_spans(entries, duration, &sound_file, name, cues_el.end_line)
}

fn entry<'a>(cue: &'a Element, name: &str) -> Result<Entry<'a>, CueError> {
    let attr = |key: &str| {
        cue.attr(key).ok_or_else(|| {
            CueError::syntax(
                name,
                cue.line,
                format!("<mouthCue> without a {key:?} attribute"),
            )
        })
    };
    Ok(Entry {
        start: number(attr("start")?, "start", cue.line, name)?,
        end: number(attr("end")?, "end", cue.line, name)?,
        shape: cue.text.trim(),
        line: cue.line,
    })
}

fn number(s: &str, what: &str, line: usize, name: &str) -> Result<f64, CueError> {
    s.trim()
        .parse()
        .map_err(|_| CueError::syntax(name, line, format!("bad {what} time {s:?}")))
}

#[cfg(test)]
mod tests {
    use super::super::{read_cues, refusal, CueFormat};
    use super::*;

    #[test]
    fn escaping_matches_boost() {
        assert_eq!(escape("a<b>&\"'"), "a&lt;b&gt;&amp;&quot;&apos;");
        assert_eq!(escape("   "), "&#32;  ");
        assert_eq!(escape(""), "");
    }

    #[test]
    fn reads_entities_and_reports_lines() {
        let text = "<?xml version=\"1.0\"?>\n<rhubarbResult>\n<metadata><soundFile>a&amp;b.wav</soundFile>\n<duration>0.20</duration></metadata>\n<mouthCues>\n<mouthCue start=\"0.00\" end=\"0.10\">X</mouthCue>\n<mouthCue start=\"0.1O\" end=\"0.20\">B</mouthCue>\n</mouthCues>\n</rhubarbResult>\n";
        let err = refusal(text, CueFormat::Xml, "a.xml");
        assert!(err.starts_with("a.xml:7: bad start time"), "{err}");
        let fixed = text.replace("0.1O", "0.10");
        let t = read_cues(&fixed, CueFormat::Xml, "a.xml").unwrap();
        assert_eq!(t.sound_file, "a&b.wav");
        assert_eq!(t.cues.len(), 2);
    }

    #[test]
    fn wrong_root_is_an_error() {
        let err = refusal("<foo/>", CueFormat::Xml, "f.xml");
        assert!(err.contains("expected a <rhubarbResult>"), "{err}");
    }
}
