//! Line charts: series of points joined in x order, optional error bars (say min–max over
//! seeds), axes with 1/2/5 × 10^k ticks, a legend, Okabe & Ito's colour-blind-safe colours and
//! a marker shape per series; and the TSV data files `mouthpiece plot` reads.

use std::collections::HashMap;
use std::path::Path;

use super::canvas::{text_width, truncate, Canvas, ADVANCE, GLYPH_HEIGHT, INK, LINE};
use super::PlotError;

/// Width of a chart in pixels.
pub const CHART_WIDTH: usize = 800;
/// Height of a chart in pixels.
pub const CHART_HEIGHT: usize = 500;

/// The colours series get, in order (then again, with other markers): Okabe & Ito's palette
/// for colour-blind readers, blue, vermillion, bluish green, reddish purple, orange, sky blue,
/// black, and the yellow that is hard to see on white last.
pub const SERIES_COLOURS: [[u8; 3]; 8] = [
    [0x00, 0x72, 0xb2],
    [0xd5, 0x5e, 0x00],
    [0x00, 0x9e, 0x73],
    [0xcc, 0x79, 0xa7],
    [0xe6, 0x9f, 0x00],
    [0x56, 0xb4, 0xe9],
    [0x00, 0x00, 0x00],
    [0xf0, 0xe4, 0x42],
];

/// A line chart.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Chart {
    /// Written above the plot (empty: none).
    pub title: String,
    /// Written under the x axis (empty: none).
    pub x_label: String,
    /// Written upwards beside the y axis (empty: none).
    pub y_label: String,
    /// The lines, drawn in this order (later ones on top) and listed in the legend.
    pub series: Vec<Series>,
}

/// One line of a chart.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Its legend entry.
    pub name: String,
    /// Its points in any order; they are joined in x order.
    pub points: Vec<Point>,
}

/// One point, with an optional error bar from `low` to `high` (a missing end is at `y`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Position on the x axis.
    pub x: f64,
    /// Position on the y axis.
    pub y: f64,
    /// Bottom of the error bar.
    pub low: Option<f64>,
    /// Top of the error bar.
    pub high: Option<f64>,
}

impl Point {
    /// A point without an error bar.
    pub fn new(x: f64, y: f64) -> Point {
        Point {
            x,
            y,
            low: None,
            high: None,
        }
    }
}

/// Draws `chart` (CHART_WIDTH × CHART_HEIGHT, white background) into the PNG file `path`.
/// A chart without any point, or with a value that is not finite (or beyond ±1e300), or with
/// an error bar whose `low` is above its `high`, is refused. One point, or all points at the
/// same height, gets a range around the value.
pub fn write_chart(path: &Path, chart: &Chart) -> Result<(), PlotError> {
    super::write_rendered(path, render(chart))
}

const MARGIN: usize = 16;
/// Length of a tick mark outside the plot area.
const TICK: usize = 5;
/// Space between tick marks and their labels.
const TICK_GAP: usize = 6;
const GRID: [u8; 3] = [228, 228, 228];
const MARKER_RADIUS: f64 = 4.5;
const LINE_WIDTH: f64 = 2.5;
/// Legend names longer than this are shortened.
const LEGEND_CHARS: usize = 20;
/// Length of the sample before a legend name.
pub(super) const SWATCH: usize = 28;
/// Space shown beyond the outer ticks, as a share of their distance.
const VIEW_PAD: f64 = 0.03;
/// Largest magnitude drawn (so that no axis arithmetic overflows).
const MAX_VALUE: f64 = 1e300;

