//! The TSV data files `mouthpiece plot` reads: a header naming the columns `series`, `x`, `y`
//! and optionally `low` and `high`, then one point (or bar) per line; errors name the file and
//! the line.

use std::collections::hash_map::Entry;
use std::collections::HashMap;
use std::path::Path;

use crate::bars::{Bar, BarChart, BarSeries};
use crate::line::{Point, Series};
use crate::style::MAX_VALUE;

/// Why a chart's data file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// The file could not be read.
    #[error("{path}: cannot read: {error}")]
    Read {
        /// The data file.
        path: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// A line is malformed.
    #[error("{path}:{line}: {message}")]
    Line {
        /// The data file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// The file as a whole is unusable (empty, no data rows).
    #[error("{path}: {message}")]
    File {
        /// The data file.
        path: String,
        /// What is wrong with it.
        message: String,
    },
}

/// Reads chart series from a TSV file; see [`parse_series_tsv`].
pub fn read_series_tsv(path: &Path) -> Result<Vec<Series>, DataError> {
    parse_series_tsv(&read_text(path)?, &path.display().to_string())
}

/// The text of a data file, or a [`DataError`] naming it (and, for bytes that are not
/// UTF-8, their line).
fn read_text(path: &Path) -> Result<String, DataError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|error| DataError::Read {
        path: name.clone(),
        error,
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        DataError::Line {
            path: name,
            line: 1 + valid.iter().filter(|&&b| b == b'\n').count(),
            message: "not UTF-8 text".to_string(),
        }
    })
}

/// Parses chart series from tab-separated text: a header line naming the columns `series`,
/// `x`, `y` and optionally `low` and `high` (in any order, any case; other columns are
/// ignored), then one point per line. An empty `low` or `high` cell means no error bar end;
/// blank lines and lines starting with `#` are skipped. Series keep the order in which they
/// first appear. Errors name `source` and the line.
pub fn parse_series_tsv(text: &str, source: &str) -> Result<Vec<Series>, DataError> {
    let mut order = FirstSeen::default();
    let mut series: Vec<Series> = Vec::new();
    parse_tsv(text, source, |cells, _| {
        let name = cells.series()?;
        let x = cells.x_number()?;
        let (y, low, high) = cells.values()?;
        let i = order.index(name);
        if i == series.len() {
            series.push(Series {
                name: name.to_string(),
                points: Vec::new(),
            });
        }
        series[i].points.push(Point { x, y, low, high });
        Ok(())
    })?;
    Ok(series)
}

/// Reads the header of a data file (see [`parse_series_tsv`]) and hands each data line, with
/// its 1-based number, to `row`; an error it returns is reported with `source` and the line.
/// A file without a header line or without data lines is refused.
fn parse_tsv(
    text: &str,
    source: &str,
    mut row: impl FnMut(&Cells, usize) -> Result<(), String>,
) -> Result<(), DataError> {
    let line_error = |line: usize, message: String| DataError::Line {
        path: source.to_string(),
        line,
        message,
    };
    let file_error = |message: &str| DataError::File {
        path: source.to_string(),
        message: message.to_string(),
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(file_error("no header line (the file is empty)"));
    };
    let columns = Columns::parse(header).map_err(|m| line_error(header_line, m))?;
    let mut rows = 0;
    for (n, line) in lines {
        row(&columns.cells(line), n).map_err(|m| line_error(n, m))?;
        rows += 1;
    }
    if rows == 0 {
        return Err(file_error("no data lines after the header"));
    }
    Ok(())
}

/// Names numbered in order of first appearance.
#[derive(Debug, Default)]
struct FirstSeen {
    index: HashMap<String, usize>,
}

impl FirstSeen {
    /// The number of `name`: the number of names seen before it, if it is new.
    fn index(&mut self, name: &str) -> usize {
        let next = self.index.len();
        *self.index.entry(name.to_string()).or_insert(next)
    }
}

