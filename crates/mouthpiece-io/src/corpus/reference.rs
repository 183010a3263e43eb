//! Reference tracks: an item's label file as the 12-set visemes it is scored against.

use std::path::Path;

use mouthpiece_core::animator::{animate, AnimatorStyle, PhoneInterval, VisemeTrack};
use mouthpiece_core::viseme::{shapes_to_visemes, ShapeError};

use super::{CorpusItem, LabelKind, PHONES_TIER};
use crate::cues::{read_cues_file, sample_at_frames, CueError, CueTrack};
use crate::labels::{read_pgo, read_textgrid, LabelError, TierKind};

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
    /// An item scanned as unlabelled.
    #[error("{audio}: unlabelled audio has no reference track")]
    Unlabelled {
        /// The audio file.
        audio: String,
    },
}

/// The 12-set reference track of `item` at `fps` by the scoring conventions
/// (`shared/reference/visemes.md`).
///
/// TextGrids go through the rule animator in `style`. Cue files are sampled at frame centres
/// `(k + 0.5) / fps` for ⌊duration · fps⌋ frames, and each shape becomes the
/// [`VisemeSet::representative`](mouthpiece_core::VisemeSet::representative) of the chart detected from the file's shape names; `style`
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
        LabelKind::Unlabelled => Err(ReferenceError::Unlabelled {
            audio: item.audio.display().to_string(),
        }),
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
