//! Per-frame scoring of a predicted track against a reference track (`visemes.md`, "Scoring"),
//! counted exactly as `shared/tools/score.py` counts: every figure is a ratio of two of these
//! counts, so totals over files are sums and nothing is averaged per file.

use mouthpiece_core::{MouthClass, Viseme, VisemeSet, NUM_VISEMES};
use serde::Serialize;

/// Number of mouth classes.
pub const NUM_CLASSES: usize = 6;

/// A system's output for one file, one entry per frame at the scoring frame rate.
#[derive(Clone, Debug, PartialEq)]
pub enum Prediction {
    /// A native 12-set track: every figure applies.
    Visemes(Vec<Viseme>),
    /// A track of another chart's shapes, each a name of `set`: only mouth-class accuracy (and,
    /// for Rhubarb's chart, Rhubarb-set accuracy) apply, as in `score.py`.
    Chart {
        /// The chart.
        set: VisemeSet,
        /// One shape name of `set` per frame.
        shapes: Vec<&'static str>,
    },
}

/// A shape name that is not in the chart of a [`Prediction`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("shape {0:?} is not in the chart")]
pub struct UnknownShape(pub String);

impl Prediction {
    /// A track of `set`'s shape names; errs with the first name that is not one of them.
    pub fn chart<S: AsRef<str>>(set: VisemeSet, shapes: &[S]) -> Result<Prediction, UnknownShape> {
        let unknown = |s: &S| UnknownShape(s.as_ref().to_string());
        if set == VisemeSet::Ch12 {
            return shapes
                .iter()
                .map(|s| set.representative(s.as_ref()).ok_or_else(|| unknown(s)))
                .collect::<Result<_, _>>()
                .map(Prediction::Visemes);
        }
        let shapes = shapes
            .iter()
            .map(|s| {
                set.shapes()
                    .iter()
                    .copied()
                    .find(|name| *name == s.as_ref())
                    .ok_or_else(|| unknown(s))
            })
            .collect::<Result<_, _>>()?;
        Ok(Prediction::Chart { set, shapes })
    }

    /// Frames in the track.
    pub fn len(&self) -> usize {
        match self {
            Prediction::Visemes(v) => v.len(),
            Prediction::Chart { shapes, .. } => shapes.len(),
        }
    }

    /// Whether the track has no frames.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Frame `k` of the track fitted to any length: past the end the last frame holds (a cue
    /// list sampled at frame centres keeps its last cue), and an empty track is at rest.
    fn frame(&self, k: usize) -> Frame {
        let last = self.len().saturating_sub(1);
        match self {
            Prediction::Visemes(v) => {
                Frame::Viseme(v.get(k.min(last)).copied().unwrap_or_default())
            }
            Prediction::Chart { set, shapes } => Frame::Shape(
                *set,
                shapes
                    .get(k.min(last))
                    .copied()
                    .unwrap_or_else(|| set.shape(Viseme::REST)),
            ),
        }
    }
}

/// One predicted frame.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Frame {
    Viseme(Viseme),
    Shape(VisemeSet, &'static str),
}

impl Frame {
    fn class(self) -> MouthClass {
        match self {
            Frame::Viseme(v) => v.mouth_class(),
            Frame::Shape(set, s) => set.mouth_class_of(s).expect("validated shape"),
        }
    }
}

/// Frame counts of one file or any number of files.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    /// Files counted.
    pub files: u64,
    /// Reference frames scored.
    pub frames: u64,
    /// Frames whose prediction is a 12-set viseme (the denominator of 12-set accuracy).
    pub frames12: u64,
    /// Frames where the predicted viseme equals the reference's.
    pub correct12: u64,
    /// Frames where the predicted mouth class equals the reference's.
    pub correct_class: u64,
    /// Frames whose prediction can be read in Rhubarb's chart (12-set or Rhubarb letters).
    pub frames_rhubarb: u64,
    /// Frames where the prediction and the reference are the same Rhubarb shape.
    pub correct_rhubarb: u64,
    /// Viseme changes between consecutive frames of the reference.
    pub ref_changes: u64,
    /// Shape changes between consecutive frames of the prediction.
    pub pred_changes: u64,
    /// `confusion12[reference][predicted]`, 12-set predictions only.
    pub confusion12: [[u64; NUM_VISEMES]; NUM_VISEMES],
    /// `confusion_class[reference][predicted]` over [`MouthClass::ALL`], every prediction.
    pub confusion_class: [[u64; NUM_CLASSES]; NUM_CLASSES],
}

