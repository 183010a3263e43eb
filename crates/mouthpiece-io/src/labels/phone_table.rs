//! Aligned phones for animators who key phonemes (Papagayo, Moho style) and for debugging: a
//! tab-separated table or a Praat TextGrid with `words` and `phones` tiers.

use std::io::{self, Write};
use std::path::Path;

use super::textgrid::TextGrid;
use super::textgrid_write::write_textgrid;

/// A file format for aligned phones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhoneFormat {
    /// `start end phone word` rows, tab-separated, with a header.
    Tsv,
    /// A Praat TextGrid.
    TextGrid,
}

impl PhoneFormat {
    /// The format a file name's extension means (`.tsv`, `.txt`; `.TextGrid`), case ignored.
    pub fn from_path(path: &Path) -> Option<PhoneFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "tsv" | "txt" => Some(PhoneFormat::Tsv),
            "textgrid" => Some(PhoneFormat::TextGrid),
            _ => None,
        }
    }

    /// The extension files of this format get.
    pub fn extension(self) -> &'static str {
        match self {
            PhoneFormat::Tsv => "tsv",
            PhoneFormat::TextGrid => "TextGrid",
        }
    }
}

/// Writes the `phones` tier of `grid` (each phone with the `words` interval it lies in) in
/// `format`; a TextGrid is written whole.
pub fn write_phone_table(
    grid: &TextGrid,
    format: PhoneFormat,
    out: &mut impl Write,
) -> io::Result<()> {
    if format == PhoneFormat::TextGrid {
        return write_textgrid(grid, out);
    }
    writeln!(out, "start\tend\tphone\tword")?;
    let words = grid.tier("words").map_or(&[][..], |t| &t.intervals[..]);
    let mut w = 0;
    for phone in grid.tier("phones").map_or(&[][..], |t| &t.intervals[..]) {
        // Both tiers are in time order: one pass.
        while w < words.len() && words[w].end <= phone.start {
            w += 1;
        }
        let word = words
            .get(w)
            .filter(|word| word.start <= phone.start)
            .map_or("", |word| word.text.as_str());
        writeln!(
            out,
            "{:.3}\t{:.3}\t{}\t{}",
            phone.start, phone.end, phone.text, word
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::labels::TierKind;

    #[test]
    fn phones_with_their_words() {
        let tier = |name: &str, items: &[(f64, f64, &str)]| {
            crate::labels::textgrid_write::tests::tier(name, TierKind::Interval, items)
        };
        let grid = crate::labels::textgrid_write::tests::grid(vec![
            tier(
                "words",
                &[(0.0, 0.1, ""), (0.1, 0.4, "hi"), (0.4, 1.25, "")],
            ),
            tier(
                "phones",
                &[
                    (0.0, 0.1, "sil"),
                    (0.1, 0.2, "HH"),
                    (0.2, 0.4, "AY"),
                    (0.4, 1.25, "sil"),
                ],
            ),
        ]);
        let mut bytes = Vec::new();
        write_phone_table(&grid, PhoneFormat::Tsv, &mut bytes).unwrap();
        assert_eq!(
            String::from_utf8(bytes).unwrap(),
            "start\tend\tphone\tword\n0.000\t0.100\tsil\t\n0.100\t0.200\tHH\thi\n\
             0.200\t0.400\tAY\thi\n0.400\t1.250\tsil\t\n"
        );
        assert_eq!(
            PhoneFormat::from_path(Path::new("a.TEXTGRID")),
            Some(PhoneFormat::TextGrid)
        );
        assert_eq!(
            PhoneFormat::from_path(Path::new("a.tsv")),
            Some(PhoneFormat::Tsv)
        );
        assert_eq!(PhoneFormat::from_path(Path::new("a.json")), None);
    }
}
