//! Grouped bar charts for categorical data (say the share of frames each viseme takes, one
//! bar per animator style or system): one group of side-by-side bars per category, bars
//! standing on zero, optional error bars. Frame, legend and colours are the line charts'.

use std::ops::Range;
use std::path::Path;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;

use crate::frame::{axes, draw_axes, render as render_frame, title_and_legend, Labels, XTicks};
use crate::frame::{Area, LABEL_PX, SWATCH};
use crate::style::{
    check_values, draw_error_bars, extent, fit, series_colour, text_width, view, INK,
};
use crate::{write_rendered, Failure, Image, PlotError};

/// A grouped bar chart.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BarChart {
    /// Written above the plot (empty: none).
    pub title: String,
    /// Written under the category labels (empty: none).
    pub x_label: String,
    /// Written upwards beside the y axis (empty: none).
    pub y_label: String,
    /// The groups, left to right, labelled with these names.
    pub categories: Vec<String>,
    /// One bar per category each, side by side in this order and listed in the legend.
    pub series: Vec<BarSeries>,
}

/// The bars of one series.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BarSeries {
    /// Its legend entry.
    pub name: String,
    /// `bars[i]` is its bar in category i; `None`, or a list shorter than the categories,
    /// leaves a gap.
    pub bars: Vec<Option<Bar>>,
}

/// One bar of height `y`, with an optional error bar from `low` to `high` (a missing end is
/// at `y`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bar {
    /// The value: the bar stands on zero and reaches up (or down) to it.
    pub y: f64,
    /// Bottom of the error bar.
    pub low: Option<f64>,
    /// Top of the error bar.
    pub high: Option<f64>,
}

impl Bar {
    /// A bar without an error bar.
    pub fn new(y: f64) -> Bar {
        Bar {
            y,
            low: None,
            high: None,
        }
    }
}

/// Draws `chart` (CHART_WIDTH × CHART_HEIGHT, white background) into the PNG file `path`.
/// The y axis always includes zero. A chart without categories or without any bar, with more
/// bars in a series than there are categories, with a value that is not finite (or beyond
/// ±1e300), or with an error bar whose `low` is above its `high`, is refused.
pub fn write_bar_chart(path: &Path, chart: &BarChart) -> Result<(), PlotError> {
    write_rendered(path, render(chart))
}

/// Share of a category's width its bars take together (the rest separates the groups).
const GROUP_FILL: f64 = 0.8;
/// Least space between two category labels, in pixels.
const LABEL_GAP: i32 = 4;
/// Category labels are not shortened below this many characters (a shorter one is skipped).
const LABEL_MIN_CHARS: usize = 3;
/// Category labels are shortened to this many characters at most before they are measured.
const LABEL_MAX_CHARS: usize = 40;

/// The image of `chart`, or why it cannot be drawn.
fn render(chart: &BarChart) -> Result<Image, Failure> {
    check(chart)?;
    let (y_min, y_max) = y_view(chart);
    let n = chart.categories.len();
    let names: Vec<&str> = chart.series.iter().map(|s| s.name.as_str()).collect();
    let labels = Labels {
        title: &chart.title,
        x: &chart.x_label,
        y: &chart.y_label,
    };
    render_frame(|root| {
        let plot = title_and_legend(root, labels.title, &names, |legend, (x, y), i| {
            let half = LABEL_PX as i32 / 2;
            let swatch = Rectangle::new(
                [(x, y - half), (x + SWATCH, y + half)],
                series_colour(i).filled(),
            );
            legend.draw(&swatch)?;
            Ok(())
        })?;
        // The plot's width, and so the room of each category's label, is known once the axes
        // are laid out; laying them out draws nothing.
        let plot_w = axes(&plot, &labels)
            .build_cartesian_2d(0.0..n as f64, y_min..y_max)?
            .plotting_area()
            .dim_in_pixel()
            .0;
        let shown = category_labels(&chart.categories, plot_w as f64 / n as f64)?;
        let x_axis = Categories {
            count: n,
            ticks: shown.iter().map(|(i, _)| *i as f64 + 0.5).collect(),
        };
        let mut area = axes(&plot, &labels).build_cartesian_2d(x_axis, y_min..y_max)?;
        let label = |v: &f64| {
            let i = v.floor() as usize;
            shown
                .iter()
                .find(|(k, _)| *k == i)
                .map_or_else(String::new, |(_, l)| l.clone())
        };
        let x_ticks = XTicks {
            most: n,
            grid: false,
            label: &label,
        };
        draw_axes(&mut area, &labels, x_ticks)?;
        draw_bars(root, &mut area, chart)
    })
}

