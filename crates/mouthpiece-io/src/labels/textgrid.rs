//! Praat TextGrid files, long ("ooTextFile") and short layout.
//!
//! Both layouts carry the same sequence of values; the long one only adds `key =` labels and
//! `item [n]:` headings around them. So the reader keeps the values (quoted strings, numbers,
//! `<exists>` flags) and ignores every other word, which reads both layouts with one grammar,
//! the way Praat itself reads text files.

use std::path::Path;

use super::LabelError;

/// Boundaries closer than this are the same instant (TextGrids store decimal text).
const TIME_EPS: f64 = 1e-9;

/// A whole TextGrid.
#[derive(Clone, Debug, PartialEq)]
pub struct TextGrid {
    /// Start of the annotated time range, in seconds.
    pub xmin: f64,
    /// End of the annotated time range, in seconds.
    pub xmax: f64,
    /// The tiers in file order.
    pub tiers: Vec<Tier>,
}

/// Whether a tier holds intervals or points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TierKind {
    /// `IntervalTier`: labelled spans.
    Interval,
    /// `TextTier`: labelled instants, stored as intervals with `start == end`.
    Point,
}

/// One tier (`words`, `phones`, …).
#[derive(Clone, Debug, PartialEq)]
pub struct Tier {
    /// The tier's name.
    pub name: String,
    /// Intervals or points.
    pub kind: TierKind,
    /// Start of the tier's time range, in seconds.
    pub xmin: f64,
    /// End of the tier's time range, in seconds.
    pub xmax: f64,
    /// The items in time order (points have `start == end`).
    pub intervals: Vec<Interval>,
}

/// A labelled span `[start, end]` in seconds; `text` is empty for unlabelled stretches.
#[derive(Clone, Debug, PartialEq)]
pub struct Interval {
    /// Start, in seconds.
    pub start: f64,
    /// End, in seconds.
    pub end: f64,
    /// The label.
    pub text: String,
}

impl TextGrid {
    /// The first tier called `name`.
    pub fn tier(&self, name: &str) -> Option<&Tier> {
        self.tiers.iter().find(|t| t.name == name)
    }
}

/// Reads a TextGrid file (UTF-8, UTF-16 with byte-order mark, or Latin-1).
pub fn read_textgrid(path: &Path) -> Result<TextGrid, LabelError> {
    let (name, text) = super::read_file_text(path)?;
    read_textgrid_str(&text, &name)
}

/// Parses TextGrid text; `name` is used in errors.
pub fn read_textgrid_str(text: &str, name: &str) -> Result<TextGrid, LabelError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut values = Values {
        tokens: tokenize(text, name)?,
        next: 0,
        name,
        last_line: text.lines().count().max(1),
    };
    let grid = parse_grid(&mut values)?;
    if let Some(extra) = values.tokens.get(values.next) {
        return Err(LabelError::syntax(
            name,
            extra.line,
            "unexpected content after the last tier",
        ));
    }
    Ok(grid)
}

#[derive(Debug, PartialEq)]
enum Value {
    Str(String),
    Num(f64),
    Flag(bool),
}

struct Token {
    value: Value,
    line: usize,
}

fn tokenize(text: &str, name: &str) -> Result<Vec<Token>, LabelError> {
    let mut tokens = Vec::new();
    let mut line = 1;
    let mut chars = text.chars().peekable();
    while let Some(&c) = chars.peek() {
        if c == '\n' {
            line += 1;
            chars.next();
        } else if c.is_whitespace() {
            chars.next();
        } else if c == '"' {
            chars.next();
            let start_line = line;
            let s = quoted(&mut chars, &mut line)
                .ok_or_else(|| LabelError::syntax(name, start_line, "unterminated string"))?;
            tokens.push(Token {
                value: Value::Str(s),
                line: start_line,
            });
        } else {
            let mut word = String::new();
            while let Some(&c) = chars.peek().filter(|c| !c.is_whitespace() && **c != '"') {
                word.push(c);
                chars.next();
            }
            if let Some(value) = bare_value(&word) {
                tokens.push(Token { value, line });
            }
        }
    }
    Ok(tokens)
}

