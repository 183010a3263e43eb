//! Corpus discovery: labelled audio files under folders, shared by the trainer and the evaluator.
//!
//! A corpus is any folder tree holding audio files (`.flac`, `.wav`, `.mp3`, `.ogg`) with a label
//! file of the same stem beside them. Labels, in order of preference when several are present:
//!
//! | extension | [`LabelKind`] | reference track |
//! |---|---|---|
//! | `.TextGrid` | `TextGrid` | its `phones` tier through the rule animator |
//! | `.tsv`, `.json`, `.xml` | `Rhubarb` | Rhubarb Lip Sync cue file, sampled at frame centres |
//! | `.dat` | `Moho` | Moho switch file (24 fps), sampled at frame centres |
//! | `.pgo` | `Papagayo` | Papagayo project (first voice), sampled at frame centres |
//!
//! Scanned as unlabelled ([`CorpusOptions::unlabelled`]), every audio file is an item of
//! [`LabelKind::Unlabelled`], whatever lies beside it.
//!
//! Each item's speaker, gender and sentence id come from a manifest when one is given, else from
//! the layout: the parent folder is the speaker, the file stem the sentence, and the gender is
//! looked up in the nearest `speakers.tsv` at or above the corpus root.
//!
//! ## Manifest (`--manifest FILE`)
//!
//! A UTF-8 TSV file with a header line naming its columns, in any order:
//!
//! ```text
//! path              speaker  gender  sentence
//! TF2/200001.flac   TF2      F       200001
//! ```
//!
//! `path` (required) is an audio file, relative to the manifest's folder or absolute; `speaker`,
//! `gender` (`F`/`M`, `female`/`male`: its first letter is kept) and `sentence` are optional, and
//! an empty cell falls back to the layout. Blank lines and lines starting with `#` are ignored.
//! Rows naming files that are not in the scanned folders are ignored, so one manifest can
//! describe a whole corpus while only its `eval/` half is scanned.
//!
//! ## `speakers.tsv`
//!
//! `speaker<TAB>gender` per line, with an optional `speaker<TAB>gender` header (VCC2016's layout).

#![warn(missing_docs)]

mod discovery;
mod manifest;
mod reference;

use std::ffi::OsString;
use std::path::{Path, PathBuf};

pub use discovery::{scan_corpora, scan_corpus};
pub use reference::{read_phones, reference_track, ReferenceError};

/// Audio file extensions a corpus is scanned for (lower case; matching ignores case).
pub const AUDIO_EXTENSIONS: [&str; 4] = ["flac", "wav", "mp3", "ogg"];

/// The name of the phone tier in TextGrids (Montreal Forced Aligner's and VCC2016's).
pub const PHONES_TIER: &str = "phones";

/// What kind of label file an item has.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LabelKind {
    /// Praat TextGrid with a `phones` tier (forced-aligned ARPAbet phones).
    TextGrid,
    /// Rhubarb Lip Sync output: TSV, JSON or XML.
    Rhubarb,
    /// Moho switch data (`.dat`).
    Moho,
    /// Papagayo / Papagayo-NG project (`.pgo`).
    Papagayo,
    /// No label file: audio scanned with [`CorpusOptions::unlabelled`], whose training targets
    /// come from teacher models (`mouthpiece train --unlabelled`). It has no reference track.
    Unlabelled,
}

impl LabelKind {
    /// Label extensions in order of preference, with the kind each stands for.
    const BY_EXTENSION: [(&'static str, LabelKind); 6] = [
        ("textgrid", LabelKind::TextGrid),
        ("tsv", LabelKind::Rhubarb),
        ("json", LabelKind::Rhubarb),
        ("xml", LabelKind::Rhubarb),
        ("dat", LabelKind::Moho),
        ("pgo", LabelKind::Papagayo),
    ];

    /// A short identifier (`textgrid`, `rhubarb`, `moho`, `papagayo`, `unlabelled`).
    pub fn id(self) -> &'static str {
        match self {
            LabelKind::TextGrid => "textgrid",
            LabelKind::Rhubarb => "rhubarb",
            LabelKind::Moho => "moho",
            LabelKind::Papagayo => "papagayo",
            LabelKind::Unlabelled => "unlabelled",
        }
    }
}