/// The chart's y range: its values and zero, where the bars stand (without space beyond zero
/// when it is an end).
fn y_view(chart: &BarChart) -> (f64, f64) {
    let bars = || chart.series.iter().flat_map(|s| s.bars.iter().flatten());
    let values = bars().flat_map(|b| [Some(b.y), b.low, b.high]).flatten();
    let (min, max) = extent(values.chain([0.0]));
    // All zero: a range above zero rather than around it.
    let max = if min == 0.0 && max == 0.0 { 1.0 } else { max };
    let (lo, hi) = view(min, max);
    (
        if min == 0.0 { 0.0 } else { lo },
        if max == 0.0 { 0.0 } else { hi },
    )
}

/// The x axis of a bar chart: category i spans i..i + 1, ticks (and labels) are at the centres
/// of the categories labelled.
struct Categories {
    count: usize,
    ticks: Vec<f64>,
}

impl Ranged for Categories {
    // The labels are the chart's own (`x_label_formatter`), never this default.
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, (start, end): (i32, i32)) -> i32 {
        let share = value / self.count as f64;
        start + (share * f64::from(end - start)).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        0.0..self.count as f64
    }
}

/// The chart's coordinates: categories 0..n along x, values along y.
type BarArea<'a, 'b, X> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, plotters::coord::types::RangedCoordf64>>;

/// The bars, their error bars and the zero line. Bars are drawn in pixels on `root`, so that
/// neighbours keep a pixel apart and a bar of zero is two pixels tall (told from a gap).
fn draw_bars<X: Ranged<ValueType = f64>>(
    root: &Area,
    area: &mut BarArea<'_, '_, X>,
    chart: &BarChart,
) -> Result<(), Failure> {
    let px = |x: f64, y: f64| area.backend_coord(&(x, y));
    let zero = px(0.0, 0.0).1;
    let bar_w = GROUP_FILL / chart.series.len() as f64;
    let mut whiskers = Vec::new();
    for (s, series) in chart.series.iter().enumerate() {
        for (i, bar) in series.bars.iter().enumerate() {
            let Some(bar) = bar else {
                continue;
            };
            let x0 = i as f64 + (1.0 - GROUP_FILL) / 2.0 + s as f64 * bar_w;
            let (left, right) = (px(x0, 0.0).0, px(x0 + bar_w, 0.0).0);
            let width = if right - left >= 6 {
                right - left - 1
            } else {
                (right - left).max(1)
            };
            let end = px(0.0, bar.y).1;
            let (top, bottom) = if bar.y >= 0.0 {
                (end.min(zero - 2), zero - 1)
            } else {
                (zero + 1, end.max(zero + 2))
            };
            let rect = Rectangle::new(
                [(left, top), (left + width - 1, bottom)],
                series_colour(s).filled(),
            );
            root.draw(&rect)?;
            if bar.low.is_some() || bar.high.is_some() {
                let (low, high) = (bar.low.unwrap_or(bar.y), bar.high.unwrap_or(bar.y));
                let cap = (width / 2).clamp(2, 5);
                whiskers.push((cap, (x0 + bar_w / 2.0, low, high)));
            }
        }
    }
    for (cap, bar) in whiskers {
        draw_error_bars(area, &[bar], cap, INK)?;
    }
    let n = chart.categories.len() as f64;
    area.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, 0.0), (n, 0.0)],
        INK,
    )))?;
    Ok(())
}

