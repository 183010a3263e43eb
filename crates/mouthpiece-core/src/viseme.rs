//! Viseme sets and the maps between them, as data.
//!
//! The model's native set is the 12 visemes of Adobe Character Animator used by the paper; every
//! other chart is a fixed many-to-one map from it (`shared/reference/visemes.md`, "Other mouth
//! charts"). Output files name shapes in the chosen [`VisemeSet`]; reading a track back,
//! [`detect_set`] tells its chart from its names and [`shapes_to_visemes`] maps them, Preston
//! Blair names ([`PRESTON_BLAIR`]) included.

use std::fmt;
use std::str::FromStr;

/// One of the 12 native visemes; the discriminant is the model's output index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
#[repr(u8)]
pub enum Viseme {
    /// The rest mouth, closed and relaxed.
    #[default]
    Neutral = 0,
    /// `Ah`: open.
    Ah = 1,
    /// `D`: teeth together, tongue behind them.
    D = 2,
    /// `Ee`: wide, teeth showing.
    Ee = 3,
    /// `F`: lower lip under the upper teeth.
    F = 4,
    /// `L`: open, tongue up.
    L = 5,
    /// `M`: lips closed (M, B, P).
    M = 6,
    /// `Oh`: round and open.
    Oh = 7,
    /// `R`: rounded, slightly open.
    R = 8,
    /// `S`: teeth together.
    S = 9,
    /// `Uh`: slightly open.
    Uh = 10,
    /// `W-Oo`: small and round.
    WOo = 11,
}

/// The six mouth classes: the common ground on which systems with different charts are compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MouthClass {
    /// The rest mouth.
    Rest,
    /// Lips closed.
    Closed,
    /// Teeth showing, together or nearly.
    Teeth,
    /// Open.
    Open,
    /// Rounded lips.
    Round,
    /// Lower lip against the upper teeth.
    LipTeeth,
}

/// Number of native visemes.
pub const NUM_VISEMES: usize = 12;

impl Viseme {
    /// All visemes in model-output order.
    pub const ALL: [Viseme; NUM_VISEMES] = [
        Viseme::Neutral,
        Viseme::Ah,
        Viseme::D,
        Viseme::Ee,
        Viseme::F,
        Viseme::L,
        Viseme::M,
        Viseme::Oh,
        Viseme::R,
        Viseme::S,
        Viseme::Uh,
        Viseme::WOo,
    ];

    /// The rest shape shown in silence.
    pub const REST: Viseme = Viseme::Neutral;

    /// The model's output index.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The viseme of output index `index`.
    pub fn from_index(index: usize) -> Option<Viseme> {
        Self::ALL.get(index).copied()
    }

    /// The Character Animator name (`Neutral`, `Ah`, …, `W-Oo`).
    pub fn name(self) -> &'static str {
        VISEME_ROWS[self.index()].name
    }

    /// The mouth class of the shape.
    pub fn mouth_class(self) -> MouthClass {
        VISEME_ROWS[self.index()].class
    }
}

impl fmt::Display for Viseme {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl MouthClass {
    /// All classes, in index order.
    pub const ALL: [MouthClass; 6] = [
        MouthClass::Rest,
        MouthClass::Closed,
        MouthClass::Teeth,
        MouthClass::Open,
        MouthClass::Round,
        MouthClass::LipTeeth,
    ];

    /// The class's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            MouthClass::Rest => "rest",
            MouthClass::Closed => "closed",
            MouthClass::Teeth => "teeth",
            MouthClass::Open => "open",
            MouthClass::Round => "round",
            MouthClass::LipTeeth => "lipteeth",
        }
    }
}

/// One row of the chart table in `visemes.md`.
struct VisemeRow {
    name: &'static str,
    rhubarb: char,
    toonboom: char,
    class: MouthClass,
}

const fn row(name: &'static str, rhubarb: char, toonboom: char, class: MouthClass) -> VisemeRow {
    VisemeRow {
        name,
        rhubarb,
        toonboom,
        class,
    }
}

