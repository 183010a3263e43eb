//! Band-limited dynamic time warping.
//!
//! Aligns a reference sequence x (n frames, rows i) with a target sequence y (m frames,
//! columns j), both at the engine's 100 Hz feature rate.
//!
//! - **Local distance**: any `d(i, j) ≥ 0`; [`dtw`] uses the Euclidean distance between feature
//!   frames (see `features.rs` for which features and how they are normalised).
//! - **Step patterns** ([`StepPattern`]), both symmetric, so a path's weights always sum to
//!   n + m and the normalised cost (total / (n + m)) is the weighted mean local distance along
//!   the path whatever its shape:
//!   - `Symmetric2`: steps (1,1) weight 2, (1,0) weight 1, (0,1) weight 1; no slope limit.
//!   - `SymmetricP05` (slope constraint P = ½): as P1 plus (1,3) and (3,1) steps through two
//!     cells (weights 2 + 1 + 1); local slope within [⅓, 3].
//!   - `SymmetricP1` (Sakoe & Chiba 1978, slope constraint P = 1): steps (1,1) weight 2,
//!     (1,2) through (i, j−1) with weights 2 + 1, (2,1) through (i−1, j) with weights 2 + 1. The
//!     path may not run more than two cells in one direction per cell in the other, so the local
//!     slope stays within [½, 2]: one speaker may talk at most twice as fast as the other at any
//!     moment, which keeps a pause from swallowing a neighbouring word.
//! - **Band** (Sakoe–Chiba, around the scaled diagonal j = i·(m−1)/(n−1)): cells with
//!   |j − i·(m−1)/(n−1)| ≤ w, w = max(`min_band`, ⌈`band` · max(n, m)⌉), capped at `max_band`.
//!   The band keeps an alignment from wandering to a repeated word elsewhere in the sentence,
//!   and bounds the work.
//! - **Memory**: one back-pointer byte per band cell (about n·(2w + 1) bytes) plus
//!   seven rows of m values; the n × m cost matrix is never stored.

/// Which moves a warping path may make.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize)]
pub enum StepPattern {
    /// (1,1) ×2, (1,0) ×1, (0,1) ×1: no slope constraint.
    Symmetric2,
    /// Sakoe–Chiba symmetric with slope constraint P = 1 (local slope in [½, 2]).
    SymmetricP1,
    /// Sakoe–Chiba symmetric with slope constraint P = ½ (local slope in [⅓, 3]): the default,
    /// the best measured on VCC2016 (`docs/augmentation.md`).
    #[default]
    SymmetricP05,
}

impl StepPattern {
    /// The pattern's name in options and reports.
    pub fn id(self) -> &'static str {
        match self {
            StepPattern::Symmetric2 => "symmetric2",
            StepPattern::SymmetricP1 => "symmetricP1",
            StepPattern::SymmetricP05 => "symmetricP05",
        }
    }
}

impl std::str::FromStr for StepPattern {
    type Err = crate::AugmentError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "symmetric2" => Ok(StepPattern::Symmetric2),
            "symmetricp1" | "p1" => Ok(StepPattern::SymmetricP1),
            "symmetricp05" | "p05" => Ok(StepPattern::SymmetricP05),
            _ => Err(crate::AugmentError::UnknownStepPattern(s.to_string())),
        }
    }
}

/// DTW settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct DtwConfig {
    /// Sakoe–Chiba half-width as a fraction of the longer sequence.
    pub band: f64,
    /// Half-width never below this many frames (short clips still get some slack).
    pub min_band: usize,
    /// Half-width never above this many frames (bounds memory on long files).
    pub max_band: usize,
    /// The local step pattern.
    pub step: StepPattern,
}

impl Default for DtwConfig {
    fn default() -> Self {
        DtwConfig {
            band: 0.25,
            min_band: 20,
            // 5 s at 100 Hz: more than any plausible drift between two readings of a sentence,
            // and about 100 kB of back-pointers per second of audio (360 MB for an hour).
            max_band: 500,
            step: StepPattern::SymmetricP05,
        }
    }
}

