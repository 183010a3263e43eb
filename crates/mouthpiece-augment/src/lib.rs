//! # mouthpiece-augment
//!
//! The paper's data augmentation (Aneja & Li, "Data Augmentation"): an animator lip-syncs one
//! recording of a sentence, and dynamic time warping carries that track onto the other
//! recordings of the same sentence, multiplying the labelled data.
//!
//! ```text
//! corpus (+ unlabelled audio) ─► plan (which pairs) ─► features (engine MFCCs, CMVN) ─► dtw (band, slope limit)
//!   ─► reject (duration ratio, cost) ─► transfer (track onto the target's frames)
//!   ─► output (label files + audio links + report) / validate (vs the target's own labels)
//! ```
//!
//! The references in our corpora are rule-animated from forced-aligned phones, not hand
//! animation; see `docs/augmentation.md` for the measured figures.

pub mod dtw;
pub mod error;
pub mod features;
pub mod output;
pub mod pipeline;
pub mod plan;
pub mod reject;
pub mod transfer;
pub mod unlabelled;
pub mod validate;

pub use dtw::{dtw, dtw_with, Alignment, DtwConfig, DtwError, StepPattern};
pub use error::AugmentError;
pub use features::{dtw_frames, DtwFeatures, DtwFrames};
pub use pipeline::{augment, run_pairs, AugmentConfig, Outcome, PairResult, Recording};
pub use plan::{plan_pairs, Pair, PlanOptions, ReferenceSpec};
pub use reject::{Bounds, Rejection};
pub use transfer::{frame_count, linear_warp, transfer_track};
pub use unlabelled::{is_unlabelled, unlabelled_items};
pub use validate::{validate, Agreement, Group, PairScore, Validation};
