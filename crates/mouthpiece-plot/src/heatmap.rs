//! Confusion heat maps: row-normalised cells shaded white to dark blue, each with its
//! percentage, the diagonal framed.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::frame::Area;
use crate::style::{load_font, text, text_width, INK, MARGIN};
use crate::{write_rendered, Failure, Image, PlotError};

/// Side of a cell in pixels.
const CELL: i32 = 44;
/// Size of the labels in pixels.
const LABEL_PX: u32 = 14;
/// Size of the title in pixels.
const TITLE_PX: u32 = 18;
/// Space between labels and what they name.
const GAP: i32 = 8;
const CELL_EDGE: RGBColor = RGBColor(200, 200, 200);

/// Writes the heat map of the confusion matrix `rows` (row i: how often reference class
/// `names[i]` was predicted as each class) to `path`: `title` on top, predicted classes above
/// the columns (written upwards), reference classes left of the rows, each row shaded by its
/// shares. A matrix that is not square with a row and column per name is refused.
pub fn write_heat_map<R: AsRef<[u64]>>(
    path: &Path,
    title: &str,
    names: &[&str],
    rows: &[R],
) -> Result<(), PlotError> {
    write_rendered(
        path,
        check(names, rows).and_then(|()| render(title, names, rows)),
    )
}

fn check<R: AsRef<[u64]>>(names: &[&str], rows: &[R]) -> Result<(), Failure> {
    let n = names.len();
    if n == 0 {
        return Err(Failure::Invalid("no classes".into()));
    }
    if rows.len() != n {
        return Err(Failure::Invalid(format!(
            "{} rows for {n} classes",
            rows.len()
        )));
    }
    for (i, row) in rows.iter().enumerate() {
        let cells = row.as_ref().len();
        if cells != n {
            return Err(Failure::Invalid(format!(
                "row {} has {cells} cells for {n} classes",
                i + 1
            )));
        }
    }
    Ok(())
}

/// The image: its size follows from the labels' and the title's widths.
fn render<R: AsRef<[u64]>>(title: &str, names: &[&str], rows: &[R]) -> Result<Image, Failure> {
    load_font()?;
    let mut label_w = 0;
    for name in names {
        label_w = label_w.max(text_width(name, LABEL_PX)?);
    }
    let n = names.len() as i32;
    let line = LABEL_PX as i32 + 4;
    let left = MARGIN as i32 + line + GAP + label_w + GAP;
    let top = MARGIN as i32 + TITLE_PX as i32 + GAP + line + GAP + label_w + GAP;
    let width =
        (left + n * CELL + MARGIN as i32).max(2 * MARGIN as i32 + text_width(title, TITLE_PX)?);
    let height = top + n * CELL + MARGIN as i32;
    let (w, h) = (width as usize, height as usize);
    let mut rgb = vec![255; w * h * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w as u32, h as u32)).into_drawing_area();
        draw(&root, title, names, rows, (left, top))?;
        root.present()?;
    }
    Ok(Image {
        width: w,
        height: h,
        rgb,
    })
}