/// The categories labelled, with their labels, for groups `group_w` pixels wide: every one
/// if all fit in full; else every `step`-th, the smallest step whose room (step groups) fits
/// `LABEL_MIN_CHARS` characters, each shortened to its room; none if even one label for all
/// of them would not fit.
fn category_labels(categories: &[String], group_w: f64) -> Result<Vec<(usize, String)>, Failure> {
    let all = categories.len();
    let room = |groups: usize| (groups.min(all) as f64 * group_w) as i32 - LABEL_GAP;
    let width = |label: &str| text_width(label, LABEL_PX);
    let mut fits_in_full = true;
    for c in categories {
        if c.chars().count() > LABEL_MAX_CHARS || width(c)? > room(1) {
            fits_in_full = false;
            break;
        }
    }
    if fits_in_full {
        return Ok(categories.iter().cloned().enumerate().collect());
    }
    let longest = categories
        .iter()
        .map(|c| c.chars().count())
        .max()
        .unwrap_or(0);
    let shortest = width(&"m".repeat(longest.min(LABEL_MIN_CHARS)))?;
    let Some(step) = (1..=all).find(|&k| shortest <= room(k)) else {
        return Ok(Vec::new());
    };
    let mut shown = Vec::new();
    for (i, c) in categories.iter().enumerate().step_by(step) {
        let label: String = c.chars().take(LABEL_MAX_CHARS).collect();
        shown.push((i, fit(&label, LABEL_PX, room(step))?));
    }
    Ok(shown)
}

