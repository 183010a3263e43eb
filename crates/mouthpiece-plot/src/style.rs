//! What every chart shares: the font, the colours, the markers and error bars, and the checks
//! and ranges of the values drawn.

use std::ops::Range;
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

use crate::Failure;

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

/// Text and axis colour.
pub(crate) const INK: RGBColor = RGBColor(20, 20, 20);
/// Largest magnitude drawn (so that no axis arithmetic overflows).
pub(crate) const MAX_VALUE: f64 = 1e300;
/// Space around the chart.
pub(crate) const MARGIN: u32 = 16;

/// The name the embedded font is registered under.
const FONT: &str = "DejaVu Sans";
/// The embedded font (licence: `fonts/DejaVuSans-LICENCE.txt`).
const FONT_FILE: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Registers the embedded font with plotters, once per process.
pub(crate) fn load_font() -> Result<(), Failure> {
    static LOADED: OnceLock<bool> = OnceLock::new();
    let loaded = *LOADED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_FILE).is_ok());
    if loaded {
        Ok(())
    } else {
        Err(Failure::Draw(
            "the embedded font is not a usable TrueType font".into(),
        ))
    }
}

/// Text of `size` pixels in the embedded font.
pub(crate) fn text(size: u32) -> TextStyle<'static> {
    (FONT, size).into_font().color(&INK)
}

/// Width in pixels of `text` set `px` pixels high in the embedded font.
pub(crate) fn text_width(text: &str, px: u32) -> Result<i32, Failure> {
    let font = (FONT, px).into_font();
    let (width, _) = font
        .box_size(text)
        .map_err(|e| Failure::Draw(e.to_string()))?;
    Ok(width as i32)
}

/// `text` shortened (ending in `..`) until it is at most `room` pixels wide set `px` high.
pub(crate) fn fit(text: &str, px: u32, room: i32) -> Result<String, Failure> {
    // Long enough for any room on these images; bounds the measuring below.
    let mut chars = text.chars().count().min(120);
    loop {
        let candidate = truncate(text, chars);
        if chars <= 2 || text_width(&candidate, px)? <= room {
            return Ok(candidate);
        }
        chars -= 1;
    }
}

/// Series `i`'s colour (the palette repeats after eight).
pub(crate) fn series_colour(i: usize) -> RGBColor {
    let [r, g, b] = SERIES_COLOURS[i % SERIES_COLOURS.len()];
    RGBColor(r, g, b)
}

/// `text` cut to at most `max` characters, the last two of a shortened one being `..`.
pub(crate) fn truncate(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        return text.to_string();
    }
    let kept: String = text.chars().take(max.saturating_sub(2)).collect();
    kept + ".."
}

/// Marker shapes, so that series differ by more than colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Marker {
    Circle,
    Square,
    Diamond,
    Triangle,
}

/// Half the width of a marker, in pixels.
const MARKER_RADIUS: i32 = 5;

impl Marker {
    /// Series i's marker: circles, squares … in turn, shifted once the colours repeat so that
    /// the first 32 series differ in colour or shape.
    pub(crate) fn of(series: usize) -> Marker {
        let shapes = [
            Marker::Circle,
            Marker::Square,
            Marker::Diamond,
            Marker::Triangle,
        ];
        shapes[(series + series / SERIES_COLOURS.len()) % shapes.len()]
    }

    /// Draws the marker at each of `points` (data coordinates) of `chart`.
    pub(crate) fn draw<DB: DrawingBackend, X, Y>(
        self,
        chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
        points: &[(f64, f64)],
        colour: RGBColor,
    ) -> Result<(), Failure>
    where
        X: Ranged<ValueType = f64>,
        Y: Ranged<ValueType = f64>,
    {
        let style = colour.filled();
        let at = points.iter().map(|&p| EmptyElement::at(p));
        match self.outline() {
            None => chart.draw_series(at.map(|e| e + Circle::new((0, 0), MARKER_RADIUS, style)))?,
            Some(corners) => {
                chart.draw_series(at.map(|e| e + Polygon::new(corners.clone(), style)))?
            }
        };
        Ok(())
    }

    /// Draws the marker at `(x, y)` (pixels) of `area`.
    pub(crate) fn draw_at<DB: DrawingBackend>(
        self,
        area: &DrawingArea<DB, Shift>,
        at: (i32, i32),
        colour: RGBColor,
    ) -> Result<(), Failure> {
        let style = colour.filled();
        match self.outline() {
            None => area.draw(&Circle::new(at, MARKER_RADIUS, style))?,
            Some(corners) => area.draw(&(EmptyElement::at(at) + Polygon::new(corners, style)))?,
        }
        Ok(())
    }

    /// The corners of the marker around its centre, in pixels (`None`: a circle).
    fn outline(self) -> Option<Vec<(i32, i32)>> {
        let r = MARKER_RADIUS;
        match self {
            Marker::Circle => None,
            Marker::Square => Some(vec![
                (1 - r, 1 - r),
                (r - 1, 1 - r),
                (r - 1, r - 1),
                (1 - r, r - 1),
            ]),
            Marker::Diamond => Some(vec![(0, -r - 1), (r + 1, 0), (0, r + 1), (-r - 1, 0)]),
            // Apex up (image y grows downwards).
            Marker::Triangle => Some(vec![(0, -r - 1), (r + 1, r), (-r - 1, r)]),
        }
    }
}