impl DtwConfig {
    /// The band half-width in frames for sequences of n and m frames.
    pub fn half_width(&self, n: usize, m: usize) -> usize {
        let w = (self.band * n.max(m) as f64).ceil() as usize;
        w.max(self.min_band).min(self.max_band.max(1))
    }
}

/// A warping path and its cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Alignment {
    /// Cells (i, j) from (0, 0) to (n − 1, m − 1), each step moving i and j by 0 or 1.
    pub path: Vec<(usize, usize)>,
    /// Weighted sum of local distances along the path.
    pub cost: f64,
    /// `cost / (n + m)`: the weighted mean local distance.
    pub normalised_cost: f64,
    /// The band half-width used, in frames.
    pub half_width: usize,
    /// Reference frames.
    pub n: usize,
    /// Target frames.
    pub m: usize,
}

impl Alignment {
    /// For each target frame j, the reference position it is aligned with: the mean i of the
    /// path cells in column j (a column can hold several cells when the target lingers).
    pub fn target_to_reference(&self) -> Vec<f64> {
        let mut sum = vec![0.0; self.m];
        let mut count = vec![0usize; self.m];
        for &(i, j) in &self.path {
            sum[j] += i as f64;
            count[j] += 1;
        }
        sum.iter()
            .zip(&count)
            .map(|(s, &c)| s / c.max(1) as f64)
            .collect()
    }
}

/// Why no alignment was found.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DtwError {
    /// A sequence has no frames.
    #[error("empty sequence ({n} reference frames, {m} target frames)")]
    Empty {
        /// Reference frames.
        n: usize,
        /// Target frames.
        m: usize,
    },
    /// The band or the slope constraint leaves no path from start to end (e.g. one sequence is
    /// more than twice the other's length under `SymmetricP1`).
    #[error("no warping path within the band (±{half_width} frames) and slope limits for {n} vs {m} frames")]
    NoPath {
        /// Reference frames.
        n: usize,
        /// Target frames.
        m: usize,
        /// The band half-width, in frames.
        half_width: usize,
    },
}

/// Back-pointer codes: which step entered a cell.
const START: u8 = 0;
const DIAG: u8 = 1;
/// From (i − 1, j): a vertical step (Symmetric2) or the (2,1) step through it (SymmetricP1).
const FROM_I: u8 = 2;
/// From (i, j − 1): a horizontal step (Symmetric2) or the (1,2) step through it (SymmetricP1).
const FROM_J: u8 = 3;
/// SymmetricP05's (3,1) step through (i − 1, j) and (i − 2, j).
const FROM_I3: u8 = 4;
/// SymmetricP05's (1,3) step through (i, j − 1) and (i, j − 2).
const FROM_J3: u8 = 5;

/// The band: columns lo[i]..=hi[i] of each row, stored row after row.
struct Band {
    lo: Vec<usize>,
    hi: Vec<usize>,
    offset: Vec<usize>,
}

impl Band {
    fn new(n: usize, m: usize, w: usize) -> Band {
        let scale = if n > 1 {
            (m - 1) as f64 / (n - 1) as f64
        } else {
            0.0
        };
        let (mut lo, mut hi, mut offset) = (Vec::new(), Vec::new(), Vec::new());
        let mut total = 0;
        for i in 0..n {
            let c = i as f64 * scale;
            let l = (c - w as f64).ceil().max(0.0) as usize;
            let h = ((c + w as f64).floor() as usize).min(m - 1);
            lo.push(l);
            hi.push(h);
            offset.push(total);
            total += h + 1 - l;
        }
        offset.push(total);
        Band { lo, hi, offset }
    }

    fn cells(&self) -> usize {
        *self.offset.last().unwrap_or(&0)
    }

    fn contains(&self, i: usize, j: usize) -> bool {
        j >= self.lo[i] && j <= self.hi[i]
    }

    fn index(&self, i: usize, j: usize) -> usize {
        self.offset[i] + j - self.lo[i]
    }
}

