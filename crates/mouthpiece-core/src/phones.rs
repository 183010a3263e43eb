//! CMU ARPAbet phones to visemes (`shared/reference/visemes.md`, "Phone → viseme").

use crate::viseme::Viseme;

/// A phone label that is neither in the table nor a silence mark.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown phone {0:?}")]
pub struct UnknownPhone(pub String);

/// A phone label reduced to its table form: stress digits dropped, upper case; silence marks
/// (empty, `sil`, `sp`, `spn`, `<sil>`) become `None`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phone {
    Silence,
    Hh,
    Vowel(Viseme),
    Consonant(Viseme),
}

const VOWELS: &[(&str, Viseme)] = &[
    ("AA", Viseme::Ah),
    ("AE", Viseme::Ah),
    ("AW", Viseme::Ah),
    ("AY", Viseme::Ah),
    ("EH", Viseme::Ah),
    ("AH", Viseme::Uh),
    ("AO", Viseme::Oh),
    ("OW", Viseme::Oh),
    ("OY", Viseme::Oh),
    ("EY", Viseme::Ee),
    ("IH", Viseme::Ee),
    ("IY", Viseme::Ee),
    ("UH", Viseme::WOo),
    ("UW", Viseme::WOo),
    ("ER", Viseme::R),
];

const CONSONANTS: &[(&str, Viseme)] = &[
    ("Y", Viseme::Ee),
    ("W", Viseme::WOo),
    ("R", Viseme::R),
    ("L", Viseme::L),
    ("B", Viseme::M),
    ("M", Viseme::M),
    ("P", Viseme::M),
    ("F", Viseme::F),
    ("V", Viseme::F),
    ("CH", Viseme::S),
    ("JH", Viseme::S),
    ("S", Viseme::S),
    ("SH", Viseme::S),
    ("Z", Viseme::S),
    ("ZH", Viseme::S),
    ("D", Viseme::D),
    ("DH", Viseme::D),
    ("G", Viseme::D),
    ("K", Viseme::D),
    ("N", Viseme::D),
    ("NG", Viseme::D),
    ("T", Viseme::D),
    ("TH", Viseme::D),
];

/// The output classes of a phone model (the transcript aligner's acoustic model): silence
/// first, then CMUdict's 39 ARPAbet phones without stress, in CMUdict's order.
pub const PHONE_CLASSES: [&str; 40] = [
    "sil", "AA", "AE", "AH", "AO", "AW", "AY", "B", "CH", "D", "DH", "EH", "ER", "EY", "F", "G",
    "HH", "IH", "IY", "JH", "K", "L", "M", "N", "NG", "OW", "OY", "P", "R", "S", "SH", "T", "TH",
    "UH", "UW", "V", "W", "Y", "Z", "ZH",
];

/// The index in [`PHONE_CLASSES`] of a phone label: stress digits and case are ignored, silence
/// marks (empty, `sil`, `sp`, `spn`, `<sil>`) are class 0.
pub fn phone_class(label: &str) -> Result<usize, UnknownPhone> {
    let label = label.trim();
    if is_silence(label) {
        return Ok(0);
    }
    let base = label
        .trim_end_matches(|c: char| c.is_ascii_digit())
        .to_ascii_uppercase();
    PHONE_CLASSES[1..]
        .iter()
        .position(|p| *p == base)
        .map(|i| i + 1)
        .ok_or_else(|| UnknownPhone(label.to_string()))
}

fn is_silence(label: &str) -> bool {
    matches!(
        label.to_ascii_lowercase().as_str(),
        "" | "sil" | "sp" | "spn" | "<sil>"
    )
}

fn classify(label: &str) -> Result<Phone, UnknownPhone> {
    let label = label.trim();
    if is_silence(label) {
        return Ok(Phone::Silence);
    }
    let base = label
        .trim_end_matches(|c: char| c.is_ascii_digit())
        .to_ascii_uppercase();
    if base == "HH" {
        return Ok(Phone::Hh);
    }
    let find = |table: &[(&str, Viseme)]| table.iter().find(|(p, _)| *p == base).map(|e| e.1);
    if let Some(v) = find(VOWELS) {
        return Ok(Phone::Vowel(v));
    }
    find(CONSONANTS)
        .map(Phone::Consonant)
        .ok_or_else(|| UnknownPhone(label.to_string()))
}