/// The image of `chart`, or why it cannot be drawn.
fn render(chart: &Chart) -> Result<Canvas, String> {
    check(chart)?;
    let points = || chart.series.iter().flat_map(|s| s.points.iter());
    let (x_min, x_max) = extent(points().map(|p| p.x));
    let (y_min, y_max) = extent(points().flat_map(|p| [Some(p.y), p.low, p.high]).flatten());
    let y_axis = nice_axis(y_min, y_max, 6);
    let names = chart.series.iter().map(|s| s.name.as_str());
    let mut f = Frame::new(
        &chart.title,
        (&chart.x_label, &chart.y_label),
        names,
        &y_axis,
        y_axis.view(),
        |_| 1,
    );
    let (plot_w, plot_h) = (f.right - f.left, f.bottom - f.top);

    // As many x ticks as their labels leave room for.
    let x_axis = (1..=8)
        .rev()
        .map(|n| nice_axis(x_min, x_max, n))
        .find(|axis| {
            let widest = axis.ticks.iter().map(|&v| text_width(&axis.label(v))).max();
            let intervals = axis.ticks.len().saturating_sub(1).max(1);
            widest.unwrap_or(0) + 2 * ADVANCE <= plot_w / intervals
        })
        .unwrap_or_else(|| nice_axis(x_min, x_max, 1));
    let ((x0, x1), left) = (x_axis.view(), f.left as f64);
    let px = |x: f64| left + (x - x0) / (x1 - x0) * plot_w as f64;

    for &v in &x_axis.ticks {
        let x = px(v).round() as usize;
        let label = x_axis.label(v);
        f.canvas.rect(x, f.top, 1, plot_h, GRID);
        f.x_tick(x, 0, &label);
    }

    // The data: error bars, then the line, then the markers of each series in turn.
    for (i, series) in chart.series.iter().enumerate() {
        let colour = series_colour(i);
        let marker = Marker::of(i);
        let mut points = series.points.clone();
        points.sort_by(|a, b| a.x.total_cmp(&b.x));
        for p in &points {
            if p.low.is_some() || p.high.is_some() {
                let x = px(p.x).round() as usize;
                let ends = (f.py(p.high.unwrap_or(p.y)), f.py(p.low.unwrap_or(p.y)));
                error_bar(&mut f.canvas, x, ends, 5, colour);
            }
        }
        let at: Vec<(f64, f64)> = points.iter().map(|p| (px(p.x), f.py(p.y))).collect();
        for pair in at.windows(2) {
            let ((x0, y0), (x1, y1)) = (pair[0], pair[1]);
            f.canvas.line(x0, y0, x1, y1, LINE_WIDTH, colour);
        }
        for &(x, y) in &at {
            marker.draw(&mut f.canvas, x, y, colour);
        }
    }
    Ok(f.finish(|c, x, mid, i| {
        let colour = series_colour(i);
        c.line(x as f64, mid, (x + SWATCH) as f64, mid, LINE_WIDTH, colour);
        Marker::of(i).draw(c, (x + SWATCH / 2) as f64, mid, colour);
    }))
}

/// Series `i`'s colour (the palette repeats after eight).
pub(super) fn series_colour(i: usize) -> [u8; 3] {
    SERIES_COLOURS[i % SERIES_COLOURS.len()]
}

/// What line and bar charts share: the title, a plot area with a y axis of nice ticks and
/// grid lines left of it, the axis names, a frame and a legend right of it. Each chart draws
/// its own x axis and data in between [`Frame::new`] and [`Frame::finish`].
pub(super) struct Frame {
    pub(super) canvas: Canvas,
    /// The plot area, in pixels (right and bottom on the frame).
    pub(super) left: usize,
    pub(super) right: usize,
    pub(super) top: usize,
    pub(super) bottom: usize,
    /// The values at the bottom and top of the plot area.
    y_view: (f64, f64),
    /// Legend entries, shortened.
    names: Vec<String>,
}

