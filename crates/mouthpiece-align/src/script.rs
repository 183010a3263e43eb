//! A script as an animator has it (plain UTF-8 text: punctuation, numbers, line breaks, stage
//! directions in brackets, curly quotes) to the words to align and their pronunciations.

use unicode_normalization::char::is_combining_mark;
use unicode_normalization::UnicodeNormalization;

use crate::letters::letter_to_sound;
use crate::lexicon::{Lexicon, Pronunciation};
use crate::notes::Note;
use crate::numbers::number_words;
use mouthpiece_core::phones::PHONE_CLASSES;

/// Parallel paths the aligner tries per word: CMUdict's commonest pronunciations.
const MAX_PRONUNCIATIONS: usize = 4;

/// Stage directions in notes are cut to this many characters.
const NOTE_TEXT_CHARS: usize = 40;

/// One word to align.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptWord {
    /// The word as spoken (a number's words are spelled out: "1984" gives "nineteen" …).
    pub text: String,
    /// Its pronunciations, the likeliest first; never empty.
    pub pronunciations: Vec<Pronunciation>,
}

/// A script read into words, with what was dropped or guessed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Script {
    /// The words in order.
    pub words: Vec<ScriptWord>,
    /// Stage directions dropped, words guessed or left out.
    pub notes: Vec<Note>,
}

impl Script {
    /// Reads a script's text.
    pub fn parse(text: &str) -> Script {
        let mut script = Script::default();
        let spoken = drop_stage_directions(&normalise_punctuation(text), &mut script.notes);
        for token in tokens(&spoken) {
            script.add_token(&token);
        }
        if script.words.is_empty() {
            script.notes.push(Note::EmptyScript);
        }
        script
    }

    fn add_token(&mut self, token: &str) {
        if !token.contains(|c: char| c.is_ascii_digit()) {
            return self.add_word(token);
        }
        if let Some(words) = number_words(token) {
            for word in words {
                self.add_word(word);
            }
            return;
        }
        // Digits and letters mixed ("MP3", "4x4"): each run on its own.
        let runs = alnum_runs(token);
        if runs.len() == 1 {
            return self.add_word(token);
        }
        for run in runs {
            self.add_token(run);
        }
    }

    fn add_word(&mut self, written: &str) {
        let folded = fold_accents(written);
        if !folded.chars().any(|c| c.is_ascii_alphanumeric()) || !folded.is_ascii() {
            self.notes.push(Note::Unpronounceable {
                word: written.to_string(),
            });
            return;
        }
        let lexicon = Lexicon::cmudict();
        let (pronunciations, guessed) = match lookup(lexicon, &folded) {
            Some(p) => (p, false),
            None => (vec![guess(&folded)], true),
        };
        let pronunciations: Vec<_> = pronunciations
            .into_iter()
            .filter(|p| !p.is_empty())
            .take(MAX_PRONUNCIATIONS)
            .collect();
        if pronunciations.is_empty() {
            self.notes.push(Note::Unpronounceable {
                word: written.to_string(),
            });
            return;
        }
        if guessed {
            self.notes.push(Note::UnknownWord {
                word: written.to_string(),
                phones: spelled(&pronunciations[0]),
            });
        }
        self.words.push(ScriptWord {
            text: written.to_string(),
            pronunciations,
        });
    }
}

/// The lexicon's pronunciations of a word, its apostrophes as written, then trimmed ('em,
/// 'tis), then a possessive or plural 's on a known word.
fn lookup(lexicon: &Lexicon, word: &str) -> Option<Vec<Pronunciation>> {
    let lower = word.to_ascii_lowercase();
    let trimmed = lower.trim_matches('\'');
    let found = lexicon.get(&lower).or_else(|| lexicon.get(trimmed));
    found.or_else(|| {
        let base = trimmed.strip_suffix("'s")?;
        let z = PHONE_CLASSES.iter().position(|p| *p == "Z")? as u8;
        let mut prons = lexicon.get(base)?;
        prons.iter_mut().for_each(|p| p.push(z));
        Some(prons)
    })
}

