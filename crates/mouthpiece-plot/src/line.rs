//! Line charts: series of points joined in x order, optional error bars (say min–max over
//! seeds), Okabe & Ito's colour-blind-safe colours and a marker shape per series.

use std::path::Path;

use plotters::prelude::*;

use crate::frame::{
    axes, draw_axes, render as render_frame, title_and_legend, Labels, XTicks, SWATCH,
};
use crate::style::{
    check_values, draw_error_bars, extent, series_colour, view, Marker, TickFormat,
};
use crate::{write_rendered, Failure, Image, PlotError};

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
    write_rendered(path, render(chart))
}

/// Ticks along x at most.
const X_TICKS: usize = 8;
/// Width of the lines, in pixels.
const LINE_WIDTH: u32 = 2;
/// Half the width of an error bar's caps, in pixels.
const CAP: i32 = 5;

/// The image of `chart`, or why it cannot be drawn.
fn render(chart: &Chart) -> Result<Image, Failure> {
    check(chart)?;
    let points = || chart.series.iter().flat_map(|s| s.points.iter());
    let x_range = view_of(points().map(|p| p.x));
    let y_values = points().flat_map(|p| [Some(p.y), p.low, p.high]).flatten();
    let y_range = view_of(y_values);
    let names: Vec<&str> = chart.series.iter().map(|s| s.name.as_str()).collect();
    let labels = Labels {
        title: &chart.title,
        x: &chart.x_label,
        y: &chart.y_label,
    };
    render_frame(|root| {
        let plot = title_and_legend(root, labels.title, &names, |legend, (x, y), i| {
            let colour = series_colour(i);
            let line = PathElement::new(
                vec![(x, y), (x + SWATCH, y)],
                colour.stroke_width(LINE_WIDTH),
            );
            legend.draw(&line)?;
            Marker::of(i).draw_at(legend, (x + SWATCH / 2, y), colour)
        })?;
        let mut area = axes(&plot, &labels).build_cartesian_2d(x_range.clone(), y_range.clone())?;
        let x_format = TickFormat::of(x_range.clone(), X_TICKS);
        let x_label = |v: &f64| x_format.label(*v);
        let x_ticks = XTicks {
            most: X_TICKS,
            grid: true,
            label: &x_label,
        };
        draw_axes(&mut area, &labels, x_ticks)?;
        for (i, series) in chart.series.iter().enumerate() {
            let (colour, marker) = (series_colour(i), Marker::of(i));
            let mut points = series.points.clone();
            points.sort_by(|a, b| a.x.total_cmp(&b.x));
            let bars: Vec<(f64, f64, f64)> = points
                .iter()
                .filter(|p| p.low.is_some() || p.high.is_some())
                .map(|p| (p.x, p.low.unwrap_or(p.y), p.high.unwrap_or(p.y)))
                .collect();
            draw_error_bars(&mut area, &bars, CAP, colour)?;
            let at: Vec<(f64, f64)> = points.iter().map(|p| (p.x, p.y)).collect();
            let line = PathElement::new(at.clone(), colour.stroke_width(LINE_WIDTH));
            area.draw_series(std::iter::once(line))?;
            marker.draw(&mut area, &at, colour)?;
        }
        Ok(())
    })
}

/// The range an axis shows for `values`.
fn view_of(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (min, max) = extent(values);
    let (lo, hi) = view(min, max);
    lo..hi
}

/// Refuses what cannot be drawn, naming the series and point.
fn check(chart: &Chart) -> Result<(), Failure> {
    if chart.series.iter().all(|s| s.points.is_empty()) {
        return Err(Failure::Invalid(if chart.series.is_empty() {
            "no series".to_string()
        } else {
            "no points in any series".to_string()
        }));
    }
    for s in &chart.series {
        for (i, p) in s.points.iter().enumerate() {
            let at = || format!("series {:?}, point {}", s.name, i + 1);
            check_values(at, &[("x", p.x), ("y", p.y)], p.low, p.high)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CHART_HEIGHT, CHART_WIDTH, SERIES_COLOURS};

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

    fn invalid(chart: &Chart) -> String {
        match render(chart) {
            Err(Failure::Invalid(message)) => message,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn every_series_is_drawn_in_its_own_colour() {
        let mut a = series("default", &[(3.0, 0.62), (1.0, 0.55), (2.0, 0.60)]);
        a.points[0].low = Some(0.60);
        a.points[0].high = Some(0.64);
        let b = series("paper", &[(1.0, 0.5), (2.0, 0.58), (3.0, 0.59)]);
        let c = render(&chart(vec![a, b])).unwrap();
        assert_eq!((c.width, c.height), (CHART_WIDTH, CHART_HEIGHT));
        assert_eq!(c.rgb[..3], [255, 255, 255]);
        assert!(c.count(SERIES_COLOURS[0]) > 200);
        assert!(c.count(SERIES_COLOURS[1]) > 200);
        assert_eq!(c.count(SERIES_COLOURS[2]), 0);
    }

    #[test]
    fn lines_run_where_the_data_go() {
        // One rising line, no legend: its pixels climb from left to right.
        let rising = Chart {
            series: vec![series("", &[(0.0, 0.0), (10.0, 10.0)])],
            ..Chart::default()
        };
        let p = render(&rising).unwrap().pixels(SERIES_COLOURS[0]);
        let (left, right): (Vec<_>, Vec<_>) = p.iter().partition(|&&(x, _)| x < 400);
        let mean_y = |q: &[&(usize, usize)]| q.iter().map(|p| p.1).sum::<usize>() / q.len();
        assert!(mean_y(&left) > mean_y(&right) + 100, "{left:?}");
    }

    #[test]
    fn degenerate_charts_are_drawn_or_refused_without_panicking() {
        let one = render(&chart(vec![series("one", &[(5.0, 0.7)])])).unwrap();
        assert!(one.count(SERIES_COLOURS[0]) > 20);
        let flat = series("flat", &[(0.0, 2.0), (1.0, 2.0), (2.0, 2.0)]);
        let empty = series("nothing yet", &[]);
        let c = render(&chart(vec![empty, flat])).unwrap();
        assert!(c.count(SERIES_COLOURS[1]) > 200);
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
        let mut crowded = chart(many);
        crowded.title = long.repeat(4);
        crowded.x_label = long.clone();
        render(&crowded).unwrap();

        assert_eq!(invalid(&chart(vec![])), "no series");
        assert_eq!(
            invalid(&chart(vec![series("a", &[])])),
            "no points in any series"
        );
        let nan = chart(vec![series("a", &[(0.0, 1.0), (1.0, f64::NAN)])]);
        assert_eq!(invalid(&nan), "series \"a\", point 2: y is NaN");
        let mut bar = series("b", &[(0.0, 1.0)]);
        bar.points[0].low = Some(2.0);
        bar.points[0].high = Some(1.0);
        let err = invalid(&chart(vec![bar]));
        assert!(err.contains("low 2 is above high 1"), "{err}");
    }

    #[test]
    fn the_same_chart_gives_the_same_pixels() {
        let c = chart(vec![series("a", &[(0.0, 1.0), (1.0, 3.0)])]);
        assert_eq!(render(&c).unwrap(), render(&c).unwrap());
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
}