impl Frame {
    /// Lays out and draws the title, the y axis (`y_axis`'s ticks, `y_view` shown) and the
    /// axis names `(x, y)` (empty: none), leaving room for the legend of `series` and for as
    /// many lines of x tick labels as `x_tick_rows` asks for, given the plot area's width.
    pub(super) fn new<'a>(
        title: &str,
        (x_label, y_label): (&str, &str),
        series: impl IntoIterator<Item = &'a str>,
        y_axis: &Axis,
        y_view: (f64, f64),
        x_tick_rows: impl FnOnce(usize) -> usize,
    ) -> Frame {
        let (w, h) = (CHART_WIDTH, CHART_HEIGHT);
        let mut c = Canvas::new(w, h);

        // Horizontal layout: y axis name, y tick labels, plot area, legend.
        let y_labels: Vec<String> = y_axis.ticks.iter().map(|&v| y_axis.label(v)).collect();
        let y_label_w = y_labels.iter().map(|l| text_width(l)).max().unwrap_or(0);
        let y_name_w = if y_label.is_empty() { 0 } else { LINE + 8 };
        let left = MARGIN + y_name_w + y_label_w + TICK_GAP + TICK;
        let names: Vec<String> = series
            .into_iter()
            .map(|s| truncate(s, LEGEND_CHARS))
            .collect();
        let legend_w = if names.iter().any(|n| !n.is_empty()) {
            16 + SWATCH + 8 + names.iter().map(|n| text_width(n)).max().unwrap_or(0)
        } else {
            0
        };
        let right = (w - MARGIN - legend_w).max(left);
        let plot_w = right - left;

        // Vertical layout: title, plot area, x tick labels, x axis name.
        let title = truncate(title, (w - 2 * MARGIN) / ADVANCE);
        c.text((w - text_width(&title)) / 2, MARGIN, &title, INK);
        let top = MARGIN + LINE + 16;
        let x_label_h = if x_label.is_empty() { 0 } else { LINE + 6 };
        let rows = x_tick_rows(plot_w).max(1);
        let bottom = h - MARGIN - x_label_h - rows * LINE - TICK_GAP - TICK;
        let plot_h = bottom - top;

        let (y0, y1) = y_view;
        let py = |y: f64| bottom as f64 - (y - y0) / (y1 - y0) * plot_h as f64;
        for (&v, label) in y_axis.ticks.iter().zip(&y_labels) {
            let y = py(v).round() as usize;
            c.rect(left, y, plot_w, 1, GRID);
            c.rect(left - TICK, y, TICK, 1, INK);
            let label_x = left - TICK - TICK_GAP - text_width(label);
            c.text(label_x, y.saturating_sub(GLYPH_HEIGHT / 2), label, INK);
        }

        // Axis names.
        if !x_label.is_empty() {
            let name = truncate(x_label, plot_w / ADVANCE);
            let x = left + (plot_w.saturating_sub(text_width(&name))) / 2;
            c.text(x, h - MARGIN - GLYPH_HEIGHT, &name, INK);
        }
        if !y_label.is_empty() {
            let name = truncate(y_label, plot_h / ADVANCE);
            let y = top + (plot_h + text_width(&name)) / 2;
            c.text_up(MARGIN, y, &name, INK);
        }
        Frame {
            canvas: c,
            left,
            right,
            top,
            bottom,
            y_view,
            names,
        }
    }

    /// The image row of the value `y`.
    pub(super) fn py(&self, y: f64) -> f64 {
        let (y0, y1) = self.y_view;
        self.bottom as f64 - (y - y0) / (y1 - y0) * (self.bottom - self.top) as f64
    }

    /// An x tick mark at column `x`, and `label` centred under it (kept inside the image) in
    /// line `row` (0: the first) of the tick labels.
    pub(super) fn x_tick(&mut self, x: usize, row: usize, label: &str) {
        self.canvas.rect(x, self.bottom, 1, TICK, INK);
        let label_w = text_width(label);
        let label_x = x
            .saturating_sub(label_w / 2)
            .min(CHART_WIDTH.saturating_sub(label_w));
        let y = self.bottom + TICK + TICK_GAP + row * LINE;
        self.canvas.text(label_x, y, label, INK);
    }

    /// Frames the plot area and writes the legend right of it, `swatch(canvas, x, y, i)`
    /// drawing series i's sample from (x, y) (the middle of its line of text) rightwards.
    pub(super) fn finish(mut self, swatch: impl Fn(&mut Canvas, usize, f64, usize)) -> Canvas {
        let (w, h) = (self.right - self.left, self.bottom - self.top);
        let c = &mut self.canvas;
        c.rect_outline(self.left, self.top, w + 1, h + 1, INK);
        if self.names.iter().any(|n| !n.is_empty()) {
            let x = self.right + 16;
            let room = h / (LINE + 8);
            for (i, name) in self.names.iter().enumerate() {
                let y = self.top + 4 + i * (LINE + 8);
                if i + 1 == room && self.names.len() > room {
                    c.text(x, y, &format!("+{} more", self.names.len() - i), INK);
                    break;
                }
                swatch(c, x, (y + GLYPH_HEIGHT / 2) as f64, i);
                c.text(x + SWATCH + 8, y, name, INK);
            }
        }
        self.canvas
    }
}

