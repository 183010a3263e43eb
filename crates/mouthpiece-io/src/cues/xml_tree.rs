//! Rhubarb's XML result files as a small element tree, read with quick-xml: elements,
//! attributes, text (the five named entities and character references decoded, CDATA kept);
//! comments, processing instructions and a DOCTYPE skipped. No namespaces, no DTD entities.
//!
//! The files are untrusted, so nesting is limited to [`MAX_DEPTH`] (the tree is built with an
//! explicit stack, and dropped by recursion only that deep) and lines are counted as the reader
//! advances: any input costs time linear in its length.

use quick_xml::errors::{Error, IllFormedError, SyntaxError};
use quick_xml::escape::{resolve_predefined_entity, unescape, EscapeError};
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

/// How deep elements may nest; Rhubarb's files are three levels deep.
pub(crate) const MAX_DEPTH: usize = 64;

/// An element with its direct text (entities decoded, concatenated across child elements).
#[derive(Debug, Default)]
pub(crate) struct Element {
    pub name: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Element>,
    pub text: String,
    /// Line of the start tag.
    pub line: usize,
    /// Line of the end tag (the start tag's for `<x/>`).
    pub end_line: usize,
}

impl Element {
    pub fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

#[derive(Debug)]
pub(crate) struct XmlError {
    pub line: usize,
    pub msg: String,
}

/// Line numbers of byte offsets, for offsets that mostly move forward: each byte is counted
/// once, however many lines are asked for.
struct Lines<'a> {
    text: &'a [u8],
    pos: usize,
    line: usize,
}

impl Lines<'_> {
    fn at(&mut self, pos: usize) -> usize {
        let pos = pos.min(self.text.len());
        if pos < self.pos {
            // Only an error looks back, once.
            return 1 + newlines(&self.text[..pos]);
        }
        self.line += newlines(&self.text[self.pos..pos]);
        self.pos = pos;
        self.line
    }

    fn error(&mut self, pos: usize, msg: impl Into<String>) -> XmlError {
        XmlError {
            line: self.at(pos),
            msg: msg.into(),
        }
    }
}

fn newlines(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count()
}

/// Parses a document and returns its root element.
pub(crate) fn parse(text: &str) -> Result<Element, XmlError> {
    let mut reader = Reader::from_str(text);
    // End tags are matched here, to name both tags; an end tag after the root is reported as
    // content after the root.
    reader.config_mut().check_end_names = false;
    reader.config_mut().allow_unmatched_ends = true;
    let mut lines = Lines {
        text: text.as_bytes(),
        pos: 0,
        line: 1,
    };
    let mut open: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        let start = reader.buffer_position() as usize;
        let event = match reader.read_event() {
            Ok(event) => event,
            Err(e) => {
                let pos = reader.error_position() as usize;
                return Err(lines.error(pos, reader_error(&e, text, pos)));
            }
        };
        let misplaced = |lines: &mut Lines<'_>, root: &Option<Element>, pos: usize| match root {
            Some(_) => lines.error(pos, "unexpected content after the root element"),
            None => lines.error(pos, "expected an XML element"),
        };
        match event {
            Event::Start(tag) => {
                let el = start_tag(&tag, &mut lines, start, &open, &root)?;
                open.push(el);
            }
            Event::Empty(tag) => {
                let el = start_tag(&tag, &mut lines, start, &open, &root)?;
                close(el, &mut open, &mut root);
            }
            Event::End(tag) => {
                let line = lines.at(start);
                let name = String::from_utf8_lossy(tag.name().as_ref()).into_owned();
                let Some(mut el) = open.pop() else {
                    return Err(misplaced(&mut lines, &root, start));
                };
                if name != el.name {
                    return Err(lines.error(start, format!("</{name}> closes <{}>", el.name)));
                }
                el.end_line = line;
                close(el, &mut open, &mut root);
            }
            Event::Text(t) => {
                let raw = std::str::from_utf8(&t).unwrap_or_default();
                match open.last_mut() {
                    Some(el) => el.text.push_str(raw),
                    None if raw.trim().is_empty() => {}
                    None => {
                        let pos = start + (raw.len() - raw.trim_start().len());
                        return Err(misplaced(&mut lines, &root, pos));
                    }
                }
            }
            Event::CData(c) => match open.last_mut() {
                Some(el) => el
                    .text
                    .push_str(std::str::from_utf8(&c).unwrap_or_default()),
                None => return Err(misplaced(&mut lines, &root, start)),
            },
            Event::GeneralRef(r) => {
                let name = String::from_utf8_lossy(&r).into_owned();
                let decoded = match r.is_char_ref() {
                    true => r.resolve_char_ref().ok().flatten().map(String::from),
                    false => resolve_predefined_entity(&name).map(String::from),
                };
                let Some(decoded) = decoded else {
                    return Err(lines.error(start, format!("unknown entity &{name};")));
                };
                match open.last_mut() {
                    Some(el) => el.text.push_str(&decoded),
                    None => return Err(misplaced(&mut lines, &root, start)),
                }
            }
            Event::Comment(_) | Event::Decl(_) | Event::PI(_) | Event::DocType(_) => {}
            Event::Eof => {
                if let Some(el) = open.last() {
                    let msg = format!("<{}> is never closed", el.name);
                    return Err(lines.error(text.len(), msg));
                }
                return root.ok_or_else(|| lines.error(text.len(), "expected an XML element"));
            }
        }
    }
}