/// Letter names for short capitalised acronyms ("NASA" is in CMUdict; "QXT" is spelled out),
/// the letter-to-sound rules for everything else.
fn guess(word: &str) -> Pronunciation {
    let acronym = (2..=5).contains(&word.len()) && word.bytes().all(|b| b.is_ascii_uppercase());
    if !acronym {
        return letter_to_sound(word);
    }
    const NAMES: [&str; 26] = [
        "EY",
        "B IY",
        "S IY",
        "D IY",
        "IY",
        "EH F",
        "JH IY",
        "EY CH",
        "AY",
        "JH EY",
        "K EY",
        "EH L",
        "EH M",
        "EH N",
        "OW",
        "P IY",
        "K Y UW",
        "AA R",
        "EH S",
        "T IY",
        "Y UW",
        "V IY",
        "D AH B AH L Y UW",
        "EH K S",
        "W AY",
        "Z IY",
    ];
    word.bytes()
        .flat_map(|b| NAMES[(b - b'A') as usize].split_whitespace())
        .filter_map(|p| PHONE_CLASSES.iter().position(|c| *c == p).map(|c| c as u8))
        .collect()
}

fn spelled(p: &Pronunciation) -> String {
    let names: Vec<_> = p.iter().map(|&c| PHONE_CLASSES[c as usize]).collect();
    names.join(" ")
}