/// Where each column is, from the header.
#[derive(Debug)]
struct Columns {
    series: usize,
    x: usize,
    y: usize,
    low: Option<usize>,
    high: Option<usize>,
    /// Header names, for messages.
    names: Vec<String>,
}

impl Columns {
    fn parse(header: &str) -> Result<Columns, String> {
        let names: Vec<String> = header.split('\t').map(|h| h.trim().to_string()).collect();
        let find = |wanted: &str| -> Result<Option<usize>, String> {
            let mut at = names
                .iter()
                .enumerate()
                .filter(|(_, n)| n.eq_ignore_ascii_case(wanted))
                .map(|(i, _)| i);
            let first = at.next();
            if at.next().is_some() {
                return Err(format!("the header names the `{wanted}` column twice"));
            }
            Ok(first)
        };
        let (series, x, y) = (find("series")?, find("x")?, find("y")?);
        let (low, high) = (find("low")?, find("high")?);
        let missing: Vec<&str> = [("series", series), ("x", x), ("y", y)]
            .iter()
            .filter(|(_, at)| at.is_none())
            .map(|(name, _)| *name)
            .collect();
        if let (Some(series), Some(x), Some(y)) = (series, x, y) {
            return Ok(Columns {
                series,
                x,
                y,
                low,
                high,
                names,
            });
        }
        if names.len() == 1 && header.contains([' ', ',']) {
            return Err(format!(
                "the header is one column, {:?}: columns must be separated by tabs (it needs \
                 series, x and y)",
                header.trim()
            ));
        }
        Err(format!(
            "the header has no {} column{} (it needs series, x and y, tab-separated; it has: {})",
            missing
                .iter()
                .map(|m| format!("`{m}`"))
                .collect::<Vec<_>>()
                .join(", "),
            if missing.len() > 1 { "s" } else { "" },
            names.join(", ")
        ))
    }

    fn cells<'a>(&'a self, line: &'a str) -> Cells<'a> {
        Cells {
            columns: self,
            line,
            fields: line.split('\t').collect(),
        }
    }
}

/// One data line's fields, read by column with messages that name the column.
struct Cells<'a> {
    columns: &'a Columns,
    line: &'a str,
    fields: Vec<&'a str>,
}

impl<'a> Cells<'a> {
    /// The `series` cell, which must not be empty.
    fn series(&self) -> Result<&'a str, String> {
        let name = self.field(self.columns.series)?;
        if name.is_empty() {
            return Err("the series name is empty".to_string());
        }
        Ok(name)
    }

    /// The `x` cell as text (trimmed, maybe empty).
    fn x_text(&self) -> Result<&'a str, String> {
        self.field(self.columns.x)
    }

    /// The `x` cell as a number.
    fn x_number(&self) -> Result<f64, String> {
        self.required(self.columns.x)
    }

    /// `y`, and the error bar ends `low` and `high` (a line may stop before these optional
    /// columns, or leave them empty), refused if low is above high.
    fn values(&self) -> Result<(f64, Option<f64>, Option<f64>), String> {
        let y = self.required(self.columns.y)?;
        let optional = |at: Option<usize>| match at {
            Some(i) if i < self.fields.len() => self.number(i),
            _ => Ok(None),
        };
        let (low, high) = (optional(self.columns.low)?, optional(self.columns.high)?);
        if let (Some(low), Some(high)) = (low, high) {
            if low > high {
                return Err(format!("`low` {low} is above `high` {high}"));
            }
        }
        Ok((y, low, high))
    }

    /// The name of column `i`, for messages.
    fn name(&self, i: usize) -> &str {
        &self.columns.names[i]
    }

    /// The name of the `x` column as the header spells it.
    fn x_name(&self) -> &str {
        self.name(self.columns.x)
    }

    fn field(&self, i: usize) -> Result<&'a str, String> {
        self.fields.get(i).map(|f| f.trim()).ok_or_else(|| {
            let n = self.fields.len();
            let mut m = format!(
                "{n} field{} where the header has `{}` as field {}",
                if n == 1 { "" } else { "s" },
                self.name(i),
                i + 1
            );
            if n == 1 && self.line.contains([' ', ',']) {
                m.push_str(" (fields must be separated by tabs)");
            }
            m
        })
    }

    fn number(&self, i: usize) -> Result<Option<f64>, String> {
        let text = self.field(i)?;
        if text.is_empty() {
            return Ok(None);
        }
        let name = self.name(i);
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() && v.abs() <= MAX_VALUE => Ok(Some(v)),
            Ok(_) => Err(format!("`{name}` is {text:?}: not a finite number")),
            Err(_) => Err(format!("`{name}` is {text:?}: not a number")),
        }
    }

    fn required(&self, i: usize) -> Result<f64, String> {
        self.number(i)?
            .ok_or_else(|| format!("`{}` is empty", self.name(i)))
    }
}