/// One labelled audio file.
#[derive(Clone, Debug, PartialEq)]
pub struct CorpusItem {
    /// The audio file.
    pub audio: PathBuf,
    /// Its label file (same folder, same stem); empty for [`LabelKind::Unlabelled`].
    pub labels: PathBuf,
    /// What the label file is.
    pub label_kind: LabelKind,
    /// Path relative to the corpus root without extension (`TF2/200012`): the key that matches
    /// an item with other systems' outputs and the same sentence across speakers.
    pub rel: PathBuf,
    /// Speaker id (manifest, else the parent folder's name).
    pub speaker: String,
    /// `F` or `M` (upper case) when known.
    pub gender: Option<char>,
    /// Sentence id: the same id is the same text for every speaker.
    pub sentence: String,
}

impl CorpusItem {
    /// `dir/<rel>.<ext>`: where another system's output for this item lives. The extension is
    /// appended (not substituted) so stems containing dots survive.
    pub fn path_in(&self, dir: &Path, ext: &str) -> PathBuf {
        let mut name = OsString::from(dir.join(&self.rel));
        name.push(".");
        name.push(ext);
        PathBuf::from(name)
    }
}

/// A file that was found but not taken, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SkippedFile {
    /// The file left out.
    pub path: PathBuf,
    /// Why, as a phrase or a full error message naming the file.
    pub reason: String,
}

/// The labelled audio files of one or more folders.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Corpus {
    /// The folders (or files) scanned.
    pub roots: Vec<PathBuf>,
    /// Items sorted by root, then relative path.
    pub items: Vec<CorpusItem>,
    /// Audio files without labels, duplicates of another audio file with the same stem, and
    /// unreadable subfolders.
    pub skipped: Vec<SkippedFile>,
    /// Labelled items left out by the speaker filters.
    pub filtered_out: usize,
}

impl Corpus {
    /// The speakers of the items, sorted, each once.
    pub fn speakers(&self) -> Vec<&str> {
        let set: std::collections::BTreeSet<&str> =
            self.items.iter().map(|i| i.speaker.as_str()).collect();
        set.into_iter().collect()
    }
}

/// How a corpus is scanned.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CorpusOptions {
    /// Keep only these speakers (empty: all).
    pub speakers: Vec<String>,
    /// Leave out these speakers.
    pub exclude_speakers: Vec<String>,
    /// Speaker, gender and sentence per audio file (format in the module documentation).
    pub manifest: Option<PathBuf>,
    /// Take every audio file as an item of [`LabelKind::Unlabelled`], label files or not.
    pub unlabelled: bool,
}

/// Why a corpus could not be scanned.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CorpusError {
    /// A root folder does not exist.
    #[error("{}: corpus folder not found", path.display())]
    NotFound {
        /// The missing root.
        path: PathBuf,
    },
    /// A folder or file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Unreadable {
        /// The folder or file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// No labelled audio was found (or the filters removed it all).
    #[error("{roots}: no labelled audio files{detail}")]
    Empty {
        /// The roots, comma-separated.
        roots: String,
        /// What was found instead (starts with a space, or is empty).
        detail: String,
    },
    /// A manifest or `speakers.tsv` line is malformed.
    #[error("{}:{line}: {msg}", path.display())]
    Table {
        /// The table file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        msg: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_in_appends_the_extension() {
        let item = CorpusItem {
            audio: "a/b.c.wav".into(),
            labels: "a/b.c.TextGrid".into(),
            label_kind: LabelKind::TextGrid,
            rel: "S/b.c".into(),
            speaker: "S".into(),
            gender: None,
            sentence: "b.c".into(),
        };
        assert_eq!(
            item.path_in(Path::new("out"), "tsv"),
            Path::new("out/S/b.c.tsv")
        );
    }
}