/// Rolling rows of accumulated cost g and local distance d, full width m, infinite outside the
/// band (so out-of-band predecessors are never chosen).
struct Rows {
    /// Rows i, i − 1, i − 2, i − 3.
    g: [Vec<f64>; 4],
    /// Rows i, i − 1, i − 2.
    d: [Vec<f64>; 3],
}

impl Rows {
    fn new(m: usize) -> Rows {
        let inf = || vec![f64::INFINITY; m];
        Rows {
            g: [inf(), inf(), inf(), inf()],
            d: [inf(), inf(), inf()],
        }
    }

    /// Makes room for row i: the oldest rows become the current ones, cleared over the band
    /// range they held (rows i − 4 and i − 3).
    fn advance(&mut self, band: &Band, i: usize) {
        self.g.rotate_right(1);
        self.d.rotate_right(1);
        if i >= 4 {
            self.g[0][band.lo[i - 4]..=band.hi[i - 4]].fill(f64::INFINITY);
        }
        if i >= 3 {
            self.d[0][band.lo[i - 3]..=band.hi[i - 3]].fill(f64::INFINITY);
        }
    }
}

/// Aligns n reference frames with m target frames under the local distance `dist(i, j)`.
pub fn dtw_with(
    n: usize,
    m: usize,
    dist: impl Fn(usize, usize) -> f64,
    config: &DtwConfig,
) -> Result<Alignment, DtwError> {
    if n == 0 || m == 0 {
        return Err(DtwError::Empty { n, m });
    }
    let half_width = config.half_width(n, m);
    let band = Band::new(n, m, half_width);
    let mut back = vec![START; band.cells()];
    let mut rows = Rows::new(m);
    for i in 0..n {
        rows.advance(&band, i);
        for j in band.lo[i]..=band.hi[i] {
            rows.d[0][j] = dist(i, j);
        }
        for j in band.lo[i]..=band.hi[i] {
            let (g, step) = best_step(&rows, i, j, config.step);
            rows.g[0][j] = g;
            back[band.index(i, j)] = step;
        }
    }
    let cost = rows.g[0][m - 1];
    if !cost.is_finite() || !band.contains(n - 1, m - 1) {
        return Err(DtwError::NoPath { n, m, half_width });
    }
    Ok(Alignment {
        path: backtrack(&band, &back, n, m, config.step),
        cost,
        normalised_cost: cost / (n + m) as f64,
        half_width,
        n,
        m,
    })
}

/// The cheapest way into (i, j) and its code. Ties prefer the diagonal.
fn best_step(rows: &Rows, i: usize, j: usize, step: StepPattern) -> (f64, u8) {
    let d = rows.d[0][j];
    if i == 0 && j == 0 {
        return (2.0 * d, START);
    }
    let (g, dd) = (&rows.g, &rows.d);
    let mut best = (f64::INFINITY, START);
    let mut consider = |g: f64, code: u8| {
        if g < best.0 {
            best = (g, code);
        }
    };
    if i >= 1 && j >= 1 {
        consider(g[1][j - 1] + 2.0 * d, DIAG);
    }
    if step == StepPattern::Symmetric2 {
        if i >= 1 {
            consider(g[1][j] + d, FROM_I);
        }
        if j >= 1 {
            consider(g[0][j - 1] + d, FROM_J);
        }
        return best;
    }
    if i >= 1 && j >= 2 {
        consider(g[1][j - 2] + 2.0 * dd[0][j - 1] + d, FROM_J);
    }
    if i >= 2 && j >= 1 {
        consider(g[2][j - 1] + 2.0 * dd[1][j] + d, FROM_I);
    }
    if step == StepPattern::SymmetricP05 {
        if i >= 1 && j >= 3 {
            consider(g[1][j - 3] + 2.0 * dd[0][j - 2] + dd[0][j - 1] + d, FROM_J3);
        }
        if i >= 3 && j >= 1 {
            consider(g[3][j - 1] + 2.0 * dd[2][j] + dd[1][j] + d, FROM_I3);
        }
    }
    best
}

