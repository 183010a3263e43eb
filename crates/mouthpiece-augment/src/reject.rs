//! When an alignment is not trusted, and why.
//!
//! Two readings of one sentence that differ a lot in length usually differ in content too (a
//! skipped or repeated phrase, a long hesitation), and DTW then has to invent timing for words
//! that are not there. A high normalised path cost (mean feature distance along the path) says
//! the same from the audio itself: the two recordings do not match frame by frame. Both bounds
//! are checked, duration first since it needs no alignment, and every rejection carries its
//! reason and numbers.

use std::fmt;

/// Acceptance bounds.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Bounds {
    /// Largest accepted longer/shorter duration ratio (≥ 1).
    pub max_duration_ratio: f64,
    /// Largest accepted normalised path cost ([`crate::dtw::Alignment::normalised_cost`]).
    pub max_cost: f64,
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            max_duration_ratio: 1.5,
            max_cost: 5.0,
        }
    }
}

/// Why a pair was not used.
#[derive(Clone, Debug, PartialEq)]
pub enum Rejection {
    /// The durations differ by more than the bound.
    DurationRatio {
        /// The longer duration over the shorter.
        ratio: f64,
        /// The bound.
        max: f64,
    },
    /// The alignment's normalised cost is above the bound.
    Cost {
        /// The normalised cost.
        cost: f64,
        /// The bound.
        max: f64,
    },
    /// DTW found no path within the band and slope limits.
    NoPath(String),
    /// A file could not be read or its track built.
    Error(String),
}

impl Rejection {
    /// A short identifier for reports (`duration-ratio`, `cost`, `no-path`, `error`).
    pub fn kind(&self) -> &'static str {
        match self {
            Rejection::DurationRatio { .. } => "duration-ratio",
            Rejection::Cost { .. } => "cost",
            Rejection::NoPath(_) => "no-path",
            Rejection::Error(_) => "error",
        }
    }
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rejection::DurationRatio { ratio, max } => {
                write!(f, "duration ratio {ratio:.3} above {max}")
            }
            Rejection::Cost { cost, max } => write!(f, "normalised cost {cost:.3} above {max}"),
            Rejection::NoPath(msg) | Rejection::Error(msg) => f.write_str(msg),
        }
    }
}

/// Longer over shorter duration (1 for equal lengths; infinite when one is empty).
pub fn duration_ratio(a_s: f64, b_s: f64) -> f64 {
    let (lo, hi) = if a_s < b_s { (a_s, b_s) } else { (b_s, a_s) };
    if lo <= 0.0 {
        f64::INFINITY
    } else {
        hi / lo
    }
}

impl Bounds {
    /// Checks the durations (seconds) of reference and target.
    pub fn check_durations(&self, reference_s: f64, target_s: f64) -> Result<f64, Rejection> {
        let ratio = duration_ratio(reference_s, target_s);
        if ratio > self.max_duration_ratio {
            return Err(Rejection::DurationRatio {
                ratio,
                max: self.max_duration_ratio,
            });
        }
        Ok(ratio)
    }

    /// Checks an alignment's normalised cost.
    pub fn check_cost(&self, cost: f64) -> Result<(), Rejection> {
        if cost.is_nan() || cost > self.max_cost {
            return Err(Rejection::Cost {
                cost,
                max: self.max_cost,
            });
        }
        Ok(())
    }
}
