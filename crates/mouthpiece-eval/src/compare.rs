//! Other systems' cue files (Rhubarb TSV, JSON or XML) as predictions on the reference frames.

use std::path::{Path, PathBuf};

use mouthpiece_core::viseme::detect_set;
use mouthpiece_core::Viseme;
use mouthpiece_io::corpus::CorpusItem;
use mouthpiece_io::cues::{read_cues_file, sample_at_frames, CueFormat};

use crate::score::Prediction;
use crate::EvalError;

/// Extensions looked for, in order, for an item's file in a compare folder.
pub const COMPARE_EXTENSIONS: [&str; 3] = ["tsv", "json", "xml"];

/// `dir/<rel>.tsv` (or `.json`, `.xml`) when one exists.
pub fn find_output(dir: &Path, item: &CorpusItem) -> Option<PathBuf> {
    COMPARE_EXTENSIONS
        .iter()
        .map(|ext| item.path_in(dir, ext))
        .find(|p| p.is_file())
}

/// Reads a cue file and samples it at the centres of `frames` frames at `fps`, as `score.py`
/// does: each frame takes the cue that starts at or before its centre.
///
/// Frames whose centre is at or past the track's end take the end line's shape in TSV files
/// (`score.py` reads that line as a cue; Rhubarb and Mouthpiece always write the chart's rest
/// shape there, which is what is used here) and the last cue's in JSON and XML files.
pub fn load_prediction(path: &Path, fps: u32, frames: usize) -> Result<Prediction, EvalError> {
    let track = read_cues_file(path)?;
    let names: Vec<&str> = track.cues.iter().map(|c| c.shape.as_str()).collect();
    let set = detect_set(&names).ok_or_else(|| unknown_chart(path, &names))?;
    let mut shapes = sample_at_frames(&track, f64::from(fps), frames);
    let end_line = matches!(
        CueFormat::from_path(path),
        Some(CueFormat::Tsv | CueFormat::Dat) | None
    );
    if end_line || track.cues.is_empty() {
        let rest = set.shape(Viseme::REST);
        for (k, shape) in shapes.iter_mut().enumerate() {
            if (k as f64 + 0.5) / f64::from(fps) >= track.duration {
                *shape = rest;
            }
        }
    }
    let sampled = detect_set(&shapes).unwrap_or(set);
    Prediction::chart(sampled, &shapes).map_err(|shape| unknown_chart(path, &[shape.0.as_str()]))
}

fn unknown_chart(path: &Path, names: &[&str]) -> EvalError {
    let odd = names
        .iter()
        .find(|n| detect_set(&[**n]).is_none())
        .copied()
        .unwrap_or_default();
    EvalError::UnknownChart {
        file: path.display().to_string(),
        shape: odd.to_string(),
    }
}