/// Follows the back-pointers from (n − 1, m − 1), adding the cell a P1 step passes through.
fn backtrack(
    band: &Band,
    back: &[u8],
    n: usize,
    m: usize,
    step: StepPattern,
) -> Vec<(usize, usize)> {
    let (mut i, mut j) = (n - 1, m - 1);
    let mut path = vec![(i, j)];
    loop {
        let code = back[band.index(i, j)];
        let (di, dj, via): (usize, usize, &[(usize, usize)]) = match (code, step) {
            (START, _) => break,
            (DIAG, _) => (1, 1, &[]),
            (FROM_I, StepPattern::Symmetric2) => (1, 0, &[]),
            (FROM_J, StepPattern::Symmetric2) => (0, 1, &[]),
            (FROM_I, _) => (2, 1, &[(i - 1, j)]),
            (FROM_J, _) => (1, 2, &[(i, j - 1)]),
            (FROM_I3, _) => (3, 1, &[(i - 1, j), (i - 2, j)]),
            (FROM_J3, _) => (1, 3, &[(i, j - 1), (i, j - 2)]),
            _ => unreachable!("back-pointer codes are 0..=5"),
        };
        path.extend_from_slice(via);
        i -= di;
        j -= dj;
        path.push((i, j));
    }
    path.reverse();
    path
}

/// Euclidean DTW between two row-major feature matrices of `dim` values per frame.
pub fn dtw(
    reference: &[f32],
    target: &[f32],
    dim: usize,
    config: &DtwConfig,
) -> Result<Alignment, DtwError> {
    let dim = dim.max(1);
    let (n, m) = (reference.len() / dim, target.len() / dim);
    let dist = |i: usize, j: usize| {
        let a = &reference[i * dim..(i + 1) * dim];
        let b = &target[j * dim..(j + 1) * dim];
        let s: f32 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
        f64::from(s).sqrt()
    };
    dtw_with(n, m, dist, config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_sequences_align_on_the_diagonal_at_zero_cost() {
        let x: Vec<f32> = (0..50).map(|i| (i as f32 * 0.3).sin()).collect();
        let a = dtw(&x, &x, 1, &DtwConfig::default()).unwrap();
        assert_eq!(a.path, (0..50).map(|i| (i, i)).collect::<Vec<_>>());
        assert!(a.normalised_cost < 1e-9);
    }

    #[test]
    fn path_weights_sum_to_n_plus_m() {
        // With d ≡ 1 every path costs exactly its total weight.
        for step in [
            StepPattern::Symmetric2,
            StepPattern::SymmetricP05,
            StepPattern::SymmetricP1,
        ] {
            let cfg = DtwConfig {
                step,
                ..DtwConfig::default()
            };
            let a = dtw_with(30, 45, |_, _| 1.0, &cfg).unwrap();
            assert!((a.cost - 75.0).abs() < 1e-9, "{step:?}: {}", a.cost);
            assert!((a.normalised_cost - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn slope_constraint_rejects_more_than_double_length() {
        let cfg = DtwConfig {
            band: 1.0,
            step: StepPattern::SymmetricP1,
            ..DtwConfig::default()
        };
        assert!(matches!(
            dtw_with(10, 25, |_, _| 0.0, &cfg),
            Err(DtwError::NoPath { .. })
        ));
        assert!(dtw_with(10, 19, |_, _| 0.0, &cfg).is_ok());
        let free = DtwConfig {
            step: StepPattern::Symmetric2,
            ..cfg
        };
        assert!(dtw_with(10, 25, |_, _| 0.0, &free).is_ok());
        let p05 = DtwConfig {
            step: StepPattern::SymmetricP05,
            ..cfg
        };
        assert!(dtw_with(10, 25, |_, _| 0.0, &p05).is_ok());
        assert!(dtw_with(10, 31, |_, _| 0.0, &p05).is_err());
    }

    #[test]
    fn empty_input_is_an_error() {
        assert!(matches!(
            dtw_with(0, 5, |_, _| 0.0, &DtwConfig::default()),
            Err(DtwError::Empty { .. })
        ));
    }
}