/// Curly quotes and apostrophes to straight ones, dashes to spaces, `&` to "and".
fn normalise_punctuation(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\u{2018}' | '\u{2019}' | '\u{02BC}' | '\u{2032}' | '`' => out.push('\''),
            '\u{201C}' | '\u{201D}' | '\u{201E}' | '\u{00AB}' | '\u{00BB}' => out.push('"'),
            '\u{2010}'..='\u{2015}' | '\u{2212}' => out.push(' '),
            '&' => out.push_str(" and "),
            '%' => out.push_str(" percent "),
            _ => out.push(c),
        }
    }
    out
}

/// The text outside brackets, parentheses and braces, with a note for each stretch dropped.
/// One pass with a depth counter (no recursion, however deep the nesting); a bracket left open
/// at the end of its line drops the rest of that line only.
fn drop_stage_directions(text: &str, notes: &mut Vec<Note>) -> String {
    let mut spoken = String::with_capacity(text.len());
    let mut direction = String::new();
    let mut depth = 0usize;
    for c in text.chars() {
        let opens = matches!(c, '[' | '(' | '{');
        let closes = matches!(c, ']' | ')' | '}');
        if depth == 0 && !opens {
            // A stray closing bracket is punctuation.
            spoken.push(if closes { ' ' } else { c });
            continue;
        }
        if c == '\n' {
            notes.push(Note::UnclosedBracket {
                text: shortened(direction.trim()),
            });
            direction.clear();
            depth = 0;
            spoken.push(c);
            continue;
        }
        direction.push(c);
        depth = if opens {
            depth + 1
        } else {
            depth - usize::from(closes)
        };
        if depth == 0 {
            notes.push(Note::StageDirection {
                text: shortened(direction.trim()),
            });
            direction.clear();
            spoken.push(' ');
        }
    }
    if depth > 0 {
        notes.push(Note::UnclosedBracket {
            text: shortened(direction.trim()),
        });
    }
    spoken
}

fn shortened(text: &str) -> String {
    match text.char_indices().nth(NOTE_TEXT_CHARS) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

/// Words: letters, digits and apostrophes; `.` and `,` inside numbers. Everything else
/// (hyphens included: "well-known" is two words) separates them.
fn tokens(text: &str) -> Vec<String> {
    let chars: Vec<char> = text.chars().collect();
    let mut tokens = Vec::new();
    let mut current = String::new();
    for (i, &c) in chars.iter().enumerate() {
        let between_digits = |i: usize| {
            i > 0
                && chars[i - 1].is_ascii_digit()
                && chars.get(i + 1).is_some_and(|n| n.is_ascii_digit())
        };
        let keep = c.is_alphanumeric()
            || is_combining_mark(c)
            || c == '\''
            || (matches!(c, '.' | ',') && between_digits(i));
        if keep {
            current.push(c);
        } else if !current.is_empty() {
            tokens.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        tokens.push(current);
    }
    // Apostrophes at the ends are single quotes, unless the lexicon knows the word so ('em).
    let lexicon = Lexicon::cmudict();
    tokens
        .into_iter()
        .map(|t| {
            let t = t.trim_end_matches('\'');
            match lexicon.contains(&t.to_lowercase()) {
                true => t.to_string(),
                false => t.trim_start_matches('\'').to_string(),
            }
        })
        .filter(|t| !t.is_empty())
        .collect()
}

/// "MP3" → "MP", "3".
fn alnum_runs(token: &str) -> Vec<&str> {
    let mut runs = Vec::new();
    let mut start = 0;
    let bytes = token.as_bytes();
    for i in 1..=bytes.len() {
        let boundary = i == bytes.len()
            || bytes[i].is_ascii_digit() != bytes[i - 1].is_ascii_digit()
                && token.is_char_boundary(i);
        if boundary {
            runs.push(&token[start..i]);
            start = i;
        }
    }
    runs.retain(|r| r.chars().any(|c| c.is_alphanumeric()));
    runs
}

/// café → cafe, naïve → naive; letters of other scripts stay as they are.
fn fold_accents(word: &str) -> String {
    word.nfd().filter(|c| !is_combining_mark(*c)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(text: &str) -> Vec<String> {
        Script::parse(text)
            .words
            .into_iter()
            .map(|w| w.text)
            .collect()
    }

    #[test]
    fn punctuation_quotes_and_line_breaks() {
        assert_eq!(
            words("\u{201C}After such a fall,\nI\u{2019}ll think\u{2014}nothing!\u{201D}"),
            ["After", "such", "a", "fall", "I'll", "think", "nothing"]
        );
    }

    #[test]
    fn hyphens_split_words() {
        assert_eq!(
            words("well-known twenty-one"),
            ["well", "known", "twenty", "one"]
        );
    }

    #[test]
    fn apostrophes() {
        let script = Script::parse("Don't 'em Holmes's 'quoted'");
        let texts: Vec<_> = script.words.iter().map(|w| w.text.as_str()).collect();
        assert_eq!(texts, ["Don't", "'em", "Holmes's", "quoted"]);
        assert!(script.notes.is_empty(), "{:?}", script.notes);
        assert_eq!(spelled(&script.words[0].pronunciations[0]), "D OW N T");
    }

    #[test]
    fn numbers_are_spoken() {
        assert_eq!(
            words("In 1984, 3.5% of 2,000 came 2nd."),
            [
                "In", "nineteen", "eighty", "four", "three", "point", "five", "percent", "of",
                "two", "thousand", "came", "second"
            ]
        );
        assert_eq!(words("MP3"), ["MP", "three"]);
    }

    #[test]
    fn stage_directions_are_dropped_with_a_note() {
        let script = Script::parse("Hello [laughs] there (aside) {beat} you [[nested] still]");
        let texts: Vec<_> = script.words.iter().map(|w| w.text.as_str()).collect();
        assert_eq!(texts, ["Hello", "there", "you"]);
        let dropped: Vec<_> = script.notes.iter().map(|n| n.to_string()).collect();
        assert_eq!(dropped.len(), 4);
        assert!(dropped[0].contains("[laughs]"), "{dropped:?}");
        assert!(dropped[3].contains("[[nested] still]"), "{dropped:?}");
    }

    #[test]
    fn unclosed_bracket_drops_its_line_only() {
        let script = Script::parse("one [sighs\ntwo");
        let texts: Vec<_> = script.words.iter().map(|w| w.text.as_str()).collect();
        assert_eq!(texts, ["one", "two"]);
        assert!(matches!(&script.notes[0], Note::UnclosedBracket { text } if text == "[sighs"));
    }

    #[test]
    fn unknown_words_are_guessed_and_named() {
        let script = Script::parse("Zorbane met QXT");
        assert_eq!(script.words.len(), 3);
        let notes: Vec<_> = script.notes.iter().map(|n| n.to_string()).collect();
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(notes[0].contains("\"Zorbane\"") && notes[0].contains("Z AO R B EY N"));
        assert!(notes[1].contains("\"QXT\"") && notes[1].contains("K Y UW EH K S T IY"));
    }

    #[test]
    fn accents_fold_other_scripts_are_named() {
        let script = Script::parse("café Привет 日本");
        assert_eq!(script.words.len(), 1);
        assert_eq!(script.words[0].text, "café");
        let left_out: Vec<_> = script.notes.iter().map(|n| n.to_string()).collect();
        assert_eq!(left_out.len(), 2, "{left_out:?}");
        assert!(left_out[0].contains("Привет") && left_out[1].contains("日本"));
    }

    #[test]
    fn empty_and_direction_only_scripts() {
        assert_eq!(Script::parse("").notes, [Note::EmptyScript]);
        assert_eq!(Script::parse(" \n\t ").notes, [Note::EmptyScript]);
        let notes = Script::parse("[silence]").notes;
        assert_eq!(notes.last(), Some(&Note::EmptyScript));
    }

    #[test]
    fn alternatives_are_kept() {
        let script = Script::parse("read");
        assert_eq!(script.words[0].pronunciations.len(), 2);
    }
}