/// The element a start tag opens, checked against its place in the document.
fn start_tag(
    tag: &BytesStart<'_>,
    lines: &mut Lines<'_>,
    start: usize,
    open: &[Element],
    root: &Option<Element>,
) -> Result<Element, XmlError> {
    if root.is_some() {
        return Err(lines.error(start, "unexpected content after the root element"));
    }
    if open.len() >= MAX_DEPTH {
        let msg = format!("elements nested more than {MAX_DEPTH} deep");
        return Err(lines.error(start, msg));
    }
    let line = lines.at(start);
    let name = String::from_utf8_lossy(tag.name().as_ref()).into_owned();
    let mut attrs = Vec::new();
    for attr in tag.attributes() {
        let attr = attr.map_err(|e| lines.error(start, format!("in <{name}>: {e}")))?;
        let key = String::from_utf8_lossy(attr.key.as_ref()).into_owned();
        let raw = String::from_utf8_lossy(&attr.value);
        let value = unescape(&raw).map_err(|e| lines.error(start, escape_error(&e)))?;
        attrs.push((key, value.into_owned()));
    }
    Ok(Element {
        name,
        attrs,
        line,
        end_line: line,
        ..Element::default()
    })
}

/// Hands a finished element to its parent, or makes it the root.
fn close(el: Element, open: &mut [Element], root: &mut Option<Element>) {
    match open.last_mut() {
        Some(parent) => parent.children.push(el),
        None => *root = Some(el),
    }
}

fn escape_error(e: &EscapeError) -> String {
    match e {
        EscapeError::UnrecognizedEntity(_, name) => format!("unknown entity &{name};"),
        EscapeError::UnterminatedEntity(_) => "unterminated entity reference".into(),
        other => other.to_string(),
    }
}

/// The reader's error in the words the old hand-written reader used; `pos` is where it is.
fn reader_error(e: &Error, text: &str, pos: usize) -> String {
    let what = match e {
        Error::Syntax(SyntaxError::UnclosedTag) => {
            let rest = text.get(pos..).unwrap_or_default();
            let name: String = rest
                .trim_start_matches(['<', '/'])
                .chars()
                .take_while(|c| !c.is_whitespace() && !matches!(c, '/' | '>' | '<'))
                .collect();
            return format!("unterminated <{name}> tag");
        }
        Error::Syntax(SyntaxError::UnclosedComment) => "comment",
        Error::Syntax(SyntaxError::UnclosedPI | SyntaxError::UnclosedXmlDecl) => {
            "processing instruction"
        }
        Error::Syntax(SyntaxError::UnclosedDoctype) => "DOCTYPE",
        Error::Syntax(SyntaxError::UnclosedCData) => "CDATA section",
        Error::Syntax(
            SyntaxError::UnclosedSingleQuotedAttributeValue
            | SyntaxError::UnclosedDoubleQuotedAttributeValue,
        ) => "attribute value",
        Error::IllFormed(IllFormedError::UnclosedReference) => "entity reference",
        Error::Escape(e) => return escape_error(e),
        other => return other.to_string(),
    };
    format!("unterminated {what}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_small_document() {
        let doc = "<?xml version=\"1.0\"?>\n<!-- c -->\n<a x='1' y=\"&lt;2&#x41;\">hi &amp; <b/><![CDATA[<raw>]]>\n<c>t</c></a>\n";
        let a = parse(doc).unwrap();
        assert_eq!(a.name, "a");
        assert_eq!(a.attr("x"), Some("1"));
        assert_eq!(a.attr("y"), Some("<2A"));
        assert_eq!(a.children.len(), 2);
        assert_eq!(a.child("c").unwrap().text, "t");
        assert_eq!(a.child("c").unwrap().line, 4);
        assert_eq!(a.text, "hi & <raw>\n");
    }

    #[test]
    fn errors_carry_lines() {
        for (doc, line, msg) in [
            ("<a>\n<b></a>", 2, "</a> closes <b>"),
            ("<a>\n&bogus;</a>", 2, "unknown entity"),
            ("<a>\n\n", 3, "never closed"),
            ("<a/>\n<b/>", 2, "after the root"),
            ("text", 1, "expected an XML element"),
            ("", 1, "expected an XML element"),
            ("<a>\n</a>\n</a>", 3, "after the root"),
            ("<a>\n<b x='1'", 2, "unterminated <b> tag"),
            ("<a>\n<!-- c", 2, "unterminated comment"),
            ("<a>\n\n<b x=\"&bogus;\"/></a>", 3, "unknown entity &bogus;"),
            ("<a>\nx & y</a>", 2, "unterminated entity reference"),
        ] {
            let e = parse(doc).unwrap_err();
            assert_eq!(e.line, line, "{doc:?}: {e:?}");
            assert!(e.msg.contains(msg), "{doc:?}: {e:?}");
        }
    }

    #[test]
    fn nesting_is_limited() {
        let deep = |n: usize| format!("{}{}", "<a>\n".repeat(n), "</a>".repeat(n));
        assert!(parse(&deep(MAX_DEPTH)).is_ok());
        let e = parse(&deep(1_000_000)).unwrap_err();
        assert_eq!(e.line, MAX_DEPTH + 1, "{e:?}");
        assert!(e.msg.contains("nested more than 64 deep"), "{e:?}");
    }

    /// 200 000 elements on as many lines, the error on the last: line numbers stay right, and
    /// counting them does not rescan the text for each tag (that took minutes).
    #[test]
    fn long_documents_are_read_in_linear_time() {
        let n = 200_000;
        let doc = format!("<a>\n{}<c>&bogus;</c></a>", "<b x='1'>t</b>\n".repeat(n));
        let started = std::time::Instant::now();
        let e = parse(&doc).unwrap_err();
        assert_eq!(e.line, n + 2, "{e:?}");
        assert!(started.elapsed() < std::time::Duration::from_secs(20));
    }
}
