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

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

use mouthpiece_core::animator::{animate, AnimatorStyle, PhoneInterval, VisemeTrack};
use mouthpiece_core::{Viseme, VisemeSet};

use crate::cues::{read_cues_file, sample_at_frames, CueError, CueTrack};
use crate::labels::{read_pgo, read_textgrid, LabelError, TierKind};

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

    /// A short identifier (`textgrid`, `rhubarb`, `moho`, `papagayo`).
    pub fn id(self) -> &'static str {
        match self {
            LabelKind::TextGrid => "textgrid",
            LabelKind::Rhubarb => "rhubarb",
            LabelKind::Moho => "moho",
            LabelKind::Papagayo => "papagayo",
        }
    }
}

/// One labelled audio file.
#[derive(Clone, Debug, PartialEq)]
pub struct CorpusItem {
    /// The audio file.
    pub audio: PathBuf,
    /// Its label file (same folder, same stem).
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

/// Why an item's reference track could not be built. Every message names the label file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReferenceError {
    /// The TextGrid or Papagayo file is unreadable or malformed.
    #[error(transparent)]
    Label(#[from] LabelError),
    /// The cue file is unreadable or malformed.
    #[error(transparent)]
    Cue(#[from] CueError),
    /// The TextGrid has no interval tier called `phones`.
    #[error("{file}: no interval tier named \"phones\" (tiers: {tiers})")]
    NoPhonesTier {
        /// The TextGrid.
        file: String,
        /// The tiers it has, quoted, comma-separated.
        tiers: String,
    },
    /// A phone outside the phone table.
    #[error("{file}: unknown phone {phone:?} (not in the CMU ARPAbet table of visemes.md)")]
    UnknownPhone {
        /// The TextGrid.
        file: String,
        /// The label as written.
        phone: String,
    },
    /// The shapes are not names of one known chart.
    #[error("{file}: {source}")]
    Shapes {
        /// The label file.
        file: String,
        /// What is wrong with the names.
        source: ShapeError,
    },
    /// A Papagayo project without voices.
    #[error("{file}: the Papagayo project has no voice")]
    NoVoice {
        /// The project file.
        file: String,
    },
}

/// Scans one folder (or a single audio file) for labelled audio.
pub fn scan_corpus(root: &Path, opts: &CorpusOptions) -> Result<Corpus, CorpusError> {
    scan_corpora(&[root.to_path_buf()], opts)
}

/// Scans several folders into one corpus; every root must exist, and together they must hold
/// at least one labelled audio file that passes the filters.
pub fn scan_corpora(roots: &[PathBuf], opts: &CorpusOptions) -> Result<Corpus, CorpusError> {
    let manifest = match &opts.manifest {
        Some(path) => read_manifest(path)?,
        None => HashMap::new(),
    };
    let mut corpus = Corpus {
        roots: roots.to_vec(),
        ..Corpus::default()
    };
    let mut other_speakers = BTreeSet::new();
    for root in roots {
        let (found, base) = scan_root(root)?;
        let genders = find_speakers_file(&base)?;
        corpus.skipped.extend(found.skipped);
        for (audio, labels, kind) in found.items {
            let item = describe(&base, audio, labels, kind, &manifest, &genders);
            if speaker_selected(&item.speaker, opts) {
                corpus.items.push(item);
            } else {
                corpus.filtered_out += 1;
                other_speakers.insert(item.speaker);
            }
        }
    }
    if corpus.items.is_empty() {
        return Err(empty_error(roots, &corpus, opts, &other_speakers));
    }
    Ok(corpus)
}

/// `other_speakers`: those of the labelled files the speaker filters left out.
fn empty_error(
    roots: &[PathBuf],
    corpus: &Corpus,
    opts: &CorpusOptions,
    other_speakers: &BTreeSet<String>,
) -> CorpusError {
    let roots = roots
        .iter()
        .map(|r| r.display().to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let mut detail = String::new();
    if corpus.filtered_out > 0 {
        detail = format!(
            " for the selected speakers (--speakers {}; {} labelled files of other speakers: {})",
            opts.speakers.join(","),
            corpus.filtered_out,
            other_speakers
                .iter()
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        );
    } else if !corpus.skipped.is_empty() {
        detail = format!(
            " ({} audio files have no label file of the same name: .TextGrid, .tsv, .json, \
             .xml, .dat or .pgo)",
            corpus.skipped.len()
        );
    }
    CorpusError::Empty { roots, detail }
}

/// Speaker names match whatever their case (`--speakers tf2` selects `TF2`).
fn speaker_selected(speaker: &str, opts: &CorpusOptions) -> bool {
    let named = |list: &[String]| list.iter().any(|s| s.eq_ignore_ascii_case(speaker));
    (opts.speakers.is_empty() || named(&opts.speakers)) && !named(&opts.exclude_speakers)
}

/// What a walk found: (audio, labels, kind) triples and skipped audio.
#[derive(Default)]
struct Found {
    items: Vec<(PathBuf, PathBuf, LabelKind)>,
    skipped: Vec<SkippedFile>,
}

/// Walks `root`; also returns the folder that relative paths start from (the root itself, or
/// the folder of a single-file root).
fn scan_root(root: &Path) -> Result<(Found, PathBuf), CorpusError> {
    let meta = std::fs::metadata(root).map_err(|source| match source.kind() {
        std::io::ErrorKind::NotFound => CorpusError::NotFound {
            path: root.to_path_buf(),
        },
        _ => CorpusError::Unreadable {
            path: root.to_path_buf(),
            source,
        },
    })?;
    let mut found = Found::default();
    if !meta.is_file() {
        walk(root, &mut HashSet::new(), &mut found)?;
        return Ok((found, root.to_path_buf()));
    }
    // A single audio file: its labels are looked for beside it.
    let dir = match root.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let files = list_dir(&dir)?.files;
    pair_files(&files, root.file_name(), &mut found);
    if found.items.is_empty() && found.skipped.is_empty() {
        found.skipped.push(SkippedFile {
            path: root.to_path_buf(),
            reason: "not an audio file (.flac, .wav, .mp3 or .ogg)".into(),
        });
    }
    Ok((found, dir))
}

struct Listing {
    files: Vec<PathBuf>,
    dirs: Vec<PathBuf>,
}

/// A folder's visible entries, sorted, with symbolic links followed.
fn list_dir(dir: &Path) -> Result<Listing, CorpusError> {
    let unreadable = |source| CorpusError::Unreadable {
        path: dir.to_path_buf(),
        source,
    };
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(unreadable)?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()
        .map_err(unreadable)?;
    paths.sort();
    let mut listing = Listing {
        files: Vec::new(),
        dirs: Vec::new(),
    };
    for path in paths {
        let hidden = path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with('.'));
        match std::fs::metadata(&path) {
            _ if hidden => {}
            Ok(m) if m.is_dir() => listing.dirs.push(path),
            Ok(m) if m.is_file() => listing.files.push(path),
            // Broken links and special files are not corpus material.
            _ => {}
        }
    }
    Ok(listing)
}

/// Depth-first, sorted; `seen` holds canonical folders so a symlink loop is walked once.
fn walk(dir: &Path, seen: &mut HashSet<PathBuf>, found: &mut Found) -> Result<(), CorpusError> {
    let canonical = std::fs::canonicalize(dir).map_err(|source| CorpusError::Unreadable {
        path: dir.to_path_buf(),
        source,
    })?;
    if !seen.insert(canonical) {
        return Ok(());
    }
    let listing = list_dir(dir)?;
    pair_files(&listing.files, None, found);
    for sub in &listing.dirs {
        // An unreadable subfolder is reported and the rest of the corpus still scanned.
        if let Err(e) = walk(sub, seen, found) {
            found.skipped.push(SkippedFile {
                path: sub.clone(),
                reason: e.to_string(),
            });
        }
    }
    Ok(())
}

fn lower_ext(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// Pairs the audio files of one folder (or just the one named `only`) with label files of the
/// same stem.
fn pair_files(files: &[PathBuf], only: Option<&std::ffi::OsStr>, found: &mut Found) {
    let mut labels: HashMap<(OsString, String), &PathBuf> = HashMap::new();
    for f in files {
        if let (Some(stem), Some(ext)) = (f.file_stem(), lower_ext(f)) {
            labels.insert((stem.to_os_string(), ext), f);
        }
    }
    let mut taken: HashMap<OsString, PathBuf> = HashMap::new();
    for audio in audio_files(files) {
        if only.is_some_and(|o| Some(o) != audio.file_name()) {
            continue;
        }
        let stem = audio.file_stem().unwrap_or_default().to_os_string();
        if let Some(first) = taken.get(&stem) {
            found.skipped.push(SkippedFile {
                path: audio.clone(),
                reason: format!("same name as {}, which is used", first.display()),
            });
            continue;
        }
        taken.insert(stem.clone(), audio.clone());
        let label = LabelKind::BY_EXTENSION.iter().find_map(|(ext, kind)| {
            labels
                .get(&(stem.clone(), ext.to_string()))
                .map(|p| (p, *kind))
        });
        match label {
            Some((path, kind)) => found.items.push((audio.clone(), (*path).clone(), kind)),
            None => found.skipped.push(SkippedFile {
                path: audio.clone(),
                reason: "no label file with the same name".into(),
            }),
        }
    }
}

/// The folder's audio files, those of the preferred extension first for each stem.
fn audio_files(files: &[PathBuf]) -> Vec<&PathBuf> {
    let rank =
        |p: &PathBuf| lower_ext(p).and_then(|e| AUDIO_EXTENSIONS.iter().position(|a| *a == e));
    let mut audio: Vec<(&PathBuf, usize)> = files
        .iter()
        .filter_map(|f| rank(f).map(|r| (f, r)))
        .collect();
    audio.sort_by(|a, b| a.0.file_stem().cmp(&b.0.file_stem()).then(a.1.cmp(&b.1)));
    audio.into_iter().map(|(f, _)| f).collect()
}

/// Metadata of one manifest row.
#[derive(Clone, Debug, Default)]
struct ManifestRow {
    speaker: Option<String>,
    gender: Option<char>,
    sentence: Option<String>,
}

fn describe(
    base: &Path,
    audio: PathBuf,
    labels: PathBuf,
    label_kind: LabelKind,
    manifest: &HashMap<PathBuf, ManifestRow>,
    genders: &BTreeMap<String, char>,
) -> CorpusItem {
    let rel = audio
        .strip_prefix(base)
        .unwrap_or(&audio)
        .with_file_name(audio.file_stem().unwrap_or_default());
    let row = std::fs::canonicalize(&audio)
        .ok()
        .and_then(|c| manifest.get(&c).cloned())
        .unwrap_or_default();
    let speaker = row.speaker.unwrap_or_else(|| layout_speaker(&audio));
    CorpusItem {
        gender: row.gender.or_else(|| genders.get(&speaker).copied()),
        sentence: row.sentence.unwrap_or_else(|| {
            audio
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy()
                .into()
        }),
        speaker,
        audio,
        labels,
        label_kind,
        rel,
    }
}

/// The parent folder's name (of the absolute path, so `./x.wav` gets the working folder's).
fn layout_speaker(audio: &Path) -> String {
    let absolute = std::fs::canonicalize(audio).unwrap_or_else(|_| audio.to_path_buf());
    absolute
        .parent()
        .and_then(Path::file_name)
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn gender_of(cell: &str) -> Option<char> {
    cell.trim()
        .chars()
        .next()
        .filter(char::is_ascii_alphabetic)
        .map(|c| c.to_ascii_uppercase())
}

/// Non-blank, non-comment lines of a table file with their 1-based numbers.
fn table_lines(path: &Path) -> Result<Vec<(usize, Vec<String>)>, CorpusError> {
    let text = std::fs::read_to_string(path).map_err(|source| CorpusError::Unreadable {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(text
        .trim_start_matches('\u{feff}')
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| (i + 1, l.split('\t').map(|c| c.trim().to_string()).collect()))
        .collect())
}

fn read_manifest(path: &Path) -> Result<HashMap<PathBuf, ManifestRow>, CorpusError> {
    let lines = table_lines(path)?;
    let table_error = |line, msg: String| CorpusError::Table {
        path: path.to_path_buf(),
        line,
        msg,
    };
    let Some((header_line, header)) = lines.first() else {
        return Err(table_error(
            1,
            "empty manifest (expected a header line)".into(),
        ));
    };
    let column = |name: &str| header.iter().position(|h| h.eq_ignore_ascii_case(name));
    let path_col = column("path").ok_or_else(|| {
        table_error(
            *header_line,
            format!(
                "no `path` column in the header (found: {})",
                header.join(", ")
            ),
        )
    })?;
    let (speaker, gender, sentence) = (column("speaker"), column("gender"), column("sentence"));
    let base = path.parent().unwrap_or(Path::new(""));
    let mut rows = HashMap::new();
    for (line, cells) in &lines[1..] {
        if cells.len() > header.len() {
            let msg = format!(
                "{} columns, but the header has {}",
                cells.len(),
                header.len()
            );
            return Err(table_error(*line, msg));
        }
        let cell = |c: Option<usize>| {
            c.and_then(|c| cells.get(c))
                .filter(|s| !s.is_empty())
                .cloned()
        };
        let Some(audio) = cell(Some(path_col)) else {
            return Err(table_error(*line, "empty `path`".into()));
        };
        let row = ManifestRow {
            speaker: cell(speaker),
            gender: cell(gender).as_deref().and_then(gender_of),
            sentence: cell(sentence),
        };
        // Rows for files that are not on disk cannot match a scanned item: dropped here.
        if let Ok(canonical) = std::fs::canonicalize(base.join(audio)) {
            rows.insert(canonical, row);
        }
    }
    Ok(rows)
}

/// The nearest `speakers.tsv` at or above `root`, as speaker → gender.
fn find_speakers_file(root: &Path) -> Result<BTreeMap<String, char>, CorpusError> {
    let Ok(absolute) = std::fs::canonicalize(root) else {
        return Ok(BTreeMap::new());
    };
    let Some(file) = absolute
        .ancestors()
        .map(|dir| dir.join("speakers.tsv"))
        .find(|f| f.is_file())
    else {
        return Ok(BTreeMap::new());
    };
    let mut genders = BTreeMap::new();
    for (line, cells) in table_lines(&file)? {
        if cells[0].eq_ignore_ascii_case("speaker") {
            continue;
        }
        let gender = cells.get(1).and_then(|g| gender_of(g));
        match gender {
            Some(g) => genders.insert(cells[0].clone(), g),
            None => {
                return Err(CorpusError::Table {
                    path: file,
                    line,
                    msg: "expected `speaker<TAB>gender`".into(),
                })
            }
        };
    }
    Ok(genders)
}

/// The 12-set reference track of `item` at `fps` by the scoring conventions
/// (`shared/reference/visemes.md`).
///
/// TextGrids go through the rule animator in `style`. Cue files are sampled at frame centres
/// `(k + 0.5) / fps` for ⌊duration · fps⌋ frames, and each shape becomes the
/// [`VisemeSet::representative`] of the chart detected from the file's shape names; `style`
/// does not apply to them, since they already are animation.
pub fn reference_track(
    item: &CorpusItem,
    fps: u32,
    style: AnimatorStyle,
) -> Result<VisemeTrack, ReferenceError> {
    match item.label_kind {
        LabelKind::TextGrid => textgrid_track(&item.labels, fps, style),
        LabelKind::Rhubarb | LabelKind::Moho => {
            let track = read_cues_file(&item.labels)?;
            cue_reference(&track, &item.labels, fps)
        }
        LabelKind::Papagayo => {
            let project = read_pgo(&item.labels)?;
            let track = project
                .to_cue_track(0, "rest")
                .ok_or_else(|| ReferenceError::NoVoice {
                    file: item.labels.display().to_string(),
                })?;
            cue_reference(&track, &item.labels, fps)
        }
    }
}

/// The phone intervals of a TextGrid's `phones` tier.
pub fn read_phones(path: &Path) -> Result<Vec<PhoneInterval>, ReferenceError> {
    let grid = read_textgrid(path)?;
    let tier = grid
        .tier(PHONES_TIER)
        .filter(|t| t.kind == TierKind::Interval)
        .ok_or_else(|| ReferenceError::NoPhonesTier {
            file: path.display().to_string(),
            tiers: grid
                .tiers
                .iter()
                .map(|t| format!("{:?}", t.name))
                .collect::<Vec<_>>()
                .join(", "),
        })?;
    Ok(tier
        .intervals
        .iter()
        .map(|i| PhoneInterval {
            start: i.start,
            end: i.end,
            label: i.text.clone(),
        })
        .collect())
}

fn textgrid_track(
    path: &Path,
    fps: u32,
    style: AnimatorStyle,
) -> Result<VisemeTrack, ReferenceError> {
    let phones = read_phones(path)?;
    animate(&phones, fps, style).map_err(|e| ReferenceError::UnknownPhone {
        file: path.display().to_string(),
        phone: e.0,
    })
}

fn cue_reference(track: &CueTrack, path: &Path, fps: u32) -> Result<VisemeTrack, ReferenceError> {
    let n = (track.duration * f64::from(fps)) as usize;
    let shapes = sample_at_frames(track, f64::from(fps), n);
    let frames = shapes_to_visemes(&shapes).map_err(|source| ReferenceError::Shapes {
        file: path.display().to_string(),
        source,
    })?;
    Ok(VisemeTrack { fps, frames })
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

/// Preston Blair mouth names (Papagayo, Moho) as Rhubarb letters: Rhubarb's own DAT names, plus
/// Papagayo's `WQ`, the small rounded pucker Rhubarb calls F.
pub fn preston_blair_to_rhubarb(name: &str) -> Option<&'static str> {
    const TABLE: [(&str, &str); 10] = [
        ("MBP", "A"),
        ("etc", "B"),
        ("E", "C"),
        ("AI", "D"),
        ("O", "E"),
        ("U", "F"),
        ("WQ", "F"),
        ("FV", "G"),
        ("L", "H"),
        ("rest", "X"),
    ];
    TABLE
        .iter()
        .find(|(pb, _)| pb.eq_ignore_ascii_case(name))
        .map(|(_, letter)| *letter)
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