const VISEME_ROWS: [VisemeRow; NUM_VISEMES] = [
    row("Neutral", 'X', 'X', MouthClass::Rest),
    row("Ah", 'D', 'D', MouthClass::Open),
    row("D", 'B', 'B', MouthClass::Teeth),
    row("Ee", 'B', 'B', MouthClass::Teeth),
    row("F", 'G', 'G', MouthClass::LipTeeth),
    row("L", 'H', 'C', MouthClass::Open),
    row("M", 'A', 'A', MouthClass::Closed),
    row("Oh", 'E', 'E', MouthClass::Round),
    row("R", 'E', 'F', MouthClass::Round),
    row("S", 'B', 'B', MouthClass::Teeth),
    row("Uh", 'C', 'C', MouthClass::Open),
    row("W-Oo", 'F', 'F', MouthClass::Round),
];

/// The mouth chart a track is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum VisemeSet {
    /// The native 12 visemes, named as in Character Animator.
    #[default]
    Ch12,
    /// Rhubarb Lip Sync / Preston Blair shapes A–H and X.
    Rhubarb,
    /// Toon Boom's shapes A–G and X.
    ToonBoom,
}

impl VisemeSet {
    /// All charts.
    pub const ALL: [VisemeSet; 3] = [VisemeSet::Ch12, VisemeSet::Rhubarb, VisemeSet::ToonBoom];

    /// The command-line / metadata identifier (`ch12`, `rhubarb`, `toonboom`).
    pub fn id(self) -> &'static str {
        match self {
            VisemeSet::Ch12 => "ch12",
            VisemeSet::Rhubarb => "rhubarb",
            VisemeSet::ToonBoom => "toonboom",
        }
    }

    /// The shape name of `viseme` in this set.
    pub fn shape(self, viseme: Viseme) -> &'static str {
        let row = &VISEME_ROWS[viseme.index()];
        match self {
            VisemeSet::Ch12 => row.name,
            VisemeSet::Rhubarb => letter(row.rhubarb),
            VisemeSet::ToonBoom => letter(row.toonboom),
        }
    }

    /// The shapes of this set, in a stable order (rest shape first for the letter sets' `X`
    /// is not implied; the order is alphabetical with `X` last, as the tools list them).
    pub fn shapes(self) -> &'static [&'static str] {
        match self {
            VisemeSet::Ch12 => &CH12_NAMES,
            VisemeSet::Rhubarb => &["A", "B", "C", "D", "E", "F", "G", "H", "X"],
            VisemeSet::ToonBoom => &["A", "B", "C", "D", "E", "F", "G", "X"],
        }
    }

    /// The mouth class of a shape of this set, or `None` if the name is not a shape of it.
    pub fn mouth_class_of(self, shape: &str) -> Option<MouthClass> {
        match self {
            VisemeSet::Ch12 => parse_ch12(shape).map(Viseme::mouth_class),
            VisemeSet::Rhubarb => rhubarb_class(shape),
            VisemeSet::ToonBoom => toonboom_class(shape),
        }
    }

    /// A representative native viseme for a shape of this set (the first 12-set viseme that maps
    /// to it), used when reading another chart's track as training labels.
    pub fn representative(self, shape: &str) -> Option<Viseme> {
        if self == VisemeSet::Ch12 {
            return parse_ch12(shape);
        }
        if self == VisemeSet::Rhubarb && shape == "H" {
            return Some(Viseme::L);
        }
        Viseme::ALL.into_iter().find(|&v| self.shape(v) == shape)
    }
}

impl fmt::Display for VisemeSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.id())
    }
}

/// Error for an unknown viseme-set identifier.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown viseme set {0:?} (expected ch12, rhubarb or toonboom)")]
pub struct UnknownVisemeSet(pub String);

impl FromStr for VisemeSet {
    type Err = UnknownVisemeSet;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|set| set.id().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownVisemeSet(s.to_string()))
    }
}

const CH12_NAMES: [&str; NUM_VISEMES] = [
    "Neutral", "Ah", "D", "Ee", "F", "L", "M", "Oh", "R", "S", "Uh", "W-Oo",
];

fn parse_ch12(name: &str) -> Option<Viseme> {
    CH12_NAMES
        .iter()
        .position(|&n| n == name)
        .and_then(Viseme::from_index)
}

fn letter(c: char) -> &'static str {
    const LETTERS: [&str; 9] = ["A", "B", "C", "D", "E", "F", "G", "H", "X"];
    LETTERS
        .into_iter()
        .find(|l| l.starts_with(c))
        .unwrap_or("X")
}