/// Reads a bar chart's categories and series from a TSV file; see [`parse_bar_tsv`].
pub fn read_bar_tsv(path: &Path) -> Result<BarChart, DataError> {
    parse_bar_tsv(&read_text(path)?, &path.display().to_string())
}

/// Parses a bar chart's data from tab-separated text laid out as for line charts
/// ([`parse_series_tsv`]: columns `series`, `x`, `y`, optionally `low` and `high`),
/// except that `x` is a category name: any text but empty. Categories and series keep the
/// order in which they first appear; a series without a line for some category has no bar
/// there, and a second line for the same series and category is refused. The chart's title
/// and axis names are left empty. Errors name `source` and the line.
pub fn parse_bar_tsv(text: &str, source: &str) -> Result<BarChart, DataError> {
    let mut chart = BarChart::default();
    let (mut series, mut categories) = (FirstSeen::default(), FirstSeen::default());
    let mut first_line: HashMap<(usize, usize), usize> = HashMap::new();
    parse_tsv(text, source, |cells, line| {
        let name = cells.series()?;
        let category = cells.x_text()?;
        if category.is_empty() {
            return Err(format!(
                "`{}` is empty (for bars it is the category's name)",
                cells.x_name()
            ));
        }
        let (y, low, high) = cells.values()?;
        let (s, c) = (series.index(name), categories.index(category));
        if let Entry::Occupied(first) = first_line.entry((s, c)) {
            return Err(format!(
                "a second bar of series {name:?} in category {category:?} (the first is on \
                 line {})",
                first.get()
            ));
        }
        first_line.insert((s, c), line);
        if s == chart.series.len() {
            chart.series.push(BarSeries {
                name: name.to_string(),
                bars: Vec::new(),
            });
        }
        if c == chart.categories.len() {
            chart.categories.push(category.to_string());
        }
        let bars = &mut chart.series[s].bars;
        if bars.len() <= c {
            bars.resize(c + 1, None);
        }
        bars[c] = Some(Bar { y, low, high });
        Ok(())
    })?;
    Ok(chart)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<Series>, DataError> {
        parse_series_tsv(text, "runs.tsv")
    }

    fn message(err: DataError) -> String {
        err.to_string()
    }

    #[test]
    fn tsv_columns_are_found_by_name() {
        let text = "\u{feff}# accuracy by epoch\nseed\tY\tx\tseries\thigh\tlow\r\n\
                    1\t0.5\t1\tdefault\t0.52\t0.48\r\n\
                    \n\
                    1\t0.6\t2\tdefault\t\t\n\
                    1\t0.4\t1\tpaper\n\
                    2\t0.45\t2\tpaper\t0.5\t0.4\n";
        let series = parse(text).unwrap();
        assert_eq!(series.len(), 2);
        assert_eq!(series[0].name, "default");
        assert_eq!(
            series[0].points,
            [
                Point {
                    x: 1.0,
                    y: 0.5,
                    low: Some(0.48),
                    high: Some(0.52)
                },
                Point::new(2.0, 0.6)
            ]
        );
        assert_eq!(series[1].name, "paper");
        assert_eq!(series[1].points[0], Point::new(1.0, 0.4));
        assert_eq!(series[1].points[1].low, Some(0.4));

        let plain = parse("series\tx\ty\na\t1\t2\n").unwrap();
        assert_eq!(plain[0].points, [Point::new(1.0, 2.0)]);
    }

    #[test]
    fn missing_columns_are_named() {
        let err = message(parse("series\tx\tvalue\na\t1\t2\n").unwrap_err());
        assert_eq!(
            err,
            "runs.tsv:1: the header has no `y` column (it needs series, x and y, tab-separated; \
             it has: series, x, value)"
        );
        let err = message(parse("series x y\na 1 2\n").unwrap_err());
        assert_eq!(
            err,
            "runs.tsv:1: the header is one column, \"series x y\": columns must be separated \
             by tabs (it needs series, x and y)"
        );
        let err = message(parse("name\tx\n").unwrap_err());
        assert!(
            err.starts_with("runs.tsv:1: the header has no `series`, `y` columns"),
            "{err}"
        );
        let err = message(parse("# only a comment\n\nseries\tx\tx\ty\n").unwrap_err());
        assert_eq!(err, "runs.tsv:3: the header names the `x` column twice");
        assert_eq!(
            message(parse("").unwrap_err()),
            "runs.tsv: no header line (the file is empty)"
        );
        assert_eq!(
            message(parse("series\tx\ty\n\n").unwrap_err()),
            "runs.tsv: no data lines after the header"
        );
    }

    #[test]
    fn malformed_lines_are_named_by_number() {
        let cases = [
            (
                "a\t1\n",
                "runs.tsv:2: 2 fields where the header has `y` as field 3",
            ),
            (
                "a 1 2\n",
                "runs.tsv:2: 1 field where the header has `x` as field 2 (fields must be \
                 separated by tabs)",
            ),
            ("a\tone\t2\n", "runs.tsv:2: `x` is \"one\": not a number"),
            (
                "a\t1\tNaN\n",
                "runs.tsv:2: `y` is \"NaN\": not a finite number",
            ),
            (
                "a\t1\t1e400\n",
                "runs.tsv:2: `y` is \"1e400\": not a finite number",
            ),
            ("a\t1\t\n", "runs.tsv:2: `y` is empty"),
            ("\t1\t2\n", "runs.tsv:2: the series name is empty"),
            (
                "a\t1\t2\t0.9\t0.1\n",
                "runs.tsv:2: `low` 0.9 is above `high` 0.1",
            ),
            (
                "a\t1\t2\tlow\t3\n",
                "runs.tsv:2: `low` is \"low\": not a number",
            ),
        ];
        for (line, expected) in cases {
            let text = format!("series\tx\ty\tlow\thigh\n{line}");
            assert_eq!(message(parse(&text).unwrap_err()), expected, "{line:?}");
        }
        let later = "series\tx\ty\na\t1\t2\na\t2\t3\na\t3\n";
        assert!(message(parse(later).unwrap_err()).starts_with("runs.tsv:4: "));
    }

    #[test]
    fn read_series_tsv_names_the_file() {
        let dir = std::env::temp_dir().join(format!("mouthpiece-chart-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing.tsv");
        let err = message(read_series_tsv(&missing).unwrap_err());
        assert!(
            err.starts_with(&format!("{}: cannot read: ", missing.display())),
            "{err}"
        );
        let binary = dir.join("binary.tsv");
        std::fs::write(&binary, b"series\tx\ty\na\t1\t2\n\xff\xfe\t1\t2\n").unwrap();
        let err = message(read_series_tsv(&binary).unwrap_err());
        assert_eq!(err, format!("{}:3: not UTF-8 text", binary.display()));
        let good = dir.join("good.tsv");
        std::fs::write(&good, "series\tx\ty\na\t1\t2\n").unwrap();
        assert_eq!(read_series_tsv(&good).unwrap()[0].points.len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }

    fn parse_bars(text: &str) -> Result<BarChart, String> {
        parse_bar_tsv(text, "usage.tsv").map_err(|e| e.to_string())
    }

    #[test]
    fn tsv_categories_and_series_keep_their_first_order() {
        let text = "# viseme usage, % of frames\n\
                    X\tseries\ty\tlow\thigh\n\
                    Neutral\tAnimator A\t30\t28\t33\n\
                    Ah\tAnimator A\t12\n\
                    Ah\tMouthpiece\t11\t\t\n\
                    W-Oo\tMouthpiece\t-2.5\n\
                    1\tAnimator A\t4\n";
        let c = parse_bars(text).unwrap();
        assert_eq!(c.categories, ["Neutral", "Ah", "W-Oo", "1"]);
        assert_eq!(c.series.len(), 2);
        assert_eq!(c.series[0].name, "Animator A");
        let a = &c.series[0].bars;
        assert_eq!(
            a[0],
            Some(Bar {
                y: 30.0,
                low: Some(28.0),
                high: Some(33.0)
            })
        );
        assert_eq!(a[1..], [Some(Bar::new(12.0)), None, Some(Bar::new(4.0))]);
        let m = &c.series[1].bars;
        assert_eq!(m[..], [None, Some(Bar::new(11.0)), Some(Bar::new(-2.5))]);
        assert!(c.title.is_empty() && c.x_label.is_empty() && c.y_label.is_empty());
    }

    #[test]
    fn bad_tsv_lines_are_named_by_file_and_line() {
        let cases = [
            (
                "a\tAh\n",
                "usage.tsv:2: 2 fields where the header has `y` as field 3",
            ),
            (
                "a\t\t2\n",
                "usage.tsv:2: `x` is empty (for bars it is the category's name)",
            ),
            (
                "a\tAh\tmany\n",
                "usage.tsv:2: `y` is \"many\": not a number",
            ),
            (
                "a\tAh\tinf\n",
                "usage.tsv:2: `y` is \"inf\": not a finite number",
            ),
            ("\tAh\t2\n", "usage.tsv:2: the series name is empty"),
            ("a\tAh\t2\t3\t1\n", "usage.tsv:2: `low` 3 is above `high` 1"),
            (
                "a\tAh\t2\na\tEe\t1\na\tAh\t3\n",
                "usage.tsv:4: a second bar of series \"a\" in category \"Ah\" (the first is on \
                 line 2)",
            ),
        ];
        for (lines, expected) in cases {
            let text = format!("series\tx\ty\tlow\thigh\n{lines}");
            assert_eq!(parse_bars(&text).unwrap_err(), expected, "{lines:?}");
        }
        assert_eq!(
            parse_bars("series\tcategory\ty\na\tAh\t1\n").unwrap_err(),
            "usage.tsv:1: the header has no `x` column (it needs series, x and y, \
             tab-separated; it has: series, category, y)"
        );
        assert_eq!(
            parse_bars("# nothing\n").unwrap_err(),
            "usage.tsv: no header line (the file is empty)"
        );
        assert_eq!(
            parse_bars("series\tx\ty\n").unwrap_err(),
            "usage.tsv: no data lines after the header"
        );

        let dir = std::env::temp_dir().join(format!("mouthpiece-bars-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing.tsv");
        let err = read_bar_tsv(&missing).unwrap_err().to_string();
        assert!(
            err.starts_with(&format!("{}: cannot read: ", missing.display())),
            "{err}"
        );
        let good = dir.join("good.tsv");
        std::fs::write(&good, "series\tx\ty\na\tAh\t2\n").unwrap();
        assert_eq!(read_bar_tsv(&good).unwrap().categories, ["Ah"]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