/// Refuses a value (the named `values`, an error bar's `low` and `high`) that is not finite
/// or beyond ±1e300, and an error bar whose low is above its high; `at` says where.
pub(crate) fn check_values(
    at: impl Fn() -> String,
    values: &[(&str, f64)],
    low: Option<f64>,
    high: Option<f64>,
) -> Result<(), Failure> {
    let ends = [("low", low), ("high", high)];
    let all = values.iter().map(|&(what, v)| (what, Some(v))).chain(ends);
    for (what, v) in all {
        if let Some(v) = v {
            if !v.is_finite() || v.abs() > MAX_VALUE {
                return Err(Failure::Invalid(format!("{}: {what} is {v}", at())));
            }
        }
    }
    if let (Some(low), Some(high)) = (low, high) {
        if low > high {
            return Err(Failure::Invalid(format!(
                "{}: low {low} is above high {high}",
                at()
            )));
        }
    }
    Ok(())
}

/// The smallest and largest of `values`.
pub(crate) fn extent(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// Space shown beyond the data, as a share of its range.
const VIEW_PAD: f64 = 0.05;

/// The range an axis shows for data from `min` to `max`: a little wider, so that markers and
/// error bar caps at the ends are not cut by the frame; a range narrower than a billionth of
/// its values' size is widened by ±10% (±1 around zero) first.
pub(crate) fn view(min: f64, max: f64) -> (f64, f64) {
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
    let pad = VIEW_PAD * (max - min);
    (min - pad, max + pad)
}

/// How an axis writes its tick values: as many decimals as the step between plotters' ticks
/// needs ("0.55", "10"), or in e-notation ("2.5e-5", "1e6") for very small steps and very
/// large values. (Plotters' own format writes 1e-5 steps as "0.0" and 2e6 as "2000000.0".)
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TickFormat {
    step: f64,
    exp: i32,
    scientific: bool,
}

impl TickFormat {
    /// The format of the (at most `max_ticks`) ticks plotters puts on `range`.
    pub(crate) fn of(range: Range<f64>, max_ticks: usize) -> TickFormat {
        let ticks = RangedCoordf64::from(range.clone()).key_points(max_ticks);
        let step = ticks
            .windows(2)
            .map(|pair| pair[1] - pair[0])
            .fold(range.end - range.start, f64::min);
        let exp = (step.log10() + 1e-9).floor() as i32;
        let biggest = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        TickFormat {
            step,
            exp,
            scientific: exp < -4 || biggest >= 1e6,
        }
    }

    /// The label of tick `v`.
    pub(crate) fn label(&self, v: f64) -> String {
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

/// Draws error bars on `chart`, each `(x, low, high)` in data coordinates: a stem two pixels
/// wide with caps reaching `cap` pixels either side.
pub(crate) fn draw_error_bars<DB: DrawingBackend, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    bars: &[(f64, f64, f64)],
    cap: i32,
    colour: RGBColor,
) -> Result<(), Failure>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let stroke = colour.stroke_width(2);
    let stems = bars
        .iter()
        .map(|&(x, low, high)| PathElement::new(vec![(x, low), (x, high)], stroke));
    chart.draw_series(stems)?;
    let ends = bars
        .iter()
        .flat_map(|&(x, low, high)| [(x, low), (x, high)]);
    let caps =
        ends.map(|end| EmptyElement::at(end) + PathElement::new(vec![(-cap, 0), (cap, 0)], stroke));
    chart.draw_series(caps)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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

    fn labels(range: Range<f64>, max_ticks: usize) -> Vec<String> {
        let format = TickFormat::of(range.clone(), max_ticks);
        let ticks = RangedCoordf64::from(range).key_points(max_ticks);
        ticks.iter().map(|&v| format.label(v)).collect()
    }

    #[test]
    fn tick_labels_have_the_decimals_their_step_needs() {
        assert_eq!(labels(0.0..45.0, 6), ["0", "10", "20", "30", "40"]);
        assert_eq!(labels(0.59..0.72, 6), ["0.60", "0.65", "0.70"]);
        assert_eq!(labels(-3.2..7.9, 6), ["-2", "0", "2", "4", "6"]);
        assert_eq!(labels(1.0..3.0, 5)[..3], ["1.0", "1.5", "2.0"]);
        assert_eq!(labels(0.0..2.2e6, 5), ["0", "5e5", "1e6", "1.5e6", "2e6"]);
        let small = labels(0.0..3e-5, 4);
        assert_eq!(small[..2], ["0", "1e-5"]);
        assert_eq!(small.last().unwrap(), "3e-5");
        let tiny = labels(-1e-3..1e-3, 5);
        assert!(tiny.iter().all(|l| !l.starts_with("-0.0000")), "{tiny:?}");
        for (range, n) in [
            (0.0..1.0, 7),
            (12.0..13.7, 8),
            (1e-7..9e-7, 7),
            (-0.001..0.0, 7),
        ] {
            let mut l = labels(range.clone(), n);
            let count = l.len();
            l.dedup();
            assert_eq!(l.len(), count, "{range:?}: repeated labels {l:?}");
        }
    }

    #[test]
    fn the_embedded_font_loads() {
        load_font().unwrap();
    }

    #[test]
    fn a_degenerate_range_is_widened_around_the_value() {
        let (lo, hi) = view(0.645, 0.645);
        assert!(lo < 0.645 * 0.9 && hi > 0.645 * 1.1, "{lo} {hi}");
        let (lo, hi) = view(0.0, 0.0);
        assert!(lo <= -1.0 && hi >= 1.0, "{lo} {hi}");
        let (lo, hi) = view(1e300, 1e300);
        assert!(lo < 1e300 && hi > 1e300 && hi.is_finite(), "{lo} {hi}");
        let (lo, hi) = view(0.0, 10.0);
        assert!(lo < 0.0 && hi > 10.0 && hi - lo < 12.0, "{lo} {hi}");
    }
}
