//! Writes Praat TextGrids in the long ("ooTextFile") layout, which Praat, Montreal Forced
//! Aligner tools and [`super::read_textgrid`] all read.

use std::io::{self, Write};

use super::textgrid::{TextGrid, TierKind};

/// Writes `grid` (times with the shortest decimals that read back exactly).
pub fn write_textgrid(grid: &TextGrid, out: &mut impl Write) -> io::Result<()> {
    writeln!(out, "File type = \"ooTextFile\"")?;
    writeln!(out, "Object class = \"TextGrid\"")?;
    writeln!(out)?;
    writeln!(out, "xmin = {}", grid.xmin)?;
    writeln!(out, "xmax = {}", grid.xmax)?;
    writeln!(out, "tiers? <exists>")?;
    writeln!(out, "size = {}", grid.tiers.len())?;
    writeln!(out, "item []:")?;
    for (i, tier) in grid.tiers.iter().enumerate() {
        let (class, items, item) = match tier.kind {
            TierKind::Interval => ("IntervalTier", "intervals", "intervals"),
            TierKind::Point => ("TextTier", "points", "points"),
        };
        writeln!(out, "    item [{}]:", i + 1)?;
        writeln!(out, "        class = \"{class}\"")?;
        writeln!(out, "        name = {}", quoted(&tier.name))?;
        writeln!(out, "        xmin = {}", tier.xmin)?;
        writeln!(out, "        xmax = {}", tier.xmax)?;
        writeln!(out, "        {items}: size = {}", tier.intervals.len())?;
        for (j, interval) in tier.intervals.iter().enumerate() {
            writeln!(out, "        {item} [{}]:", j + 1)?;
            match tier.kind {
                TierKind::Interval => {
                    writeln!(out, "            xmin = {}", interval.start)?;
                    writeln!(out, "            xmax = {}", interval.end)?;
                    writeln!(out, "            text = {}", quoted(&interval.text))?;
                }
                TierKind::Point => {
                    writeln!(out, "            number = {}", interval.start)?;
                    writeln!(out, "            mark = {}", quoted(&interval.text))?;
                }
            }
        }
    }
    Ok(())
}

/// A Praat string: in quotes, a quote inside doubled.
fn quoted(text: &str) -> String {
    format!("\"{}\"", text.replace('"', "\"\""))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::labels::{read_textgrid_str, Interval, Tier};

    /// A tier over 0–1.25 s of `(start, end, text)` items.
    pub(crate) fn tier(name: &str, kind: TierKind, items: &[(f64, f64, &str)]) -> Tier {
        Tier {
            name: name.into(),
            kind,
            xmin: 0.0,
            xmax: 1.25,
            intervals: items
                .iter()
                .map(|&(start, end, text)| Interval {
                    start,
                    end,
                    text: text.into(),
                })
                .collect(),
        }
    }

    /// A grid over 0–1.25 s.
    pub(crate) fn grid(tiers: Vec<Tier>) -> TextGrid {
        TextGrid {
            xmin: 0.0,
            xmax: 1.25,
            tiers,
        }
    }

    #[test]
    fn reads_back_what_it_wrote() {
        let grid = grid(vec![
            tier(
                "words",
                TierKind::Interval,
                &[(0.0, 0.1, ""), (0.1, 0.73, "say \"hi\""), (0.73, 1.25, "")],
            ),
            tier(
                "phones",
                TierKind::Interval,
                &[(0.0, 0.1, "sil"), (0.1, 1.25, "AY")],
            ),
            tier("marks", TierKind::Point, &[(0.3, 0.3, "beat")]),
        ]);
        let mut bytes = Vec::new();
        write_textgrid(&grid, &mut bytes).unwrap();
        let text = String::from_utf8(bytes).unwrap();
        assert!(text.contains("text = \"say \"\"hi\"\"\""), "{text}");
        assert_eq!(read_textgrid_str(&text, "mem").unwrap(), grid);
    }
}