/// An error bar at column `x` between the image rows `ends` (either way round): a stem two
/// pixels wide with caps reaching `cap` pixels either side.
pub(super) fn error_bar(c: &mut Canvas, x: usize, ends: (f64, f64), cap: usize, colour: [u8; 3]) {
    let (a, b) = ends;
    let (top, bottom) = (a.min(b).round() as usize, a.max(b).round() as usize);
    c.rect(x.saturating_sub(1), top, 2, bottom - top + 1, colour);
    c.rect(x.saturating_sub(cap), top, 2 * cap, 2, colour);
    c.rect(
        x.saturating_sub(cap),
        bottom.saturating_sub(1),
        2 * cap,
        2,
        colour,
    );
}

/// Refuses what cannot be drawn, naming the series and point.
fn check(chart: &Chart) -> Result<(), String> {
    if chart.series.iter().all(|s| s.points.is_empty()) {
        return Err(if chart.series.is_empty() {
            "no series".to_string()
        } else {
            "no points in any series".to_string()
        });
    }
    for s in &chart.series {
        for (i, p) in s.points.iter().enumerate() {
            let at = || format!("series {:?}, point {}", s.name, i + 1);
            check_values(at, &[("x", p.x), ("y", p.y)], p.low, p.high)?;
        }
    }
    Ok(())
}

/// Refuses a value (the named `values`, an error bar's `low` and `high`) that is not finite
/// or beyond ±1e300, and an error bar whose low is above its high; `at` says where.
pub(super) fn check_values(
    at: impl Fn() -> String,
    values: &[(&str, f64)],
    low: Option<f64>,
    high: Option<f64>,
) -> Result<(), String> {
    let ends = [("low", low), ("high", high)];
    let all = values.iter().map(|&(what, v)| (what, Some(v))).chain(ends);
    for (what, v) in all {
        if let Some(v) = v {
            if !v.is_finite() || v.abs() > MAX_VALUE {
                return Err(format!("{}: {what} is {v}", at()));
            }
        }
    }
    if let (Some(low), Some(high)) = (low, high) {
        if low > high {
            return Err(format!("{}: low {low} is above high {high}", at()));
        }
    }
    Ok(())
}

pub(super) fn extent(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// Marker shapes, so that series differ by more than colour.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Marker {
    Circle,
    Square,
    Diamond,
    Triangle,
}

impl Marker {
    /// Series i's marker: circles, squares … in turn, shifted once the colours repeat so that
    /// the first 32 series differ in colour or shape.
    fn of(series: usize) -> Marker {
        let shapes = [
            Marker::Circle,
            Marker::Square,
            Marker::Diamond,
            Marker::Triangle,
        ];
        shapes[(series + series / SERIES_COLOURS.len()) % shapes.len()]
    }

    fn draw(self, c: &mut Canvas, x: f64, y: f64, colour: [u8; 3]) {
        let r = MARKER_RADIUS;
        match self {
            Marker::Circle => c.disc(x, y, r, colour),
            Marker::Square => c.fill_shape(x, y, r, colour, |dx, dy| {
                dx.abs() <= 0.85 && dy.abs() <= 0.85
            }),
            Marker::Diamond => c.fill_shape(x, y, r, colour, |dx, dy| dx.abs() + dy.abs() <= 1.15),
            // Apex up (image y grows downwards).
            Marker::Triangle => c.fill_shape(x, y, r, colour, |dx, dy| {
                dy <= 0.8 && dx.abs() <= (dy + 1.1) * 0.6
            }),
        }
    }
}

/// An axis: its range (the outer ticks) and ticks `step` apart, step being 1, 2 or 5 × 10^exp.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    step: f64,
    exp: i32,
    scientific: bool,
}