impl Counts {
    /// Adds `other`'s counts to these.
    pub fn add(&mut self, other: &Counts) {
        self.files += other.files;
        self.frames += other.frames;
        self.frames12 += other.frames12;
        self.correct12 += other.correct12;
        self.correct_class += other.correct_class;
        self.frames_rhubarb += other.frames_rhubarb;
        self.correct_rhubarb += other.correct_rhubarb;
        self.ref_changes += other.ref_changes;
        self.pred_changes += other.pred_changes;
        add_matrix(&mut self.confusion12, &other.confusion12);
        add_matrix(&mut self.confusion_class, &other.confusion_class);
    }

    /// 12-set per-frame accuracy (`None` without 12-set predictions).
    pub fn acc12(&self) -> Option<f64> {
        ratio(self.correct12, self.frames12)
    }

    /// Mouth-class per-frame accuracy.
    pub fn acc_mouth_class(&self) -> Option<f64> {
        ratio(self.correct_class, self.frames)
    }

    /// Rhubarb-set per-frame accuracy (`score.py`'s `acc_rhubarb_set`).
    pub fn acc_rhubarb_set(&self) -> Option<f64> {
        ratio(self.correct_rhubarb, self.frames_rhubarb)
    }

    /// Prediction changes over reference changes: above 1 is "chattery", below "mumbling".
    pub fn transition_ratio(&self) -> Option<f64> {
        ratio(self.pred_changes, self.ref_changes)
    }

    /// Per-viseme recall, in [`Viseme::ALL`] order: of the reference's frames of each viseme
    /// (files with 12-set predictions), the share predicted as that viseme; `None` for a viseme
    /// the reference never shows (`score.py`'s `recall12`).
    pub fn recall12(&self) -> [Option<f64>; NUM_VISEMES] {
        diagonal_share(&self.confusion12)
    }

    /// Per-mouth-class recall, in [`MouthClass::ALL`] order, over every prediction (`score.py`'s
    /// `recall_mouth_class`).
    pub fn recall_mouth_class(&self) -> [Option<f64>; NUM_CLASSES] {
        diagonal_share(&self.confusion_class)
    }

    /// Seconds of audio scored at `fps`.
    pub fn seconds(&self, fps: u32) -> f64 {
        self.frames as f64 / f64::from(fps)
    }
}

fn add_matrix<const N: usize>(into: &mut [[u64; N]; N], from: &[[u64; N]; N]) {
    for (a, b) in into.iter_mut().zip(from) {
        for (x, y) in a.iter_mut().zip(b) {
            *x += y;
        }
    }
}

/// Each row's diagonal entry over the row's sum: the recall of a `[reference][predicted]` matrix.
fn diagonal_share<const N: usize>(matrix: &[[u64; N]; N]) -> [Option<f64>; N] {
    std::array::from_fn(|i| ratio(matrix[i][i], matrix[i].iter().sum()))
}

fn ratio(num: u64, den: u64) -> Option<f64> {
    (den > 0).then(|| num as f64 / den as f64)
}

/// Index of a mouth class in [`MouthClass::ALL`].
pub fn class_index(class: MouthClass) -> usize {
    MouthClass::ALL
        .iter()
        .position(|&c| c == class)
        .expect("every class is in ALL")
}

