//! `--extendedShapes`: which of Rhubarb's optional shapes G, H and X an animation may use.

use mouthpiece_core::{Viseme, VisemeSet};

/// The shapes a user's character has: Rhubarb's basic A–F always, plus any of G, H and X.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TargetShapes {
    g: bool,
    h: bool,
    x: bool,
}

impl TargetShapes {
    /// Parses an `--extendedShapes` value: any letters of Rhubarb's chart, in any order and
    /// case (a basic letter adds nothing, as in Rhubarb); the empty string means A–F only.
    /// Double quotes are ignored: Rhubarb for Spine passes `""` itself to mean none.
    pub fn parse(extended: &str) -> Result<TargetShapes, String> {
        let mut shapes = TargetShapes {
            g: false,
            h: false,
            x: false,
        };
        for ch in extended.chars() {
            match ch.to_ascii_uppercase() {
                'A'..='F' | '"' => {}
                'G' => shapes.g = true,
                'H' => shapes.h = true,
                'X' => shapes.x = true,
                _ => return Err(format!("{ch} is not a valid Shape value.")),
            }
        }
        Ok(shapes)
    }

    /// The shape `viseme` is drawn with. A missing extended shape becomes the basic shape
    /// Rhubarb substitutes for it (its `getBasicShape`: G → A, H → C, X → A), so a cue file
    /// never names a drawing the character lacks.
    pub fn shape(self, viseme: Viseme) -> &'static str {
        match VisemeSet::Rhubarb.shape(viseme) {
            "G" if !self.g => "A",
            "H" if !self.h => "C",
            "X" if !self.x => "A",
            shape => shape,
        }
    }

    /// The shape of silence and of the final TSV/DAT line.
    pub fn rest(self) -> &'static str {
        self.shape(Viseme::REST)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_extended_shapes_are_the_rhubarb_chart() {
        let ghx = TargetShapes::parse("GHX").unwrap();
        for viseme in Viseme::ALL {
            assert_eq!(ghx.shape(viseme), VisemeSet::Rhubarb.shape(viseme));
        }
        assert_eq!(ghx, TargetShapes::parse("xhgABC").unwrap());
        assert_eq!(
            TargetShapes::parse("\"\"").unwrap(),
            TargetShapes::parse("").unwrap()
        );
    }

    #[test]
    fn missing_shapes_fall_back_to_basic_ones() {
        let basic = TargetShapes::parse("").unwrap();
        assert_eq!(basic.shape(Viseme::F), "A");
        assert_eq!(basic.shape(Viseme::L), "C");
        assert_eq!(basic.rest(), "A");
        let only_x = TargetShapes::parse("X").unwrap();
        assert_eq!(only_x.rest(), "X");
        assert_eq!(only_x.shape(Viseme::L), "C");
        for viseme in Viseme::ALL {
            assert!(["A", "B", "C", "D", "E", "F"].contains(&basic.shape(viseme)));
        }
    }

    #[test]
    fn unknown_letters_are_refused_by_name() {
        assert_eq!(
            TargetShapes::parse("GQ").unwrap_err(),
            "Q is not a valid Shape value."
        );
    }
}