/// The rest of a Praat string after its opening quote; `""` stands for one quote.
fn quoted(
    chars: &mut std::iter::Peekable<std::str::Chars<'_>>,
    line: &mut usize,
) -> Option<String> {
    let mut s = String::new();
    loop {
        let c = chars.next()?;
        if c == '"' {
            if chars.peek() == Some(&'"') {
                chars.next();
            } else {
                return Some(s);
            }
        } else if c == '\n' {
            *line += 1;
        }
        s.push(c);
    }
}

fn bare_value(word: &str) -> Option<Value> {
    match word {
        "<exists>" => Some(Value::Flag(true)),
        "<absent>" => Some(Value::Flag(false)),
        _ => word
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .map(Value::Num),
    }
}

struct Values<'a> {
    tokens: Vec<Token>,
    next: usize,
    name: &'a str,
    /// Where "the file ends" is reported: words that are not values are skipped, so the last
    /// value's line may be well before the end.
    last_line: usize,
}

impl Values<'_> {
    fn line(&self) -> usize {
        self.tokens
            .get(self.next)
            .or(self.tokens.last())
            .map_or(1, |t| t.line)
    }

    fn take(&mut self, what: &str) -> Result<(Value, usize), LabelError> {
        let end_line = self.last_line;
        let name = self.name;
        let token = self.tokens.get_mut(self.next).ok_or_else(|| {
            LabelError::syntax(
                name,
                end_line,
                format!("file ends where {what} was expected"),
            )
        })?;
        self.next += 1;
        let value = std::mem::replace(&mut token.value, Value::Flag(false));
        Ok((value, token.line))
    }

    /// A syntax error at `line` of this file.
    fn error(&self, line: usize, msg: impl Into<String>) -> LabelError {
        LabelError::syntax(self.name, line, msg)
    }

    fn mismatch(&self, what: &str, found: &Value, line: usize) -> LabelError {
        let found = match found {
            Value::Str(s) => format!("the string {s:?}"),
            Value::Num(x) => format!("the number {x}"),
            Value::Flag(_) => "a flag".into(),
        };
        self.error(line, format!("expected {what}, found {found}"))
    }

    fn string(&mut self, what: &str) -> Result<String, LabelError> {
        match self.take(what)? {
            (Value::Str(s), _) => Ok(s),
            (other, line) => Err(self.mismatch(what, &other, line)),
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, LabelError> {
        match self.take(what)? {
            (Value::Num(x), _) => Ok(x),
            (other, line) => Err(self.mismatch(what, &other, line)),
        }
    }

    fn count(&mut self, what: &str) -> Result<usize, LabelError> {
        let line = self.line();
        let x = self.number(what)?;
        if x >= 0.0 && x.fract() == 0.0 && x < 1e9 {
            Ok(x as usize)
        } else {
            Err(self.error(line, format!("bad {what} {x}")))
        }
    }

    fn flag(&mut self) -> Result<bool, LabelError> {
        match self.take("<exists>")? {
            (Value::Flag(b), _) => Ok(b),
            (other, line) => Err(self.mismatch("<exists>", &other, line)),
        }
    }
}

fn parse_grid(v: &mut Values<'_>) -> Result<TextGrid, LabelError> {
    let line = v.line();
    let file_type = v.string("the file type \"ooTextFile\"")?;
    if !file_type.starts_with("ooTextFile") {
        let why = if file_type.starts_with("ooBinaryFile") {
            "binary TextGrids are not supported; save it from Praat as a text file".to_string()
        } else {
            format!("unknown file type {file_type:?} (expected \"ooTextFile\")")
        };
        return Err(v.error(line, why));
    }
    let line = v.line();
    let class = v.string("the object class \"TextGrid\"")?;
    if class != "TextGrid" {
        return Err(v.error(line, format!("object class {class:?} is not a TextGrid")));
    }
    let xmin = v.number("xmin")?;
    let xmax = v.number("xmax")?;
    let tier_count = if v.flag()? { v.count("tier count")? } else { 0 };
    let mut tiers = Vec::with_capacity(tier_count.min(64));
    for _ in 0..tier_count {
        tiers.push(parse_tier(v, xmin, xmax)?);
    }
    Ok(TextGrid { xmin, xmax, tiers })
}

fn parse_tier(v: &mut Values<'_>, grid_min: f64, grid_max: f64) -> Result<Tier, LabelError> {
    let line = v.line();
    let class = v.string("a tier class")?;
    let kind = match class.as_str() {
        "IntervalTier" => TierKind::Interval,
        "TextTier" => TierKind::Point,
        other => return Err(v.error(line, format!("unknown tier class {other:?}"))),
    };
    let name = v.string("a tier name")?;
    let xmin = v.number("tier xmin")?;
    let xmax = v.number("tier xmax")?;
    if xmin < grid_min - TIME_EPS || xmax > grid_max + TIME_EPS || xmax < xmin {
        return Err(v.error(
            line,
            format!(
                "tier {name:?} spans {xmin}..{xmax} s, outside the grid's {grid_min}..{grid_max} s"
            ),
        ));
    }
    let count = v.count("an item count")?;
    let mut tier = Tier {
        name,
        kind,
        xmin,
        xmax,
        intervals: Vec::with_capacity(count.min(1 << 16)),
    };
    for _ in 0..count {
        let line = v.line();
        let start = v.number("a time")?;
        let end = if kind == TierKind::Interval {
            v.number("an interval end")?
        } else {
            start
        };
        let text = v.string("a label")?;
        check_interval(&tier, start, end, v.name, line)?;
        tier.intervals.push(Interval { start, end, text });
    }
    Ok(tier)
}

fn check_interval(
    tier: &Tier,
    start: f64,
    end: f64,
    name: &str,
    line: usize,
) -> Result<(), LabelError> {
    let prev_end = tier.intervals.last().map_or(tier.xmin, |i| i.end);
    let problem = if end < start {
        format!("interval ends ({end} s) before it starts ({start} s)")
    } else if start < tier.xmin - TIME_EPS || end > tier.xmax + TIME_EPS {
        format!(
            "{start}..{end} s is outside tier {:?} ({}..{} s)",
            tier.name, tier.xmin, tier.xmax
        )
    } else if start < prev_end - TIME_EPS {
        format!("{start} s overlaps or precedes the previous item (ends {prev_end} s)")
    } else {
        return Ok(());
    };
    Err(LabelError::syntax(name, line, problem))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SHORT: &str = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n1.5\n<exists>\n2\n\"IntervalTier\"\n\"words\"\n0\n1.5\n2\n0\n0.5\n\"\"\n0.5\n1.5\n\"say \"\"hi\"\"\"\n\"TextTier\"\n\"bells\"\n0\n1.5\n1\n0.7\n\"ding\"\n";

    #[test]
    fn short_format_with_point_tier_and_escaped_quotes() {
        let g = read_textgrid_str(SHORT, "s.TextGrid").unwrap();
        assert_eq!((g.xmin, g.xmax, g.tiers.len()), (0.0, 1.5, 2));
        let words = g.tier("words").unwrap();
        assert_eq!(words.intervals[1].text, "say \"hi\"");
        let bells = g.tier("bells").unwrap();
        assert_eq!(bells.kind, TierKind::Point);
        assert_eq!(
            bells.intervals[0],
            Interval {
                start: 0.7,
                end: 0.7,
                text: "ding".into()
            }
        );
        assert!(g.tier("phones").is_none());
    }

    #[test]
    fn errors_name_the_line() {
        let overlapping = SHORT.replace("0.5\n1.5\n\"say", "0.4\n1.5\n\"say");
        let err = read_textgrid_str(&overlapping, "o.TextGrid")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("o.TextGrid:16: 0.4 s overlaps"), "{err}");

        let outside = SHORT.replace("0.5\n1.5\n\"say", "0.5\n1.7\n\"say");
        let err = read_textgrid_str(&outside, "o.TextGrid")
            .unwrap_err()
            .to_string();
        assert!(err.contains(":16: 0.5..1.7 s is outside"), "{err}");

        let short_count = SHORT.replace("1.5\n2\n0\n0.5", "1.5\n3\n0\n0.5");
        let err = read_textgrid_str(&short_count, "c.TextGrid")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("c.TextGrid:19: expected a time, found the string \"TextTier\""),
            "{err}"
        );

        let err = read_textgrid_str("File type = \"ooBinaryFile\"", "b")
            .unwrap_err()
            .to_string();
        assert!(err.contains("binary TextGrids"), "{err}");
        let err = read_textgrid_str("", "e").unwrap_err().to_string();
        assert!(err.contains("file ends"), "{err}");
    }

    #[test]
    fn no_tiers() {
        let g = read_textgrid_str("\"ooTextFile\" \"TextGrid\" 0 1 <absent>", "n").unwrap();
        assert!(g.tiers.is_empty());
    }
}