/// Rhubarb's shapes to mouth classes (`visemes.md`: X rest, A closed, B teeth, C open, D open,
/// E round, F round, G lipteeth, H open).
fn rhubarb_class(shape: &str) -> Option<MouthClass> {
    Some(match shape {
        "X" => MouthClass::Rest,
        "A" => MouthClass::Closed,
        "B" => MouthClass::Teeth,
        "C" | "D" | "H" => MouthClass::Open,
        "E" | "F" => MouthClass::Round,
        "G" => MouthClass::LipTeeth,
        _ => return None,
    })
}

/// Toon Boom's letters, read through the 12-set chart (C covers L and Uh, F covers R and W-Oo).
fn toonboom_class(shape: &str) -> Option<MouthClass> {
    Viseme::ALL
        .into_iter()
        .find(|&v| VisemeSet::ToonBoom.shape(v) == shape)
        .map(Viseme::mouth_class)
}

/// The chart a track's shape names are in: the 12-set when every name is a 12-set name, else
/// Rhubarb when every name is a Rhubarb letter, as `shared/tools/score.py` decides. Toon Boom's
/// letters are a subset of Rhubarb's, so they are read as Rhubarb's. `None` when neither fits.
pub fn detect_set<S: AsRef<str>>(shapes: &[S]) -> Option<VisemeSet> {
    [VisemeSet::Ch12, VisemeSet::Rhubarb]
        .into_iter()
        .find(|set| {
            shapes
                .iter()
                .all(|s| set.mouth_class_of(s.as_ref()).is_some())
        })
}

/// Rhubarb's letters and their Preston Blair names (Papagayo, Moho), as Rhubarb's DAT exporter
/// maps them; last, Papagayo's `WQ`, the small pucker Rhubarb draws as F (Rhubarb never writes
/// it, but DAT files exported from Papagayo do).
pub const PRESTON_BLAIR: [(&str, &str); 10] = [
    ("A", "MBP"),
    ("B", "etc"),
    ("C", "E"),
    ("D", "AI"),
    ("E", "O"),
    ("F", "U"),
    ("G", "FV"),
    ("H", "L"),
    ("X", "rest"),
    ("F", "WQ"),
];

/// The Preston Blair name Rhubarb's DAT exporter writes for a Rhubarb letter.
pub fn rhubarb_to_preston_blair(letter: &str) -> Option<&'static str> {
    PRESTON_BLAIR
        .iter()
        .find(|(l, _)| *l == letter)
        .map(|(_, pb)| *pb)
}

/// A Preston Blair mouth name as a Rhubarb letter, ignoring case.
pub fn preston_blair_to_rhubarb(name: &str) -> Option<&'static str> {
    PRESTON_BLAIR
        .iter()
        .find(|(_, pb)| pb.eq_ignore_ascii_case(name))
        .map(|(letter, _)| *letter)
}

/// Why shape names cannot be read as visemes.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShapeError {
    /// A name in none of the charts (the first such).
    #[error(
        "shape {0:?} is not a shape of the 12-viseme, Rhubarb (A-H, X) or Preston Blair charts"
    )]
    Unknown(String),
    /// Every name is known, but not all in one chart (the first name of each chart given).
    #[error("shapes {0:?} and {1:?} are from different charts; a file must use one")]
    Mixed(String, String),
}

