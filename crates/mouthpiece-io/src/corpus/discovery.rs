//! Finding labelled audio: walking the roots, pairing audio with label files, naming speakers.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

use super::manifest::{find_speakers_file, read_manifest, ManifestRow};
use super::{
    Corpus, CorpusError, CorpusItem, CorpusOptions, LabelKind, SkippedFile, AUDIO_EXTENSIONS,
};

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
        let (found, base) = scan_root(root, opts.unlabelled)?;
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
fn scan_root(root: &Path, unlabelled: bool) -> Result<(Found, PathBuf), CorpusError> {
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
        walk(root, unlabelled, &mut HashSet::new(), &mut found)?;
        return Ok((found, root.to_path_buf()));
    }
    // A single audio file: its labels are looked for beside it.
    let dir = match root.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let files = list_dir(&dir)?.files;
    pair_files(&files, root.file_name(), unlabelled, &mut found);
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
fn walk(
    dir: &Path,
    unlabelled: bool,
    seen: &mut HashSet<PathBuf>,
    found: &mut Found,
) -> Result<(), CorpusError> {
    let canonical = std::fs::canonicalize(dir).map_err(|source| CorpusError::Unreadable {
        path: dir.to_path_buf(),
        source,
    })?;
    if !seen.insert(canonical) {
        return Ok(());
    }
    let listing = list_dir(dir)?;
    pair_files(&listing.files, None, unlabelled, found);
    for sub in &listing.dirs {
        // An unreadable subfolder is reported and the rest of the corpus still scanned.
        if let Err(e) = walk(sub, unlabelled, seen, found) {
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
/// same stem; `unlabelled` takes every audio file, with no label file.
fn pair_files(
    files: &[PathBuf],
    only: Option<&std::ffi::OsStr>,
    unlabelled: bool,
    found: &mut Found,
) {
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
        if unlabelled {
            found
                .items
                .push((audio.clone(), PathBuf::new(), LabelKind::Unlabelled));
            continue;
        }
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
