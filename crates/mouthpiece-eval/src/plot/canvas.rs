//! The drawing surface every plot shares: an RGB image on a white background with rectangles,
//! thick lines, filled markers, text in a built-in 5×7 bitmap font (so no font files are
//! needed) and PNG output.

use std::io::BufWriter;
use std::path::Path;

use super::PlotError;

/// Pixel scale of the 5×7 font: glyphs are 10×14, 12 px apart.
pub(super) const SCALE: usize = 2;
/// Horizontal distance between the starts of two characters.
pub(super) const ADVANCE: usize = 6 * SCALE;
/// Height of a line of text, with a little space below it.
pub(super) const LINE: usize = 8 * SCALE;
/// Height of a glyph's ink.
pub(super) const GLYPH_HEIGHT: usize = 7 * SCALE;
/// Text and axis colour.
pub(super) const INK: [u8; 3] = [20, 20, 20];
/// The background.
pub(super) const WHITE: [u8; 3] = [255, 255, 255];

/// Width in pixels of `text` in the built-in font.
pub(super) fn text_width(text: &str) -> usize {
    text.chars().count() * ADVANCE
}

/// `text` cut to at most `max` characters, the last two of a shortened one being `..`.
pub(super) fn truncate(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        return text.to_string();
    }
    let kept: String = text.chars().take(max.saturating_sub(2)).collect();
    kept + ".."
}

/// An RGB image being drawn.
pub(super) struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    /// A white image.
    pub(super) fn new(width: usize, height: usize) -> Canvas {
        Canvas {
            width,
            height,
            rgb: vec![255; width * height * 3],
        }
    }

    #[cfg(test)]
    pub(super) fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    #[cfg(test)]
    pub(super) fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        let i = (y * self.width + x) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Colours one pixel; outside the image does nothing.
    pub(super) fn set(&mut self, x: usize, y: usize, colour: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = (y * self.width + x) * 3;
            self.rgb[i..i + 3].copy_from_slice(&colour);
        }
    }

    /// [`Canvas::set`] for signed coordinates (left of or above the image does nothing).
    fn set_signed(&mut self, x: i64, y: i64, colour: [u8; 3]) {
        if x >= 0 && y >= 0 {
            self.set(x as usize, y as usize, colour);
        }
    }

    /// A filled rectangle, top-left corner at (x, y).
    pub(super) fn rect(&mut self, x: usize, y: usize, w: usize, h: usize, colour: [u8; 3]) {
        for yy in y..y + h {
            for xx in x..x + w {
                self.set(xx, yy, colour);
            }
        }
    }

    /// A one-pixel frame.
    pub(super) fn rect_outline(&mut self, x: usize, y: usize, w: usize, h: usize, colour: [u8; 3]) {
        if w == 0 || h == 0 {
            return;
        }
        for xx in x..x + w {
            self.set(xx, y, colour);
            self.set(xx, y + h - 1, colour);
        }
        for yy in y..y + h {
            self.set(x, yy, colour);
            self.set(x + w - 1, yy, colour);
        }
    }

    /// The pixels within `radius` of (cx, cy) for which `inside(dx, dy)` holds, dx and dy
    /// being the pixel's offset from the centre in units of `radius`.
    pub(super) fn fill_shape(
        &mut self,
        cx: f64,
        cy: f64,
        radius: f64,
        colour: [u8; 3],
        inside: impl Fn(f64, f64) -> bool,
    ) {
        let reach = radius.ceil() as i64 + 1;
        let (px, py) = (cx.round() as i64, cy.round() as i64);
        for y in py - reach..=py + reach {
            for x in px - reach..=px + reach {
                let (dx, dy) = ((x as f64 - cx) / radius, (y as f64 - cy) / radius);
                if inside(dx, dy) {
                    self.set_signed(x, y, colour);
                }
            }
        }
    }

    /// A filled disc.
    pub(super) fn disc(&mut self, cx: f64, cy: f64, radius: f64, colour: [u8; 3]) {
        self.fill_shape(cx, cy, radius, colour, |dx, dy| dx * dx + dy * dy <= 1.0);
    }

    /// A line `width` pixels thick with round ends, from (x0, y0) to (x1, y1).
    pub(super) fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, width: f64, colour: [u8; 3]) {
        let radius = (width / 2.0).max(0.5);
        let length = (x1 - x0).hypot(y1 - y0);
        // Discs every half pixel along the line: no gaps, and cheap at this image size.
        let steps = (length * 2.0).ceil().max(1.0) as usize;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            self.disc(x0 + (x1 - x0) * t, y0 + (y1 - y0) * t, radius, colour);
        }
    }

    /// Left to right, top-left corner at (x, y).
    pub(super) fn text(&mut self, x: usize, y: usize, text: &str, colour: [u8; 3]) {
        for (i, ch) in text.chars().enumerate() {
            self.glyph(ch, colour, |gx, gy| (x + i * ADVANCE + gx, y + gy));
        }
    }

    /// Bottom to top (rotated a quarter turn anticlockwise), baseline start at (x, y).
    pub(super) fn text_up(&mut self, x: usize, y: usize, text: &str, colour: [u8; 3]) {
        for (i, ch) in text.chars().enumerate() {
            let base = y.saturating_sub(i * ADVANCE);
            self.glyph(ch, colour, |gx, gy| (x + gy, base.saturating_sub(gx)));
        }
    }

    /// Draws a glyph's scaled pixels through `place` (glyph pixel → image pixel).
    fn glyph(&mut self, ch: char, colour: [u8; 3], place: impl Fn(usize, usize) -> (usize, usize)) {
        let rows = glyph_rows(ch);
        for (gy, bits) in rows.iter().enumerate() {
            for gx in 0..5 {
                if bits & (0b10000 >> gx) == 0 {
                    continue;
                }
                for dy in 0..SCALE {
                    for dx in 0..SCALE {
                        let (px, py) = place(gx * SCALE + dx, gy * SCALE + dy);
                        self.set(px, py, colour);
                    }
                }
            }
        }
    }

    /// Writes the image as an 8-bit RGB PNG.
    pub(super) fn write_png(&self, path: &Path) -> Result<(), PlotError> {
        let name = path.display().to_string();
        let file = std::fs::File::create(path).map_err(|error| PlotError::Io {
            path: name.clone(),
            error,
        })?;
        let png_error = |error| PlotError::Png {
            path: name.clone(),
            error,
        };
        let mut encoder =
            png::Encoder::new(BufWriter::new(file), self.width as u32, self.height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(png_error)?;
        writer.write_image_data(&self.rgb).map_err(png_error)?;
        writer.finish().map_err(png_error)
    }
}