/// Scores one file: `predicted` is fitted to the reference's length the way `score.py`
/// samples a cue list (extra frames dropped, a short track's last frame held), then every
/// reference frame is counted.
pub fn score_tracks(reference: &[Viseme], predicted: &Prediction) -> Counts {
    let mut counts = Counts {
        files: 1,
        frames: reference.len() as u64,
        ..Counts::default()
    };
    let mut previous: Option<Frame> = None;
    for (k, &r) in reference.iter().enumerate() {
        let p = predicted.frame(k);
        count_frame(&mut counts, r, p);
        if previous.is_some_and(|q| q != p) {
            counts.pred_changes += 1;
        }
        previous = Some(p);
    }
    counts.ref_changes = reference.windows(2).filter(|w| w[0] != w[1]).count() as u64;
    counts
}

fn count_frame(counts: &mut Counts, r: Viseme, p: Frame) {
    let rhubarb = VisemeSet::Rhubarb;
    match p {
        Frame::Viseme(v) => {
            counts.frames12 += 1;
            counts.correct12 += u64::from(r == v);
            counts.confusion12[r.index()][v.index()] += 1;
            counts.frames_rhubarb += 1;
            counts.correct_rhubarb += u64::from(rhubarb.shape(r) == rhubarb.shape(v));
        }
        Frame::Shape(VisemeSet::Rhubarb, s) => {
            counts.frames_rhubarb += 1;
            counts.correct_rhubarb += u64::from(rhubarb.shape(r) == s);
        }
        Frame::Shape(..) => {}
    }
    let (rc, pc) = (class_index(r.mouth_class()), class_index(p.class()));
    counts.correct_class += u64::from(rc == pc);
    counts.confusion_class[rc][pc] += 1;
}

#[cfg(test)]
mod tests {
    use super::*;
    use Viseme::*;

    fn visemes(v: &[Viseme]) -> Prediction {
        Prediction::Visemes(v.to_vec())
    }

    #[test]
    fn frames_and_twelve_set_accuracy() {
        let c = score_tracks(&[Neutral, Ah, Ah, M], &visemes(&[Neutral, Ah, Uh, M]));
        assert_eq!((c.files, c.frames, c.frames12, c.correct12), (1, 4, 4, 3));
        assert_eq!(c.acc12(), Some(0.75));
    }

    #[test]
    fn mouth_class_counts_shapes_of_the_same_class_as_right() {
        // Ah and Uh are both open; D and S both teeth; Oh and W-Oo both round; M vs F differ.
        let c = score_tracks(&[Ah, D, Oh, M], &visemes(&[Uh, S, WOo, F]));
        assert_eq!((c.correct12, c.correct_class), (0, 3));
        assert_eq!(
            c.confusion_class[class_index(MouthClass::Closed)][class_index(MouthClass::LipTeeth)],
            1
        );
    }

    #[test]
    fn rhubarb_set_accuracy_for_both_kinds_of_prediction() {
        // Rhubarb: D and Ee are both B; Oh and R both E; L is H, Uh is C.
        let c = score_tracks(&[D, Oh, L], &visemes(&[Ee, R, Uh]));
        assert_eq!((c.frames_rhubarb, c.correct_rhubarb), (3, 2));
        let letters = Prediction::chart(VisemeSet::Rhubarb, &["B", "E", "C"]).unwrap();
        let c = score_tracks(&[D, Oh, L], &letters);
        assert_eq!(
            (c.frames_rhubarb, c.correct_rhubarb, c.correct_class),
            (3, 2, 3)
        );
        // No 12-set figures for another chart's shapes.
        assert_eq!((c.frames12, c.correct12, c.acc12()), (0, 0, None));
        assert!(c.confusion12.iter().flatten().all(|&n| n == 0));
    }

    #[test]
    fn other_charts_get_mouth_class_only() {
        let toon = Prediction::chart(VisemeSet::ToonBoom, &["C", "F"]).unwrap();
        let c = score_tracks(&[L, R], &toon);
        assert_eq!(
            (c.correct_class, c.frames_rhubarb, c.acc_rhubarb_set()),
            (2, 0, None)
        );
        assert_eq!(
            Prediction::chart(VisemeSet::Rhubarb, &["X", "Ah"]),
            Err(UnknownShape("Ah".to_string()))
        );
    }