/// The viseme of one phone label taken alone (`HH` alone maps to `Uh`).
pub fn phone_viseme(label: &str) -> Result<Viseme, UnknownPhone> {
    phone_sequence_visemes(&[label]).map(|v| v[0])
}

/// Visemes of a phone sequence. `HH` takes the viseme of the next phone when that is a vowel
/// (further `HH`s skipped), else `Uh`; this is why the mapping works on sequences.
pub fn phone_sequence_visemes<S: AsRef<str>>(labels: &[S]) -> Result<Vec<Viseme>, UnknownPhone> {
    let phones = labels
        .iter()
        .map(|l| classify(l.as_ref()))
        .collect::<Result<Vec<_>, _>>()?;
    let visemes = phones
        .iter()
        .enumerate()
        .map(|(i, phone)| match *phone {
            Phone::Silence => Viseme::Neutral,
            Phone::Vowel(v) | Phone::Consonant(v) => v,
            Phone::Hh => match phones[i + 1..].iter().find(|p| **p != Phone::Hh) {
                Some(Phone::Vowel(v)) => *v,
                _ => Viseme::Uh,
            },
        })
        .collect();
    Ok(visemes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every row of the reference table, stress digits included.
    #[test]
    fn table_matches_reference() {
        let rows = [
            ("AA AE AW AY EH", "Ah"),
            ("AH", "Uh"),
            ("AO OW OY", "Oh"),
            ("EY IH IY Y", "Ee"),
            ("UH UW W", "W-Oo"),
            ("ER R", "R"),
            ("L", "L"),
            ("B M P", "M"),
            ("F V", "F"),
            ("CH JH S SH Z ZH", "S"),
            ("D DH G K N NG T TH", "D"),
        ];
        for (phones, viseme) in rows {
            for p in phones.split_whitespace() {
                assert_eq!(phone_viseme(p).unwrap().name(), viseme, "{p}");
                assert_eq!(phone_viseme(&format!("{p}1")).unwrap().name(), viseme);
                assert_eq!(phone_viseme(&p.to_lowercase()).unwrap().name(), viseme);
            }
        }
    }

    #[test]
    fn silence_marks_are_neutral() {
        for s in ["", "sil", "sp", "spn", "<sil>", "SIL"] {
            assert_eq!(phone_viseme(s).unwrap(), Viseme::Neutral, "{s:?}");
        }
    }

    #[test]
    fn hh_takes_next_vowel_else_uh() {
        let v = phone_sequence_visemes(&["HH", "IY1", "HH", "T", "HH", "HH", "OW0", "HH"]).unwrap();
        let names: Vec<_> = v.iter().map(|v| v.name()).collect();
        assert_eq!(names, ["Ee", "Ee", "Uh", "D", "Oh", "Oh", "Oh", "Uh"]);
    }

    /// Every class has a viseme, and labels find their class whatever their stress and case.
    #[test]
    fn phone_classes_cover_the_table() {
        for (i, p) in PHONE_CLASSES.iter().enumerate() {
            assert!(phone_viseme(p).is_ok(), "{p}");
            assert_eq!(phone_class(p).unwrap(), i);
        }
        for (i, p) in PHONE_CLASSES.iter().enumerate().skip(1) {
            assert_eq!(phone_class(&format!("{}2", p.to_lowercase())).unwrap(), i);
        }
        assert_eq!(phone_class("").unwrap(), 0);
        assert_eq!(phone_class("spn").unwrap(), 0);
        assert!(phone_class("QX").is_err());
    }

    #[test]
    fn unknown_phone_is_named() {
        let err = phone_sequence_visemes(&["AA", "QX2"]).unwrap_err();
        assert_eq!(err, UnknownPhone("QX2".into()));
        assert!(err.to_string().contains("QX2"));
    }
}
