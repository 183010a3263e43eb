//! The tables beside a corpus: a manifest (`--manifest FILE`) and `speakers.tsv`.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use super::CorpusError;

/// Metadata of one manifest row.
#[derive(Clone, Debug, Default)]
pub(super) struct ManifestRow {
    pub(super) speaker: Option<String>,
    pub(super) gender: Option<char>,
    pub(super) sentence: Option<String>,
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

pub(super) fn read_manifest(path: &Path) -> Result<HashMap<PathBuf, ManifestRow>, CorpusError> {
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
pub(super) fn find_speakers_file(root: &Path) -> Result<BTreeMap<String, char>, CorpusError> {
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
