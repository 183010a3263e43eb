//! Time-aligned labels made by other tools: Praat TextGrids (forced alignments, the training
//! and evaluation labels) and Papagayo-NG `.pgo` lip-sync projects.

mod papagayo;
mod phone_table;
mod text;
mod textgrid;
mod textgrid_write;

pub use papagayo::{read_pgo, read_pgo_str, Papagayo, PapagayoKey, PapagayoVoice};
pub use phone_table::{write_phone_table, PhoneFormat};
pub use textgrid::{read_textgrid, read_textgrid_str, Interval, TextGrid, Tier, TierKind};
pub use textgrid_write::write_textgrid;

/// A label file could not be read or is inconsistent. Messages name the file and, where there
/// is one, the line (1-based).
///
/// `name` is the file as the caller named it, `line` a 1-based line number, `msg` the problem.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
#[allow(missing_docs)] // the fields are described once, above, rather than per variant
pub enum LabelError {
    /// The file could not be read.
    #[error("{name}: cannot read the file: {source}")]
    Read {
        name: String,
        #[source]
        source: std::io::Error,
    },
    /// Malformed or inconsistent content.
    #[error("{name}:{line}: {msg}")]
    Syntax {
        name: String,
        line: usize,
        msg: String,
    },
}

impl LabelError {
    pub(crate) fn syntax(name: &str, line: usize, msg: impl Into<String>) -> LabelError {
        LabelError::Syntax {
            name: name.into(),
            line,
            msg: msg.into(),
        }
    }
}

fn read_file_text(path: &std::path::Path) -> Result<(String, String), LabelError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| LabelError::Read {
        name: name.clone(),
        source,
    })?;
    let text = text::decode(&bytes).map_err(|e| LabelError::syntax(&name, 1, e.to_string()))?;
    Ok((name, text))
}