/// Refuses what cannot be drawn, naming the series and category.
fn check(chart: &BarChart) -> Result<(), Failure> {
    if chart.series.is_empty() {
        return Err(Failure::Invalid("no series".to_string()));
    }
    if chart.categories.is_empty() {
        return Err(Failure::Invalid("no categories".to_string()));
    }
    let n = chart.categories.len();
    for s in &chart.series {
        if s.bars.len() > n {
            return Err(Failure::Invalid(format!(
                "series {:?} has {} bars for {n} categor{}",
                s.name,
                s.bars.len(),
                if n == 1 { "y" } else { "ies" }
            )));
        }
    }
    if chart
        .series
        .iter()
        .all(|s| s.bars.iter().all(Option::is_none))
    {
        return Err(Failure::Invalid("no bars in any series".to_string()));
    }
    for s in &chart.series {
        for (bar, category) in s.bars.iter().zip(&chart.categories) {
            if let Some(b) = bar {
                let at = || format!("series {:?}, category {category:?}", s.name);
                check_values(at, &[("y", b.y)], b.low, b.high)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CHART_HEIGHT, CHART_WIDTH, SERIES_COLOURS};

    fn chart(categories: &[&str], series: Vec<BarSeries>) -> BarChart {
        BarChart {
            title: "Viseme usage".into(),
            x_label: "viseme".into(),
            y_label: "% of frames".into(),
            categories: categories.iter().map(|c| c.to_string()).collect(),
            series,
        }
    }

    fn series(name: &str, values: &[Option<f64>]) -> BarSeries {
        BarSeries {
            name: name.into(),
            bars: values.iter().map(|v| v.map(Bar::new)).collect(),
        }
    }

    fn invalid(chart: BarChart) -> String {
        match render(&chart) {
            Err(Failure::Invalid(message)) => message,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_bars_of_each_series_are_drawn_side_by_side_in_its_colour() {
        let mut a = series("Animator A", &[Some(40.0), Some(20.0), Some(5.0)]);
        a.bars[0] = Some(Bar {
            y: 40.0,
            low: Some(35.0),
            high: Some(44.0),
        });
        let b = series("Mouthpiece", &[Some(10.0), Some(10.0), Some(10.0)]);
        let c = render(&chart(&["Neutral", "Ah", "M"], vec![a, b])).unwrap();
        assert_eq!((c.width, c.height), (CHART_WIDTH, CHART_HEIGHT));
        assert_eq!(c.rgb[..3], [255, 255, 255]);
        let (a, b) = (c.pixels(SERIES_COLOURS[0]), c.pixels(SERIES_COLOURS[1]));
        // 65 vs 30 units of height over bars of the same width (plus equal legend swatches).
        assert!(a.len() > 1000 && b.len() > 500, "{} {}", a.len(), b.len());
        assert!(a.len() > b.len() * 3 / 2, "{} {}", a.len(), b.len());
        assert_eq!(c.count(SERIES_COLOURS[2]), 0);
        // In each group the first series' bar comes first: the leftmost pixels are its.
        let leftmost = |p: &[(usize, usize)]| p.iter().map(|&(x, _)| x).min().unwrap();
        assert!(leftmost(&a) < leftmost(&b));
    }

    #[test]
    fn a_series_without_a_category_has_a_gap_there() {
        let full = chart(
            &["Ah", "Ee", "Oh"],
            vec![
                series("a", &[Some(3.0), Some(3.0), Some(3.0)]),
                series("b", &[Some(2.0), Some(2.0), Some(2.0)]),
            ],
        );
        let mut gaps = full.clone();
        gaps.series[1].bars[1] = None;
        gaps.series[1].bars.truncate(2);
        let (full, gaps) = (render(&full).unwrap(), render(&gaps).unwrap());
        assert_eq!(full.count(SERIES_COLOURS[0]), gaps.count(SERIES_COLOURS[0]));
        let (all, one) = (full.count(SERIES_COLOURS[1]), gaps.count(SERIES_COLOURS[1]));
        assert!(one < all / 2 && one > all / 4, "{one} of {all}");
        // Only the first category's bar is left of the middle; right of it, the legend.
        let bars_right_of_first_group = |image: &Image| {
            let p = image.pixels(SERIES_COLOURS[1]);
            p.iter().filter(|&&(x, _)| x > 300 && x < 600).count()
        };
        assert!(bars_right_of_first_group(&full) > 1000);
        assert_eq!(bars_right_of_first_group(&gaps), 0);
    }

    #[test]
    fn negative_bars_hang_below_zero() {
        // No names: no legend, so every pixel of the colour is a bar.
        let c = render(&BarChart {
            categories: vec!["up".into(), "down".into()],
            series: vec![series("", &[Some(10.0), Some(-10.0)])],
            ..BarChart::default()
        })
        .unwrap();
        let p = c.pixels(SERIES_COLOURS[0]);
        let middle = p.iter().map(|&(x, _)| x).sum::<usize>() / p.len();
        let rows = |left: bool| {
            let ys = p
                .iter()
                .filter(|&&(x, _)| (x < middle) == left)
                .map(|&(_, y)| y);
            ys.clone().min().unwrap()..=ys.max().unwrap()
        };
        let (up, down) = (rows(true), rows(false));
        assert!(up.end() < down.start(), "{up:?} {down:?}");
        let (h_up, h_down) = (up.end() - up.start(), down.end() - down.start());
        assert!(h_up.abs_diff(h_down) <= 2, "{up:?} {down:?}");

        // All below zero: the bars hang from the top, zero being the top of the axis.
        let c = render(&chart(
            &["a", "b"],
            vec![series("s", &[Some(-3.0), Some(-1.0)])],
        ));
        assert!(c.unwrap().count(SERIES_COLOURS[0]) > 500);
    }

    #[test]
    fn degenerate_charts_are_drawn_or_refused_without_panicking() {
        let one = render(&chart(&["only"], vec![series("one", &[Some(0.7)])])).unwrap();
        assert!(one.count(SERIES_COLOURS[0]) > 1000);
        // Bars of zero are two pixels tall on the axis, beside the legend swatch.
        let zeros = chart(&["a", "b"], vec![series("", &[Some(0.0), Some(0.0)])]);
        assert!(render(&zeros).unwrap().count(SERIES_COLOURS[0]) > 100);
        let many: Vec<String> = (0..2000).map(|i| format!("c{i}")).collect();
        let crowded = BarChart {
            categories: many,
            series: (0..40)
                .map(|s| series(&format!("series {s}"), &[Some(s as f64); 2000]))
                .collect(),
            ..BarChart::default()
        };
        render(&crowded).unwrap();
        let long = "a category name far too long for any group ".repeat(4);
        for n in [1, 2, 12, 50, 300] {
            let categories: Vec<String> = (0..n).map(|i| format!("{long}{i}")).collect();
            let c = BarChart {
                categories,
                series: vec![series("s", &vec![Some(1.0); n])],
                ..BarChart::default()
            };
            render(&c).unwrap();
        }
        let bare = BarChart {
            categories: vec![String::new(); 3],
            series: vec![series("", &[Some(1e300), None, Some(-1e300)])],
            ..BarChart::default()
        };
        render(&bare).unwrap();

        assert_eq!(invalid(chart(&["a"], vec![])), "no series");
        assert_eq!(invalid(chart(&[], vec![series("s", &[])])), "no categories");
        assert_eq!(
            invalid(chart(&["a", "b"], vec![series("s", &[None, None])])),
            "no bars in any series"
        );
        assert_eq!(
            invalid(chart(&["a"], vec![series("s", &[Some(1.0), Some(2.0)])])),
            "series \"s\" has 2 bars for 1 category"
        );
        assert_eq!(
            invalid(chart(
                &["a", "b"],
                vec![series("s", &[Some(1.0), Some(f64::NAN)])]
            )),
            "series \"s\", category \"b\": y is NaN"
        );
        let mut inf = series("s", &[Some(1.0)]);
        inf.bars[0].as_mut().unwrap().high = Some(f64::INFINITY);
        assert_eq!(
            invalid(chart(&["a"], vec![inf])),
            "series \"s\", category \"a\": high is inf"
        );
        let mut upside_down = series("s", &[Some(1.0)]);
        upside_down.bars[0] = Some(Bar {
            y: 1.0,
            low: Some(2.0),
            high: Some(0.5),
        });
        assert_eq!(
            invalid(chart(&["a"], vec![upside_down])),
            "series \"s\", category \"a\": low 2 is above high 0.5"
        );
    }

    #[test]
    fn long_category_labels_are_shortened_or_skipped() {
        crate::style::load_font().unwrap();
        let names = |n: usize, text: &str| -> Vec<String> {
            (0..n).map(|i| format!("{text}{i}")).collect()
        };
        // Short labels with room: all, in full.
        let shown = category_labels(&names(12, "V"), 50.0).unwrap();
        assert_eq!(shown.len(), 12);
        assert_eq!(shown[11], (11, "V11".to_string()));
        // Long ones: shortened to their room, none wider than it.
        let long = "a category name far too long for any group ";
        let shown = category_labels(&names(12, long), 50.0).unwrap();
        assert!(!shown.is_empty() && shown[0].0 == 0);
        for (_, label) in &shown {
            assert!(label.ends_with(".."), "{label}");
            let step = shown.get(1).map_or(12, |s| s.0);
            let width = text_width(label, LABEL_PX).unwrap();
            assert!(width as f64 <= step as f64 * 50.0, "{label}: {width}");
        }
        // Crowded: every k-th.
        let shown = category_labels(&names(2000, "c"), 0.3).unwrap();
        assert!(shown.len() > 1 && shown.len() < 100, "{}", shown.len());
        let step = shown[1].0;
        assert!(shown.iter().enumerate().all(|(i, s)| s.0 == i * step));
    }

    #[test]
    fn write_bar_chart_names_the_file_it_cannot_write() {
        let path = Path::new("/nonexistent/dir/bars.png");
        let c = chart(&["a"], vec![series("s", &[Some(1.0)])]);
        let err = write_bar_chart(path, &c).unwrap_err().to_string();
        assert!(err.starts_with("/nonexistent/dir/bars.png: "), "{err}");
        let err = write_bar_chart(path, &chart(&["a"], vec![])).unwrap_err();
        assert_eq!(
            err.to_string(),
            "/nonexistent/dir/bars.png: cannot plot: no series"
        );
    }
}
