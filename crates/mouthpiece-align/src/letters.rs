//! Letter-to-sound rules for words CMUdict lacks (names, made-up words, odd spellings).
//!
//! A small hand-made grapheme table in the spirit of the Naval Research Laboratory rules
//! (Elovitz, Johnson, McHugh & Shore, "Letter-to-sound rules for automatic translation of English
//! text to phonetics", IEEE Trans. ASSP 24(6), 1976), much reduced: the longest matching
//! grapheme at each position wins (`tion`, `igh`, `ch`, `ee` …); `c` and `g` soften before
//! `e`, `i`, `y`; a vowel before one consonant and a final `e` is long ("magic e") and that `e`
//! is silent; doubled consonants sound once; `y` is a consonant first, `IY` last and `IH`
//! between. For lip sync a near guess is enough: the mouth shapes of most phone confusions
//! agree, and the aligner's credibility check catches what is far off.

use crate::lexicon::Pronunciation;
use mouthpiece_core::phones::phone_class;

/// Graphemes of more than one letter, longest first; `^` marks word-initial ones.
const GRAPHEMES: &[(&str, &str)] = &[
    ("tion", "SH AH N"),
    ("sion", "ZH AH N"),
    ("ough", "AO"),
    ("eigh", "EY"),
    ("tch", "CH"),
    ("igh", "AY"),
    ("^kn", "N"),
    ("^wr", "R"),
    ("^gh", "G"),
    ("ch", "CH"),
    ("sh", "SH"),
    ("th", "TH"),
    ("ph", "F"),
    ("wh", "W"),
    ("ck", "K"),
    ("ng", "NG"),
    ("qu", "K W"),
    ("gh", ""),
    ("ee", "IY"),
    ("ea", "IY"),
    ("oo", "UW"),
    ("ai", "EY"),
    ("ay", "EY"),
    ("ei", "EY"),
    ("ey", "EY"),
    ("ie", "IY"),
    ("oa", "OW"),
    ("oe", "OW"),
    ("ou", "AW"),
    ("ow", "OW"),
    ("oi", "OY"),
    ("oy", "OY"),
    ("au", "AO"),
    ("aw", "AO"),
    ("ew", "UW"),
    ("ue", "UW"),
    ("ui", "UW"),
    ("ar", "AA R"),
    ("er", "ER"),
    ("ir", "ER"),
    ("ur", "ER"),
    ("or", "AO R"),
];

fn is_vowel(c: u8) -> bool {
    matches!(c, b'a' | b'e' | b'i' | b'o' | b'u')
}

/// A pronunciation guessed from the spelling; the letters other than a–z are ignored.
pub fn letter_to_sound(word: &str) -> Pronunciation {
    let w: Vec<u8> = word
        .bytes()
        .map(|b| b.to_ascii_lowercase())
        .filter(u8::is_ascii_lowercase)
        .collect();
    let mut phones: Vec<&str> = Vec::new();
    let mut i = 0;
    while i < w.len() {
        if let Some((len, sound)) = grapheme_at(&w, i) {
            phones.extend(sound.split_whitespace());
            i += len;
            continue;
        }
        let c = w[i];
        let next = w.get(i + 1).copied();
        let doubled = i > 0 && w[i - 1] == c && !is_vowel(c);
        if !doubled {
            phones.extend(letter_sound(&w, i, c, next).split_whitespace());
        }
        i += 1;
    }
    phones
        .iter()
        .filter_map(|p| phone_class(p).ok().map(|c| c as u8))
        .collect()
}

fn grapheme_at(w: &[u8], i: usize) -> Option<(usize, &'static str)> {
    GRAPHEMES.iter().find_map(|(g, sound)| {
        let (initial_only, g) = match g.strip_prefix('^') {
            Some(g) => (true, g),
            None => (false, *g),
        };
        let fits = w[i..].starts_with(g.as_bytes()) && (!initial_only || i == 0);
        fits.then_some((g.len(), *sound))
    })
}

fn letter_sound(w: &[u8], i: usize, c: u8, next: Option<u8>) -> &'static str {
    let soft = matches!(next, Some(b'e' | b'i' | b'y'));
    let last = i + 1 == w.len();
    match c {
        b'a' | b'e' | b'i' | b'o' | b'u' => vowel_sound(w, i, c),
        b'y' if i == 0 => "Y",
        b'y' if last => "IY",
        b'y' => "IH",
        b'c' if soft => "S",
        b'g' if soft && !last => "JH",
        b'x' if i == 0 => "Z",
        b'x' => "K S",
        b'b' => "B",
        b'c' | b'k' | b'q' => "K",
        b'd' => "D",
        b'f' => "F",
        b'g' => "G",
        b'h' => "HH",
        b'j' => "JH",
        b'l' => "L",
        b'm' => "M",
        b'n' => "N",
        b'p' => "P",
        b'r' => "R",
        b's' => "S",
        b't' => "T",
        b'v' => "V",
        b'w' => "W",
        b'z' => "Z",
        _ => "",
    }
}

/// Short vowels, long before one consonant and a final `e`, and a silent final `e`.
fn vowel_sound(w: &[u8], i: usize, c: u8) -> &'static str {
    let n = w.len();
    if c == b'e' && i + 1 == n && n > 2 && !is_vowel(w[i - 1]) {
        return "";
    }
    let magic_e = n > 3 && i + 3 == n && w[n - 1] == b'e' && !is_vowel(w[i + 1]);
    match (c, magic_e) {
        (b'a', true) => "EY",
        (b'e', true) => "IY",
        (b'i', true) => "AY",
        (b'o', true) => "OW",
        (b'u', true) => "UW",
        (b'a', false) => "AE",
        (b'e', false) => "EH",
        (b'i', false) => "IH",
        (b'o', false) => "AA",
        _ => "AH",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mouthpiece_core::phones::PHONE_CLASSES;

    fn sounds(word: &str) -> String {
        let p = letter_to_sound(word);
        let names: Vec<_> = p.iter().map(|&c| PHONE_CLASSES[c as usize]).collect();
        names.join(" ")
    }

    #[test]
    fn spellings_to_sounds() {
        for (word, expected) in [
            ("blick", "B L IH K"),
            ("zorbane", "Z AO R B EY N"),
            ("knate", "N EY T"),
            ("cinder", "S IH N D ER"),
            ("gemlet", "JH EH M L EH T"),
            ("glorp", "G L AO R P"),
            ("shmoo", "SH M UW"),
            ("nation", "N AE SH AH N"),
            ("yindy", "Y IH N D IY"),
            ("pressa", "P R EH S AE"),
            ("xander", "Z AE N D ER"),
            ("fox", "F AA K S"),
        ] {
            assert_eq!(sounds(word), expected, "{word}");
        }
    }

    #[test]
    fn nothing_to_say() {
        assert!(letter_to_sound("").is_empty());
        assert!(letter_to_sound("'").is_empty());
        assert_eq!(sounds("O'Brix"), "AA B R IH K S");
    }
}