/// Ticks covering `min..=max` at the smallest 1/2/5 × 10^k step that makes at most
/// `max_intervals` intervals of the data's span (the outer ticks may add one). A range
/// narrower than a billionth of its values' size is widened by ±10% (±1 around zero).
pub(super) fn nice_axis(min: f64, max: f64, max_intervals: usize) -> Axis {
    let (mut min, mut max) = (min.min(max), min.max(max));
    let scale = min.abs().max(max.abs());
    if max - min <= 1e-9 * scale || max - min < 1e-250 {
        let centre = (min + max) / 2.0;
        let half = if centre.abs() < 1e-250 {
            1.0
        } else {
            centre.abs() * 0.1
        };
        (min, max) = (centre - half, centre + half);
    }
    let raw = (max - min) / max_intervals.max(1) as f64;
    let e = raw.log10().floor() as i32;
    let (step, exp) = (e - 1..=e + 1)
        .flat_map(|k| [1.0, 2.0, 5.0].map(|m| (m * 10f64.powi(k), k)))
        .find(|(step, _)| *step >= raw * (1.0 - 1e-9))
        .unwrap_or((10f64.powi(e + 2), e + 2));
    let first = (min / step + 1e-9).floor() as i64;
    let last = (max / step - 1e-9).ceil() as i64;
    let ticks: Vec<f64> = (first..=last).map(|k| k as f64 * step).collect();
    let biggest = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    Axis {
        lo: first as f64 * step,
        hi: last as f64 * step,
        ticks,
        step,
        exp,
        scientific: exp < -4 || biggest >= 1e6,
    }
}

impl Axis {
    /// The range shown: the outer ticks and a little space beyond them, so that markers and
    /// error bar caps there are not cut by the frame.
    pub(super) fn view(&self) -> (f64, f64) {
        let pad = VIEW_PAD * (self.hi - self.lo);
        (self.lo - pad, self.hi + pad)
    }

    /// [`Axis::view`] without the space beyond an outer tick at zero, where bars stand.
    pub(super) fn view_from_zero(&self) -> (f64, f64) {
        let (lo, hi) = self.view();
        (
            if self.lo == 0.0 { 0.0 } else { lo },
            if self.hi == 0.0 { 0.0 } else { hi },
        )
    }

