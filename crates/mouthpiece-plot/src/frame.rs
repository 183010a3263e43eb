//! What line and bar charts share around their data: an 800 × 500 white image, the title on
//! top, the legend at the right (when any series has a name), the axes and their names.

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::style::{fit, load_font, text, text_width, truncate, TickFormat, INK, MARGIN};
use crate::{Failure, Image, CHART_HEIGHT, CHART_WIDTH};

/// A drawing area of the image being drawn, in pixels.
pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Title size in pixels.
const TITLE_PX: u32 = 20;
/// Tick label and legend size in pixels.
pub(crate) const LABEL_PX: u32 = 14;
/// Axis name size in pixels.
const AXIS_NAME_PX: u32 = 15;
/// Legend names longer than this are shortened.
const LEGEND_CHARS: usize = 20;
/// Length of the sample before a legend name.
pub(crate) const SWATCH: i32 = 28;
/// Height of a legend entry.
const LEGEND_ROW: i32 = 24;
/// Light grid lines at the ticks.
const GRID: RGBColor = RGBColor(228, 228, 228);

/// The title and axis names of a chart (empty: none).
pub(crate) struct Labels<'a> {
    pub(crate) title: &'a str,
    pub(crate) x: &'a str,
    pub(crate) y: &'a str,
}

/// Renders a CHART_WIDTH × CHART_HEIGHT chart on white: `draw` gets the whole image.
pub(crate) fn render(draw: impl FnOnce(&Area) -> Result<(), Failure>) -> Result<Image, Failure> {
    load_font()?;
    let (width, height) = (CHART_WIDTH, CHART_HEIGHT);
    let mut rgb = vec![255; width * height * 3];
    {
        let size = (width as u32, height as u32);
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root)?;
        root.present()?;
    }
    Ok(Image { width, height, rgb })
}

/// Writes the title and the legend of `names` (`swatch(area, (x, y), i)` draws series i's
/// sample rightwards from x, centred on row y) and returns the area left for the plot.
pub(crate) fn title_and_legend<'a>(
    root: &Area<'a>,
    title: &str,
    names: &[&str],
    swatch: impl Fn(&Area<'a>, (i32, i32), usize) -> Result<(), Failure>,
) -> Result<Area<'a>, Failure> {
    let width = root.dim_in_pixel().0 as i32;
    let body = if title.is_empty() {
        root.clone()
    } else {
        let title = fit(title, TITLE_PX, width - 2 * MARGIN as i32)?;
        root.titled(&title, text(TITLE_PX))?
    };
    let names: Vec<String> = names.iter().map(|n| truncate(n, LEGEND_CHARS)).collect();
    if names.iter().all(|n| n.is_empty()) {
        return Ok(body);
    }
    let mut widest = 0;
    for name in &names {
        widest = widest.max(text_width(name, LABEL_PX)?);
    }
    let legend_width = SWATCH + 8 + widest + MARGIN as i32;
    let (plot, legend) = body.split_horizontally(width - legend_width);
    let x = 0;
    let room = ((legend.dim_in_pixel().1 as i32 - 2 * MARGIN as i32) / LEGEND_ROW).max(1) as usize;
    let style = text(LABEL_PX).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, name) in names.iter().enumerate() {
        let y = MARGIN as i32 + LEGEND_ROW / 2 + i as i32 * LEGEND_ROW;
        if i + 1 == room && names.len() > room {
            let more = format!("+{} more", names.len() - i);
            legend.draw(&Text::new(more, (x, y), style.clone()))?;
            break;
        }
        swatch(&legend, (x, y), i)?;
        legend.draw(&Text::new(name.clone(), (x + SWATCH + 8, y), style.clone()))?;
    }
    Ok(plot)
}

/// The chart builder on `plot` with room for tick labels and the axis names `labels`.
pub(crate) fn axes<'a, 'b>(
    plot: &'b Area<'a>,
    labels: &Labels,
) -> ChartBuilder<'b, 'static, BitMapBackend<'a>> {
    let mut builder = ChartBuilder::on(plot);
    builder
        .margin(MARGIN)
        .x_label_area_size(if labels.x.is_empty() { 28 } else { 48 })
        .y_label_area_size(if labels.y.is_empty() { 56 } else { 76 });
    builder
}

/// How the x axis is labelled.
pub(crate) struct XTicks<'a, T> {
    /// Tick labels at most.
    pub(crate) most: usize,
    /// Grid lines at the ticks.
    pub(crate) grid: bool,
    /// Writes a tick's label.
    pub(crate) label: &'a dyn Fn(&T) -> String,
}

/// Ticks along y at most.
const Y_TICKS: usize = 7;

/// Draws the axes of `chart` with grid lines at the y ticks (and as `x` says, at the x ticks)
/// and the axis names of `labels`, shortened to fit.
pub(crate) fn draw_axes<X, Y>(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<X, Y>>,
    labels: &Labels,
    x: XTicks<'_, X::ValueType>,
) -> Result<(), Failure>
where
    X: Ranged + ValueFormatter<X::ValueType>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let y_format = TickFormat::of(chart.y_range(), Y_TICKS);
    let y_label = |v: &f64| y_format.label(*v);
    let (plot_w, plot_h) = chart.plotting_area().dim_in_pixel();
    let x_name = fit(labels.x, AXIS_NAME_PX, plot_w as i32)?;
    let y_name = fit(labels.y, AXIS_NAME_PX, plot_h as i32)?;
    let mut mesh = chart.configure_mesh();
    mesh.bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
        .axis_style(INK)
        .x_labels(x.most)
        .y_labels(Y_TICKS)
        .y_label_formatter(&y_label)
        .label_style(text(LABEL_PX))
        .axis_desc_style(text(AXIS_NAME_PX))
        .x_desc(x_name)
        .y_desc(y_name);
    mesh.x_label_formatter(x.label);
    if !x.grid {
        mesh.disable_x_mesh();
    }
    mesh.draw()?;
    Ok(())
}
