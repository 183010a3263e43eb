//! Confusion heat maps: row-normalised cells shaded white to dark blue, each with its
//! percentage, the diagonal framed.

use std::path::Path;

use mouthpiece_core::{MouthClass, Viseme};

use super::canvas::{text_width, Canvas, ADVANCE, GLYPH_HEIGHT, INK, LINE, SCALE, WHITE};
use super::PlotError;
use crate::score::Counts;

const CELL: usize = 44;
const MARGIN: usize = 16;

/// Writes the 12-set confusion heat map of `counts` to `path`.
pub fn write_confusion12(path: &Path, title: &str, counts: &Counts) -> Result<(), PlotError> {
    let names: Vec<&str> = Viseme::ALL.iter().map(|v| v.name()).collect();
    let rows: Vec<Vec<u64>> = counts.confusion12.iter().map(|r| r.to_vec()).collect();
    heat_map(title, &names, &rows).write_png(path)
}

/// Writes the mouth-class confusion heat map of `counts` to `path`.
pub fn write_confusion_class(path: &Path, title: &str, counts: &Counts) -> Result<(), PlotError> {
    let names: Vec<&str> = MouthClass::ALL.iter().map(|c| c.name()).collect();
    let rows: Vec<Vec<u64>> = counts.confusion_class.iter().map(|r| r.to_vec()).collect();
    heat_map(title, &names, &rows).write_png(path)
}

/// The image of a square matrix: title on top, predicted labels above the columns (written
/// upwards), reference labels left of the rows, an axis name beside each.
fn heat_map(title: &str, names: &[&str], rows: &[Vec<u64>]) -> Canvas {
    let label_px = names.iter().map(|n| n.len()).max().unwrap_or(0) * ADVANCE;
    let n = names.len();
    let left = MARGIN + LINE + 8 + label_px + 8;
    let top = MARGIN + 2 * LINE + 8 + label_px + 8;
    let width = (left + n * CELL + MARGIN).max(MARGIN * 2 + text_width(title));
    let height = top + n * CELL + MARGIN;
    let mut c = Canvas::new(width, height);
    c.text(MARGIN, MARGIN, title, INK);
    let axis_y = MARGIN + LINE + 4;
    let axis_len = "predicted".len() * ADVANCE;
    c.text(
        left + (n * CELL).saturating_sub(axis_len) / 2,
        axis_y,
        "predicted",
        INK,
    );
    let axis_x_len = "reference".len() * ADVANCE;
    c.text_up(
        MARGIN,
        top + (n * CELL).saturating_sub(axis_x_len) / 2 + axis_x_len,
        "reference",
        INK,
    );
    for (i, name) in names.iter().enumerate() {
        let x = left + i * CELL + (CELL - GLYPH_HEIGHT) / 2;
        c.text_up(x, top - 8, name, INK);
        let y = top + i * CELL + (CELL - GLYPH_HEIGHT) / 2;
        c.text(left - 8 - name.len() * ADVANCE, y, name, INK);
    }
    for (i, row) in rows.iter().enumerate() {
        let total: u64 = row.iter().sum();
        for (j, &count) in row.iter().enumerate() {
            let share = if total == 0 {
                0.0
            } else {
                count as f64 / total as f64
            };
            cell(&mut c, left + j * CELL, top + i * CELL, share, total > 0);
            if i == j {
                // The diagonal (right answers) framed, so it reads at a glance.
                c.rect_outline(left + j * CELL, top + i * CELL, CELL, CELL, INK);
            }
        }
    }
    c
}

fn cell(c: &mut Canvas, x: usize, y: usize, share: f64, has_frames: bool) {
    let colour = shade(share);
    c.rect(x, y, CELL, CELL, colour);
    c.rect_outline(x, y, CELL, CELL, [200, 200, 200]);
    if !has_frames {
        return;
    }
    let text = format!("{:.0}", 100.0 * share);
    let ink = if share > 0.5 { WHITE } else { INK };
    let tx = x + (CELL - (text.len() * ADVANCE - SCALE)) / 2;
    c.text(tx, y + (CELL - GLYPH_HEIGHT) / 2, &text, ink);
}

/// White (0) to dark blue (1).
fn shade(share: f64) -> [u8; 3] {
    let t = share.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    [mix(255.0, 8.0), mix(255.0, 48.0), mix(255.0, 107.0)]
}

#[cfg(test)]
mod tests {
    use super::super::canvas::{glyph_rows, unknown_glyph};
    use super::*;

    #[test]
    fn font_has_every_character_the_labels_use() {
        let text: String = Viseme::ALL.iter().map(|v| v.name()).collect::<String>()
            + &MouthClass::ALL.iter().map(|c| c.name()).collect::<String>()
            + "predicted reference 0123456789 %";
        for ch in text.chars() {
            assert_ne!(glyph_rows(ch), unknown_glyph(), "{ch:?}");
        }
    }

    #[test]
    fn shading_runs_white_to_blue() {
        assert_eq!(shade(0.0), [255, 255, 255]);
        assert_eq!(shade(1.0), [8, 48, 107]);
    }
}