/// Draws the labels and cells, the first cell's corner at `(left, top)`.
fn draw<R: AsRef<[u64]>>(
    root: &Area,
    title: &str,
    names: &[&str],
    rows: &[R],
    (left, top): (i32, i32),
) -> Result<(), Failure> {
    let n = names.len() as i32;
    let m = MARGIN as i32;
    let anchored = |h, v| text(LABEL_PX).pos(Pos::new(h, v));
    let upwards = |h, v| anchored(h, v).transform(FontTransform::Rotate270);
    root.draw(&Text::new(title, (m, m), text(TITLE_PX)))?;
    let middle = |start: i32| start + n * CELL / 2;
    let above = m + TITLE_PX as i32 + GAP;
    root.draw(&Text::new(
        "predicted",
        (middle(left), above),
        anchored(HPos::Center, VPos::Top),
    ))?;
    root.draw(&Text::new(
        "reference",
        (m, middle(top)),
        upwards(HPos::Center, VPos::Top),
    ))?;
    for (i, name) in names.iter().enumerate() {
        let centre = |start: i32| start + i as i32 * CELL + CELL / 2;
        root.draw(&Text::new(
            *name,
            (centre(left), top - GAP),
            upwards(HPos::Left, VPos::Center),
        ))?;
        root.draw(&Text::new(
            *name,
            (left - GAP, centre(top)),
            anchored(HPos::Right, VPos::Center),
        ))?;
    }
    for (i, row) in rows.iter().enumerate() {
        let row = row.as_ref();
        let total: u64 = row.iter().sum();
        for (j, &count) in row.iter().enumerate() {
            let share = if total == 0 {
                0.0
            } else {
                count as f64 / total as f64
            };
            let corner = (left + j as i32 * CELL, top + i as i32 * CELL);
            cell(root, corner, share, total > 0)?;
            if i == j {
                // The diagonal (right answers) framed, so it reads at a glance.
                let (x, y) = corner;
                root.draw(&Rectangle::new([(x, y), (x + CELL - 1, y + CELL - 1)], INK))?;
            }
        }
    }
    Ok(())
}

/// One cell at `(x, y)`, shaded by `share`, with its percentage if its row has frames.
fn cell(root: &Area, (x, y): (i32, i32), share: f64, has_frames: bool) -> Result<(), Failure> {
    let corners = [(x, y), (x + CELL - 1, y + CELL - 1)];
    root.draw(&Rectangle::new(corners, shade(share).filled()))?;
    root.draw(&Rectangle::new(corners, CELL_EDGE))?;
    if has_frames {
        let ink = if share > 0.5 { WHITE } else { INK };
        let style = text(LABEL_PX)
            .color(&ink)
            .pos(Pos::new(HPos::Center, VPos::Center));
        let percent = format!("{:.0}", 100.0 * share);
        root.draw(&Text::new(percent, (x + CELL / 2, y + CELL / 2), style))?;
    }
    Ok(())
}

/// White (0) to dark blue (1).
fn shade(share: f64) -> RGBColor {
    let t = share.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(mix(255.0, 8.0), mix(255.0, 48.0), mix(255.0, 107.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAMES: [&str; 3] = ["Ah", "Ee", "W-Oo"];

    #[test]
    fn shading_runs_white_to_blue() {
        assert_eq!(shade(0.0), RGBColor(255, 255, 255));
        assert_eq!(shade(1.0), RGBColor(8, 48, 107));
    }

    #[test]
    fn each_row_is_shaded_by_its_shares() {
        let rows = [[10, 0, 0], [5, 5, 0], [0, 0, 0]];
        let image = render("test", &NAMES, &rows).unwrap();
        // The first row's diagonal is all right answers: one dark cell; the second row's
        // two half-shaded ones; the empty row none.
        let full = image.count([8, 48, 107]);
        let half = shade(0.5);
        assert!(full > 30 * 30, "{full}");
        assert!(image.count([half.0, half.1, half.2]) > 2 * 30 * 30);
        assert_eq!(image, render("test", &NAMES, &rows).unwrap());
    }

    #[test]
    fn a_matrix_that_is_not_square_is_refused() {
        let message = |names: &[&str], rows: &[Vec<u64>]| match check(names, rows) {
            Err(Failure::Invalid(m)) => m,
            other => panic!("{other:?}"),
        };
        assert_eq!(message(&NAMES, &[vec![1, 2, 3]]), "1 rows for 3 classes");
        let rows = vec![vec![1, 2, 3], vec![1, 2], vec![1, 2, 3]];
        assert_eq!(message(&NAMES, &rows), "row 2 has 2 cells for 3 classes");
        assert_eq!(message(&[], &[]), "no classes");
        let err = write_heat_map(
            Path::new("/nonexistent/dir/c.png"),
            "t",
            &NAMES,
            &[[1u64; 3]; 3],
        );
        assert!(err
            .unwrap_err()
            .to_string()
            .starts_with("/nonexistent/dir/c.png: cannot write"));
    }
}