/// Shape names to 12-set visemes through the detected chart's representatives; Preston Blair
/// names are tried when neither the 12-set nor Rhubarb fits.
pub fn shapes_to_visemes<S: AsRef<str>>(shapes: &[S]) -> Result<Vec<Viseme>, ShapeError> {
    let in_set = detect_set(shapes).and_then(|set| {
        shapes
            .iter()
            .map(|s| set.representative(s.as_ref()))
            .collect::<Option<Vec<_>>>()
    });
    if let Some(frames) = in_set {
        return Ok(frames);
    }
    let from_pb =
        |s: &str| preston_blair_to_rhubarb(s).and_then(|l| VisemeSet::Rhubarb.representative(l));
    if let Some(frames) = shapes.iter().map(|s| from_pb(s.as_ref())).collect() {
        return Ok(frames);
    }
    let names: Vec<&str> = shapes.iter().map(AsRef::as_ref).collect();
    if let Some(odd) = names
        .iter()
        .find(|s| detect_set(&[**s]).is_none() && from_pb(s).is_none())
    {
        return Err(ShapeError::Unknown(odd.to_string()));
    }
    // All known, so some name shares no chart with the first one.
    let Some(&first) = names.first() else {
        return Ok(Vec::new());
    };
    let same_chart = |a: &str, b: &str| {
        detect_set(&[a, b]).is_some() || (from_pb(a).is_some() && from_pb(b).is_some())
    };
    let other = names
        .iter()
        .find(|s| !same_chart(first, s))
        .unwrap_or(&first);
    Err(ShapeError::Mixed(first.to_string(), other.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chart table of `visemes.md`, row by row.
    #[test]
    fn chart_matches_reference_table() {
        let table = [
            ("Neutral", "X", "X", "rest"),
            ("Ah", "D", "D", "open"),
            ("D", "B", "B", "teeth"),
            ("Ee", "B", "B", "teeth"),
            ("F", "G", "G", "lipteeth"),
            ("L", "H", "C", "open"),
            ("M", "A", "A", "closed"),
            ("Oh", "E", "E", "round"),
            ("R", "E", "F", "round"),
            ("S", "B", "B", "teeth"),
            ("Uh", "C", "C", "open"),
            ("W-Oo", "F", "F", "round"),
        ];
        for (v, (name, rh, tb, class)) in Viseme::ALL.into_iter().zip(table) {
            assert_eq!(VisemeSet::Ch12.shape(v), name);
            assert_eq!(VisemeSet::Rhubarb.shape(v), rh);
            assert_eq!(VisemeSet::ToonBoom.shape(v), tb);
            assert_eq!(v.mouth_class().name(), class);
        }
    }

    #[test]
    fn rhubarb_letters_map_to_reference_classes() {
        let expected = [
            ("X", "rest"),
            ("A", "closed"),
            ("B", "teeth"),
            ("C", "open"),
            ("D", "open"),
            ("E", "round"),
            ("F", "round"),
            ("G", "lipteeth"),
            ("H", "open"),
        ];
        for (shape, class) in expected {
            let got = VisemeSet::Rhubarb.mouth_class_of(shape).unwrap();
            assert_eq!(got.name(), class, "shape {shape}");
        }
        assert_eq!(VisemeSet::Rhubarb.mouth_class_of("Q"), None);
    }

    #[test]
    fn every_shape_has_a_representative_that_maps_back() {
        for set in VisemeSet::ALL {
            for &shape in set.shapes() {
                let v = set.representative(shape).unwrap();
                assert_eq!(set.shape(v), shape, "{set} {shape}");
            }
        }
    }

    #[test]
    fn set_ids_parse_case_insensitively() {
        assert_eq!("Rhubarb".parse::<VisemeSet>().unwrap(), VisemeSet::Rhubarb);
        assert!("papagayo".parse::<VisemeSet>().is_err());
    }

    #[test]
    fn set_detection_follows_score_py() {
        assert_eq!(detect_set(&["Neutral", "D", "F"]), Some(VisemeSet::Ch12));
        // D and F are names in both charts: a track of only those reads as the 12-set.
        assert_eq!(detect_set(&["D", "F"]), Some(VisemeSet::Ch12));
        assert_eq!(detect_set(&["X", "D", "H"]), Some(VisemeSet::Rhubarb));
        assert_eq!(detect_set(&["X", "Ah"]), None);
    }

    #[test]
    fn preston_blair_names_map_through_rhubarb() {
        let v = shapes_to_visemes(&["rest", "MBP", "AI", "WQ", "etc"]).unwrap();
        assert_eq!(
            v,
            [
                Viseme::Neutral,
                Viseme::M,
                Viseme::Ah,
                Viseme::WOo,
                Viseme::D
            ]
        );
        let unknown = ShapeError::Unknown("Q".into());
        assert_eq!(shapes_to_visemes(&["X", "Q"]).unwrap_err(), unknown);
        let mixed = ShapeError::Mixed("Neutral".into(), "X".into());
        assert_eq!(shapes_to_visemes(&["Neutral", "X"]).unwrap_err(), mixed);
        let mixed = ShapeError::Mixed("rest".into(), "Ah".into());
        assert_eq!(
            shapes_to_visemes(&["rest", "MBP", "Ah"]).unwrap_err(),
            mixed
        );
    }
}