    /// A tick's label: as many decimals as the step needs ("0.55", "10"), or in e-notation
    /// ("2.5e-5", "1e6") for very small steps and very large values.
    fn label(&self, v: f64) -> String {
        let v = if v.abs() < self.step * 1e-6 { 0.0 } else { v };
        if !self.scientific {
            return format!("{:.*}", (-self.exp).max(0) as usize, v);
        }
        if v == 0.0 {
            return "0".to_string();
        }
        let mut digits = v.abs().log10().floor() as i32 - self.exp;
        // Drop zeros the step does not need (1.0e6 → 1e6; 1.5e6 keeps its digit).
        let mut text = format!("{:.*e}", digits.max(0) as usize, v);
        while digits > 0 {
            let shorter = format!("{:.*e}", (digits - 1) as usize, v);
            if shorter.parse::<f64>().ok() != text.parse::<f64>().ok() {
                break;
            }
            text = shorter;
            digits -= 1;
        }
        text
    }
}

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
pub(super) fn read_text(path: &Path) -> Result<String, DataError> {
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
pub(super) fn parse_tsv(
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
pub(super) struct FirstSeen {
    index: HashMap<String, usize>,
}

impl FirstSeen {
    /// The number of `name`: the number of names seen before it, if it is new.
    pub(super) fn index(&mut self, name: &str) -> usize {
        let next = self.index.len();
        *self.index.entry(name.to_string()).or_insert(next)
    }
}

/// Where each column is, from the header.
#[derive(Debug)]
pub(super) struct Columns {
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
pub(super) struct Cells<'a> {
    columns: &'a Columns,
    line: &'a str,
    fields: Vec<&'a str>,
}

impl<'a> Cells<'a> {
    /// The `series` cell, which must not be empty.
    pub(super) fn series(&self) -> Result<&'a str, String> {
        let name = self.field(self.columns.series)?;
        if name.is_empty() {
            return Err("the series name is empty".to_string());
        }
        Ok(name)
    }

    /// The `x` cell as text (trimmed, maybe empty).
    pub(super) fn x_text(&self) -> Result<&'a str, String> {
        self.field(self.columns.x)
    }

    /// The `x` cell as a number.
    pub(super) fn x_number(&self) -> Result<f64, String> {
        self.required(self.columns.x)
    }

    /// `y`, and the error bar ends `low` and `high` (a line may stop before these optional
    /// columns, or leave them empty), refused if low is above high.
    pub(super) fn values(&self) -> Result<(f64, Option<f64>, Option<f64>), String> {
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
    pub(super) fn x_name(&self) -> &str {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(axis: &Axis) -> Vec<String> {
        axis.ticks.iter().map(|&v| axis.label(v)).collect()
    }

    #[test]
    fn ticks_are_round_numbers_covering_the_data() {
        let a = nice_axis(0.0, 45.0, 8);
        assert_eq!(labels(&a), ["0", "10", "20", "30", "40", "50"]);
        assert_eq!((a.lo, a.hi), (0.0, 50.0));
        let a = nice_axis(0.59, 0.72, 6);
        assert_eq!(labels(&a), ["0.55", "0.60", "0.65", "0.70", "0.75"]);
        let a = nice_axis(-3.2, 7.9, 6);
        assert_eq!(labels(&a), ["-4", "-2", "0", "2", "4", "6", "8"]);
        let a = nice_axis(1.0, 3.0, 8);
        assert_eq!(a.step, 0.5);
        assert_eq!(labels(&a)[..3], ["1.0", "1.5", "2.0"]);
        let a = nice_axis(0.0, 1.0, 1);
        assert_eq!(labels(&a), ["0", "1"]);
    }

    #[test]
    fn ticks_for_large_and_small_numbers_use_e_notation() {
        let a = nice_axis(0.0, 2.2e6, 5);
        assert_eq!(labels(&a), ["0", "5e5", "1e6", "1.5e6", "2e6", "2.5e6"]);
        let a = nice_axis(0.0, 3e-5, 6);
        assert_eq!(labels(&a)[..3], ["0", "5e-6", "1e-5"]);
        assert_eq!(labels(&a).last().unwrap(), "3e-5");
        let a = nice_axis(-1e-3, 1e-3, 4);
        assert_eq!(
            labels(&a),
            ["-0.0010", "-0.0005", "0.0000", "0.0005", "0.0010"]
        );
    }

    #[test]
    fn a_degenerate_range_is_widened_around_the_value() {
        let a = nice_axis(0.645, 0.645, 6);
        assert!(a.lo < 0.645 && a.hi > 0.645, "{a:?}");
        assert_eq!(labels(&a), ["0.55", "0.60", "0.65", "0.70", "0.75"]);
        let a = nice_axis(0.0, 0.0, 6);
        assert_eq!(labels(&a), ["-1.0", "-0.5", "0.0", "0.5", "1.0"]);
        let a = nice_axis(-5.0, -5.0, 6);
        assert!(a.lo < -5.0 && a.hi > -5.0 && a.ticks.len() >= 3, "{a:?}");
        let a = nice_axis(1e300, 1e300, 6);
        assert!(a.lo <= 1e300 && a.hi >= 1e300 && a.hi.is_finite(), "{a:?}");
        let a = nice_axis(1.0, 1.0 + 1e-12, 6);
        assert!(a.ticks.len() >= 3 && a.ticks.len() <= 8, "{a:?}");
    }

    #[test]
    fn tick_steps_are_one_two_or_five_times_a_power_of_ten() {
        let ranges = [
            (0.0, 1.0),
            (0.1, 0.2),
            (-7.0, 3.0),
            (12.0, 13.7),
            (0.0, 0.3),
            (1e-7, 9e-7),
            (33.3, 1234.5),
            (-0.001, 0.0),
            (5.0, 5.1),
        ];
        for (min, max) in ranges {
            for n in 1..=8 {
                let a = nice_axis(min, max, n);
                let mantissa = a.step / 10f64.powi(a.exp);
                assert!(
                    [1.0, 2.0, 5.0].iter().any(|m| (m - mantissa).abs() < 1e-9),
                    "{min}..{max}/{n}: {a:?}"
                );
                assert!(a.lo <= min && a.hi >= max, "{min}..{max}/{n}: {a:?}");
                assert!(a.ticks.len() >= 2 && a.ticks.len() <= n + 2, "{a:?}");
                assert!(
                    labels(&a)
                        .iter()
                        .all(|l| !(l.starts_with('-') && l.parse::<f64>() == Ok(0.0))),
                    "negative zero: {a:?}"
                );
                let mut sorted = labels(&a);
                sorted.dedup();
                assert_eq!(sorted.len(), a.ticks.len(), "repeated labels: {a:?}");
            }
        }
    }

    fn chart(series: Vec<Series>) -> Chart {
        Chart {
            title: "Accuracy by epoch".into(),
            x_label: "epoch".into(),
            y_label: "12-set accuracy".into(),
            series,
        }
    }

    fn series(name: &str, points: &[(f64, f64)]) -> Series {
        Series {
            name: name.into(),
            points: points.iter().map(|&(x, y)| Point::new(x, y)).collect(),
        }
    }

    fn count(c: &Canvas, colour: [u8; 3]) -> usize {
        let (w, h) = c.size();
        (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| c.pixel(x, y) == colour)
            .count()
    }

    #[test]
    fn every_series_is_drawn_in_its_own_colour() {
        let mut a = series("default", &[(3.0, 0.62), (1.0, 0.55), (2.0, 0.60)]);
        a.points[0].low = Some(0.60);
        a.points[0].high = Some(0.64);
        let b = series("paper", &[(1.0, 0.5), (2.0, 0.58), (3.0, 0.59)]);
        let c = render(&chart(vec![a, b])).unwrap();
        assert_eq!(c.size(), (CHART_WIDTH, CHART_HEIGHT));
        assert_eq!(c.pixel(0, 0), super::super::canvas::WHITE);
        assert!(count(&c, SERIES_COLOURS[0]) > 200);
        assert!(count(&c, SERIES_COLOURS[1]) > 200);
        assert_eq!(count(&c, SERIES_COLOURS[2]), 0);
    }

    #[test]
    fn degenerate_charts_are_drawn_or_refused_without_panicking() {
        let one = render(&chart(vec![series("one", &[(5.0, 0.7)])])).unwrap();
        assert!(count(&one, SERIES_COLOURS[0]) > 20);
        let flat = series("flat", &[(0.0, 2.0), (1.0, 2.0), (2.0, 2.0)]);
        let empty = series("nothing yet", &[]);
        let c = render(&chart(vec![empty, flat])).unwrap();
        assert!(count(&c, SERIES_COLOURS[1]) > 200);
        // No labels and no names at all.
        let bare = Chart {
            series: vec![series("", &[(0.0, 0.0), (1e-9, 1e300)])],
            ..Chart::default()
        };
        render(&bare).unwrap();
        let long = "a very long series name that will not fit".repeat(3);
        let many: Vec<Series> = (0..40)
            .map(|i| series(&format!("{long}{i}"), &[(i as f64, -(i as f64))]))
            .collect();
        render(&chart(many)).unwrap();

        assert_eq!(render(&chart(vec![])).err().unwrap(), "no series");
        let err = render(&chart(vec![series("a", &[])])).err().unwrap();
        assert_eq!(err, "no points in any series");
        let err = render(&chart(vec![series("a", &[(0.0, 1.0), (1.0, f64::NAN)])]))
            .err()
            .unwrap();
        assert_eq!(err, "series \"a\", point 2: y is NaN");
        let mut bar = series("b", &[(0.0, 1.0)]);
        bar.points[0].low = Some(2.0);
        bar.points[0].high = Some(1.0);
        let err = render(&chart(vec![bar])).err().unwrap();
        assert!(err.contains("low 2 is above high 1"), "{err}");
    }

    #[test]
    fn write_chart_names_the_file_it_cannot_write() {
        let path = Path::new("/nonexistent/dir/chart.png");
        let err = write_chart(path, &chart(vec![series("a", &[(0.0, 1.0)])])).unwrap_err();
        assert!(
            err.to_string().starts_with("/nonexistent/dir/chart.png: "),
            "{err}"
        );
        let err = write_chart(path, &chart(vec![])).unwrap_err();
        assert_eq!(
            err.to_string(),
            "/nonexistent/dir/chart.png: cannot plot: no series"
        );
    }

    #[test]
    fn markers_differ_for_the_first_32_series() {
        let styles: Vec<([u8; 3], Marker)> = (0..32)
            .map(|i| (SERIES_COLOURS[i % 8], Marker::of(i)))
            .collect();
        for (i, a) in styles.iter().enumerate() {
            assert!(!styles[..i].contains(a), "series {i}");
        }
    }

    #[test]
    fn the_palette_is_okabe_and_ito() {
        let hex: Vec<String> = SERIES_COLOURS
            .iter()
            .map(|c| format!("#{:02X}{:02X}{:02X}", c[0], c[1], c[2]))
            .collect();
        assert_eq!(
            hex,
            [
                "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000",
                "#F0E442"
            ]
        );
    }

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
}
