//! What transcript mode tells its user: every word it guessed or skipped and every stretch of
//! audio where it did not trust the script. The library returns these; the CLI prints them.

use std::fmt;

/// One thing the user should know about a script or its alignment.
#[derive(Debug, Clone, PartialEq)]
pub enum Note {
    /// Text in brackets, parentheses or braces was taken for a stage direction and not aligned.
    StageDirection {
        /// The text, brackets included (long ones shortened).
        text: String,
    },
    /// A bracket that never closes: the rest of its line was dropped as a stage direction.
    UnclosedBracket {
        /// The dropped text.
        text: String,
    },
    /// A word CMUdict lacks, pronounced by the letter-to-sound rules.
    UnknownWord {
        /// The word as written in the script.
        word: String,
        /// The guessed phones.
        phones: String,
    },
    /// A word with no letters the rules can read (another script, symbols): not aligned.
    Unpronounceable {
        /// The word as written in the script.
        word: String,
    },
    /// The script has no words to align: the whole file is animated from the audio alone.
    EmptyScript,
    /// The script has more phones than the audio has room for: the whole file is animated
    /// from the audio alone.
    ScriptTooLong {
        /// Phones in the script.
        phones: usize,
        /// Seconds of audio.
        seconds: f64,
    },
    /// Too little of the audio matched the script for any of it to be trusted (another file's
    /// script, another language): the whole file is animated from the audio alone.
    ScriptMismatch {
        /// The share of the speech that matched, 0–1.
        credible: f64,
    },
    /// A stretch where the alignment was not credible (words not said, words or ad-libs not in
    /// the script): animated from the audio alone.
    Fallback {
        /// Start, in seconds.
        start: f64,
        /// End, in seconds.
        end: f64,
        /// The script words the aligner had put there (may be empty: a pause in the script).
        words: String,
    },
}

impl Note {
    /// Whether the note is about the script's text (else about the audio it was aligned to).
    pub fn concerns_script(&self) -> bool {
        matches!(
            self,
            Note::StageDirection { .. }
                | Note::UnclosedBracket { .. }
                | Note::UnknownWord { .. }
                | Note::Unpronounceable { .. }
                | Note::EmptyScript
        )
    }
}

impl fmt::Display for Note {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Note::StageDirection { text } => {
                write!(f, "{text} is taken for a stage direction and not aligned")
            }
            Note::UnclosedBracket { text } => write!(
                f,
                "{text:?} opens a bracket that does not close on its line; dropped as a stage \
                 direction"
            ),
            Note::UnknownWord { word, phones } => write!(
                f,
                "{word:?} is not in the pronunciation dictionary; guessed from its spelling as \
                 {phones}"
            ),
            Note::Unpronounceable { word } => write!(
                f,
                "{word:?} has no letters the English rules can read; left out of the alignment"
            ),
            Note::EmptyScript => write!(
                f,
                "the script has no words to align; the whole file is lip-synced from the audio \
                 alone"
            ),
            Note::ScriptTooLong { phones, seconds } => write!(
                f,
                "the script's {phones} phones do not fit in {seconds:.2} s of audio; the whole \
                 file is lip-synced from the audio alone"
            ),
            Note::ScriptMismatch { credible } => write!(
                f,
                "the script does not match this audio (only {:.0}% of the speech fits it); the \
                 whole file is lip-synced from the audio alone",
                credible * 100.0
            ),
            Note::Fallback { start, end, words } => {
                write!(
                    f,
                    "{start:.2}–{end:.2} s does not fit the script; lip-synced from the audio \
                     alone there"
                )?;
                match words.is_empty() {
                    true => write!(f, " (the script has a pause there)"),
                    false => write!(f, " (script: {words:?})"),
                }
            }
        }
    }
}
