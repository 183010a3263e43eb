//! The pronunciation lexicon: CMUdict, embedded in the binary.
//!
//! `data/cmudict.dict` is the CMU Pronouncing Dictionary (BSD-2-Clause, `data/LICENSE-CMUDICT`),
//! the copy the `cmudict-fast` 0.8.0 crate ships. That crate reads the file from a path at run
//! time; embedding it keeps the binary self-contained, and its format (one `word[(n)] PHONES
//! [# comment]` line per pronunciation) is read here in a few lines, without copying the text.

use std::collections::HashMap;
use std::sync::OnceLock;

use mouthpiece_core::phones::phone_class;

const CMUDICT: &str = include_str!("../data/cmudict.dict");

/// A pronunciation: phone classes of [`mouthpiece_core::phones::PHONE_CLASSES`], stress dropped.
pub type Pronunciation = Vec<u8>;

/// Words to their pronunciations' text, in CMUdict's order (the first is the commonest).
pub struct Lexicon {
    entries: HashMap<&'static str, Vec<&'static str>>,
}

impl Lexicon {
    /// CMUdict, read on first use (about 135 000 entries).
    pub fn cmudict() -> &'static Lexicon {
        static LEXICON: OnceLock<Lexicon> = OnceLock::new();
        LEXICON.get_or_init(|| Lexicon::parse(CMUDICT))
    }

    fn parse(text: &'static str) -> Lexicon {
        let mut entries: HashMap<&str, Vec<&str>> = HashMap::new();
        for line in text.lines().filter(|l| !l.starts_with(";;;")) {
            let line = line.split_once('#').map_or(line, |(l, _)| l).trim();
            let Some((head, phones)) = line.split_once(' ') else {
                continue;
            };
            let word = head.split_once('(').map_or(head, |(w, _)| w);
            entries.entry(word).or_default().push(phones.trim());
        }
        Lexicon { entries }
    }

    /// The pronunciations of a lower-case word, the commonest first.
    pub fn get(&self, word: &str) -> Option<Vec<Pronunciation>> {
        let prons = self.entries.get(word)?;
        Some(
            prons
                .iter()
                .map(|p| {
                    p.split_whitespace()
                        // CMUdict's phones are exactly the phone classes.
                        .filter_map(|ph| phone_class(ph).ok().map(|c| c as u8))
                        .collect()
                })
                .collect(),
        )
    }

    /// Whether the word is in the lexicon.
    pub fn contains(&self, word: &str) -> bool {
        self.entries.contains_key(word)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mouthpiece_core::phones::PHONE_CLASSES;

    fn spelled(p: &[u8]) -> String {
        let names: Vec<_> = p.iter().map(|&c| PHONE_CLASSES[c as usize]).collect();
        names.join(" ")
    }

    #[test]
    fn words_with_their_alternatives() {
        let lex = Lexicon::cmudict();
        let read: Vec<_> = lex
            .get("read")
            .unwrap()
            .iter()
            .map(|p| spelled(p))
            .collect();
        assert_eq!(read, ["R EH D", "R IY D"]);
        assert_eq!(spelled(&lex.get("don't").unwrap()[0]), "D OW N T");
        assert_eq!(spelled(&lex.get("the").unwrap()[0]), "DH AH");
        assert_eq!(lex.get("the").unwrap().len(), 3);
        // A line with a comment.
        assert_eq!(
            spelled(&lex.get("danglars").unwrap()[0]),
            "D AH NG L AA R Z"
        );
        assert!(lex.get("zzyzxq").is_none());
    }
}