    #[test]
    fn transitions_in_reference_and_prediction() {
        let c = score_tracks(&[M, M, Ah, Ah, M, M], &visemes(&[M, Ah, M, Ah, M, Ah]));
        assert_eq!((c.ref_changes, c.pred_changes), (2, 5));
        assert_eq!(c.transition_ratio(), Some(2.5));
        // Letters count changes of letter, so D→Ee (both B) is no change for a Rhubarb track.
        let letters = Prediction::chart(VisemeSet::Rhubarb, &["B", "B", "X"]).unwrap();
        assert_eq!(score_tracks(&[D, Ee, Neutral], &letters).pred_changes, 1);
    }

    #[test]
    fn confusion_matrix_rows_are_reference() {
        let c = score_tracks(&[Ah, Ah, S], &visemes(&[Ah, Uh, D]));
        assert_eq!(c.confusion12[Ah.index()][Ah.index()], 1);
        assert_eq!(c.confusion12[Ah.index()][Uh.index()], 1);
        assert_eq!(c.confusion12[S.index()][D.index()], 1);
        assert_eq!(c.confusion12.iter().flatten().sum::<u64>(), 3);
        assert_eq!(c.confusion_class.iter().flatten().sum::<u64>(), 3);
    }

    #[test]
    fn predictions_are_fitted_to_the_reference_length() {
        // Short: the last frame holds (and adds no change); long: the excess is dropped.
        let c = score_tracks(&[Ah, M, M, M], &visemes(&[Ah, M]));
        assert_eq!((c.frames, c.correct12, c.pred_changes), (4, 4, 1));
        let c = score_tracks(&[Ah, M], &visemes(&[Ah, M, S, S, Ah]));
        assert_eq!((c.frames, c.correct12, c.pred_changes), (2, 2, 1));
        let c = score_tracks(&[Neutral, Neutral], &visemes(&[]));
        assert_eq!(c.correct12, 2);
    }

    #[test]
    fn recall_is_per_reference_viseme_and_class() {
        // M twice (once right), F once (shown as M), Ah once (shown as Uh), no W-Oo.
        let c = score_tracks(&[M, M, F, Ah], &visemes(&[M, D, M, Uh]));
        let recall = c.recall12();
        assert_eq!(recall[M.index()], Some(0.5));
        assert_eq!(recall[F.index()], Some(0.0));
        assert_eq!(recall[Ah.index()], Some(0.0));
        assert_eq!(recall[WOo.index()], None);
        let class = c.recall_mouth_class();
        assert_eq!(class[class_index(MouthClass::Closed)], Some(0.5));
        assert_eq!(class[class_index(MouthClass::LipTeeth)], Some(0.0));
        // Uh for Ah is the right class.
        assert_eq!(class[class_index(MouthClass::Open)], Some(1.0));
        assert_eq!(class[class_index(MouthClass::Round)], None);
        // Another chart's shapes: no 12-set recall, mouth-class recall all the same.
        let letters = Prediction::chart(VisemeSet::Rhubarb, &["A", "B", "G", "C"]).unwrap();
        let c = score_tracks(&[M, M, F, Ah], &letters);
        assert!(c.recall12().iter().all(Option::is_none));
        assert_eq!(
            c.recall_mouth_class()[class_index(MouthClass::LipTeeth)],
            Some(1.0)
        );
    }

    #[test]
    fn counts_add_up() {
        let a = score_tracks(&[Ah, M], &visemes(&[Ah, Ah]));
        let b = score_tracks(&[S, S, S], &visemes(&[S, S, D]));
        let mut total = Counts::default();
        total.add(&a);
        total.add(&b);
        assert_eq!((total.files, total.frames, total.correct12), (2, 5, 3));
        assert_eq!((total.ref_changes, total.pred_changes), (1, 1));
        assert_eq!(total.confusion12[M.index()][Ah.index()], 1);
        // D and S are both teeth, so only M→Ah is a mouth-class error.
        assert_eq!(total.acc_mouth_class(), Some(4.0 / 5.0));
    }
}