/// The glyph of `ch`, rows top down, bit 4 leftmost: 5×7 above the baseline, and an eighth
/// row (in the line's spacing) for the descenders of g, j, p, q and y; a question mark for
/// characters the font lacks.
pub(super) fn glyph_rows(ch: char) -> [u8; 8] {
    let ch = match ch {
        '\u{2212}' | '\u{2013}' | '\u{2014}' => '-', // minus sign, en and em dash
        '\u{00d7}' => 'x',                           // multiplication sign
        other => other,
    };
    if let Some((_, rows)) = DESCENDING.iter().find(|(c, _)| *c == ch) {
        return *rows;
    }
    let rows = FONT
        .iter()
        .find(|(c, _)| *c == ch)
        .map_or(UNKNOWN, |(_, rows)| *rows);
    [
        rows[0], rows[1], rows[2], rows[3], rows[4], rows[5], rows[6], 0,
    ]
}

/// The glyph drawn for characters the font lacks.
#[cfg(test)]
pub(super) fn unknown_glyph() -> [u8; 8] {
    glyph_rows('\u{fffd}')
}

#[rustfmt::skip]
const UNKNOWN: [u8; 7] = [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0, 0b00100];

/// Lower-case letters that reach below the baseline, after the HD44780 character generator.
#[rustfmt::skip]
const DESCENDING: [(char, [u8; 8]); 5] = [
    ('g', [0, 0, 0b01111, 0b10001, 0b10001, 0b01111, 0b00001, 0b01110]),
    ('j', [0b00010, 0, 0b00110, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100]),
    ('p', [0, 0, 0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000]),
    ('q', [0, 0, 0b01111, 0b10001, 0b10001, 0b01111, 0b00001, 0b00001]),
    ('y', [0, 0, 0b10001, 0b10001, 0b10001, 0b01111, 0b00001, 0b01110]),
];

#[rustfmt::skip]
const FONT: [(char, [u8; 7]); 85] = [
    (' ', [0, 0, 0, 0, 0, 0, 0]),
    ('A', [0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001]),
    ('B', [0b11110, 0b10001, 0b10001, 0b11110, 0b10001, 0b10001, 0b11110]),
    ('C', [0b01110, 0b10001, 0b10000, 0b10000, 0b10000, 0b10001, 0b01110]),
    ('D', [0b11110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b11110]),
    ('E', [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b11111]),
    ('F', [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000]),
    ('G', [0b01110, 0b10001, 0b10000, 0b10111, 0b10001, 0b10001, 0b01111]),
    ('H', [0b10001, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001]),
    ('I', [0b01110, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('J', [0b00111, 0b00010, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100]),
    ('K', [0b10001, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010, 0b10001]),
    ('L', [0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111]),
    ('M', [0b10001, 0b11011, 0b10101, 0b10101, 0b10001, 0b10001, 0b10001]),
    ('N', [0b10001, 0b10001, 0b11001, 0b10101, 0b10011, 0b10001, 0b10001]),
    ('O', [0b01110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110]),
    ('P', [0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000, 0b10000]),
    ('Q', [0b01110, 0b10001, 0b10001, 0b10001, 0b10101, 0b10010, 0b01101]),
    ('R', [0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001]),
    ('S', [0b01111, 0b10000, 0b10000, 0b01110, 0b00001, 0b00001, 0b11110]),
    ('T', [0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100]),
    ('U', [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110]),
    ('V', [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100]),
    ('W', [0b10001, 0b10001, 0b10001, 0b10101, 0b10101, 0b10101, 0b01010]),
    ('X', [0b10001, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001, 0b10001]),
    ('Y', [0b10001, 0b10001, 0b01010, 0b00100, 0b00100, 0b00100, 0b00100]),
    ('Z', [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b11111]),
    // Lower case after the HD44780 character generator (g, j, p, q, y: DESCENDING).
    ('a', [0, 0, 0b01110, 0b00001, 0b01111, 0b10001, 0b01111]),
    ('b', [0b10000, 0b10000, 0b10110, 0b11001, 0b10001, 0b10001, 0b11110]),
    ('c', [0, 0, 0b01110, 0b10000, 0b10000, 0b10001, 0b01110]),
    ('d', [0b00001, 0b00001, 0b01101, 0b10011, 0b10001, 0b10001, 0b01111]),
    ('e', [0, 0, 0b01110, 0b10001, 0b11111, 0b10000, 0b01110]),
    ('f', [0b00110, 0b01001, 0b01000, 0b11100, 0b01000, 0b01000, 0b01000]),
    ('h', [0b10000, 0b10000, 0b10110, 0b11001, 0b10001, 0b10001, 0b10001]),
    ('i', [0b00100, 0, 0b01100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('k', [0b10000, 0b10000, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010]),
    ('l', [0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('m', [0, 0, 0b11010, 0b10101, 0b10101, 0b10001, 0b10001]),
    ('n', [0, 0, 0b10110, 0b11001, 0b10001, 0b10001, 0b10001]),
    ('o', [0, 0, 0b01110, 0b10001, 0b10001, 0b10001, 0b01110]),
    ('r', [0, 0, 0b10110, 0b11001, 0b10000, 0b10000, 0b10000]),
    ('s', [0, 0, 0b01110, 0b10000, 0b01110, 0b00001, 0b11110]),
    ('t', [0b01000, 0b01000, 0b11100, 0b01000, 0b01000, 0b01001, 0b00110]),
    ('u', [0, 0, 0b10001, 0b10001, 0b10001, 0b10011, 0b01101]),
    ('v', [0, 0, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100]),
    ('w', [0, 0, 0b10001, 0b10001, 0b10101, 0b10101, 0b01010]),
    ('x', [0, 0, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001]),
    ('z', [0, 0, 0b11111, 0b00010, 0b00100, 0b01000, 0b11111]),
    ('0', [0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110]),
    ('1', [0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('2', [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111]),
    ('3', [0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110]),
    ('4', [0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010]),
    ('5', [0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110]),
    ('6', [0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110]),
    ('7', [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000]),
    ('8', [0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110]),
    ('9', [0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100]),
    ('-', [0, 0, 0, 0b11111, 0, 0, 0]),
    ('+', [0, 0b00100, 0b00100, 0b11111, 0b00100, 0b00100, 0]),
    ('%', [0b11000, 0b11001, 0b00010, 0b00100, 0b01000, 0b10011, 0b00011]),
    ('.', [0, 0, 0, 0, 0, 0b01100, 0b01100]),
    (',', [0, 0, 0, 0, 0b01100, 0b00100, 0b01000]),
    (':', [0, 0b01100, 0b01100, 0, 0b01100, 0b01100, 0]),
    (';', [0, 0b01100, 0b01100, 0, 0b01100, 0b00100, 0b01000]),
    ('(', [0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010]),
    (')', [0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000]),
    ('[', [0b01110, 0b01000, 0b01000, 0b01000, 0b01000, 0b01000, 0b01110]),
    (']', [0b01110, 0b00010, 0b00010, 0b00010, 0b00010, 0b00010, 0b01110]),
    ('<', [0b00010, 0b00100, 0b01000, 0b10000, 0b01000, 0b00100, 0b00010]),
    ('>', [0b01000, 0b00100, 0b00010, 0b00001, 0b00010, 0b00100, 0b01000]),
    ('/', [0, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0]),
    ('_', [0, 0, 0, 0, 0, 0, 0b11111]),
    ('=', [0, 0, 0b11111, 0, 0b11111, 0, 0]),
    ('*', [0, 0b00100, 0b10101, 0b01110, 0b10101, 0b00100, 0]),
    ('#', [0b01010, 0b01010, 0b11111, 0b01010, 0b11111, 0b01010, 0b01010]),
    ('&', [0b01100, 0b10010, 0b10100, 0b01000, 0b10101, 0b10010, 0b01101]),
    ('!', [0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0, 0b00100]),
    ('?', [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0, 0b00100]),
    ('\'', [0b01100, 0b00100, 0b01000, 0, 0, 0, 0]),
    ('"', [0b01010, 0b01010, 0b01010, 0, 0, 0, 0]),
    ('|', [0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100]),
    ('~', [0, 0, 0b01000, 0b10101, 0b00010, 0, 0]),
    ('@', [0b01110, 0b10001, 0b00001, 0b01101, 0b10101, 0b10101, 0b01110]),
    ('^', [0b00100, 0b01010, 0b10001, 0, 0, 0, 0]),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn font_covers_printable_ascii_but_backslash_braces_and_some_signs() {
        for ch in ' '..='~' {
            if "\\{}`$".contains(ch) {
                continue;
            }
            let rows = glyph_rows(ch);
            assert!(
                ch == '?' || rows != unknown_glyph(),
                "{ch:?} is drawn as the unknown glyph"
            );
            assert!(rows.iter().all(|r| *r < 32), "{ch:?} is wider than 5");
        }
        assert_eq!(glyph_rows('\u{2212}'), glyph_rows('-'));
        assert_eq!(glyph_rows('é'), unknown_glyph());
        let descending = DESCENDING.iter().map(|(c, _)| *c);
        let mut chars: Vec<char> = FONT.iter().map(|(c, _)| *c).chain(descending).collect();
        chars.sort_unstable();
        chars.dedup();
        assert_eq!(
            chars.len(),
            FONT.len() + DESCENDING.len(),
            "a character is in the font twice"
        );
    }

    #[test]
    fn text_is_drawn_where_its_width_says() {
        let mut c = Canvas::new(100, 20);
        c.text(2, 2, "Ab", INK);
        let inked: Vec<usize> = (0..100)
            .filter(|&x| (0..20).any(|y| c.pixel(x, y) == INK))
            .collect();
        assert_eq!(*inked.first().unwrap(), 2);
        assert!(*inked.last().unwrap() < 2 + text_width("Ab"));
        assert_eq!(truncate("abcdef", 4), "ab..");
        assert_eq!(truncate("abcd", 4), "abcd");
    }

    #[test]
    fn thick_lines_and_discs_stay_inside_the_image() {
        let mut c = Canvas::new(10, 10);
        c.line(-5.0, -5.0, 20.0, 20.0, 3.0, INK);
        c.disc(9.5, 0.0, 4.0, INK);
        assert_eq!(c.pixel(5, 5), INK);
        assert_eq!(c.pixel(0, 9), WHITE);
    }
}
