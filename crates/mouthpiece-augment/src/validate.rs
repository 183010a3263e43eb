//! How far a transferred track can be trusted: scored against the target's own reference.
//!
//! Where every recording has its own labels (VCC2016's forced-aligned phones), a transferred
//! track can be compared frame by frame with the track the rule animator makes from the
//! target's own phones. Agreement is the share of frames with the same viseme (12-set) and the
//! same mouth class, over the frames both tracks have. The linear warp (the reference track
//! stretched uniformly to the target's length) is scored alongside as the baseline DTW must
//! beat. Figures are grouped by same vs cross gender and per (reference, target) speaker pair;
//! rejected pairs are counted by reason, and, when they were aligned anyway, scored separately
//! so the bounds can be judged.

use std::collections::BTreeMap;

use mouthpiece_core::animator::VisemeTrack;
use mouthpiece_core::Viseme;
use mouthpiece_io::corpus::CorpusItem;

use crate::error::AugmentError;
use crate::pipeline::{Outcome, PairResult};
use crate::transfer::{linear_warp, transfer_track};

/// Frame counts of agreement.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Agreement {
    /// Frames compared.
    pub frames: usize,
    /// Of them, with the same 12-set viseme.
    pub same_viseme: usize,
    /// Of them, with the same mouth class.
    pub same_mouth: usize,
}

impl Agreement {
    /// Compares two tracks over the frames both have.
    pub fn of(a: &[Viseme], b: &[Viseme]) -> Agreement {
        let mut out = Agreement::default();
        for (x, y) in a.iter().zip(b) {
            out.frames += 1;
            out.same_viseme += usize::from(x == y);
            out.same_mouth += usize::from(x.mouth_class() == y.mouth_class());
        }
        out
    }

    /// Adds `other`'s counts.
    pub fn add(&mut self, other: Agreement) {
        self.frames += other.frames;
        self.same_viseme += other.same_viseme;
        self.same_mouth += other.same_mouth;
    }

    /// Share of frames with the same 12-set viseme (NaN without frames).
    pub fn viseme_rate(&self) -> f64 {
        self.same_viseme as f64 / self.frames as f64
    }

    /// Share of frames with the same mouth class (NaN without frames).
    pub fn mouth_rate(&self) -> f64 {
        self.same_mouth as f64 / self.frames as f64
    }
}

/// Figures for a group of pairs.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Group {
    /// Pairs in the group.
    pub pairs: usize,
    /// Of them, accepted.
    pub accepted: usize,
    /// Rejected pairs by reason kind.
    pub rejected: BTreeMap<String, usize>,
    /// Accepted pairs, DTW transfer.
    pub dtw: Agreement,
    /// Accepted pairs, linear warp.
    pub linear: Agreement,
    /// Rejected pairs that were aligned anyway, DTW transfer.
    pub rejected_dtw: Agreement,
    /// Every aligned pair, accepted or not: DTW and linear (compares alignment settings
    /// independently of the bounds).
    pub aligned_dtw: Agreement,
    /// Every aligned pair, linear warp.
    pub aligned_linear: Agreement,
}

impl Group {
    /// Share of the pairs rejected (NaN without pairs).
    pub fn rejection_rate(&self) -> f64 {
        (self.pairs - self.accepted) as f64 / self.pairs as f64
    }
}

/// One pair's scores.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct PairScore {
    /// The DTW transfer's agreement with the target's own track.
    pub dtw: Agreement,
    /// The linear warp's agreement with the target's own track.
    pub linear: Agreement,
}

/// The whole validation.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Validation {
    /// All pairs.
    pub all: Group,
    /// Pairs of the same gender.
    pub same_gender: Group,
    /// Pairs of different genders.
    pub cross_gender: Group,
    /// Keyed `REF->TARGET` by speaker.
    pub per_speaker_pair: BTreeMap<String, Group>,
    /// Accepted and rejected pairs with an alignment, by gender match and normalised-cost bin
    /// (upper edge, e.g. `same <=5.0`):
    /// how agreement falls as cost rises, which is what the cost bound is chosen from.
    pub by_cost: BTreeMap<String, Group>,
    /// The same by duration-ratio bin (upper edge, e.g. `same <=1.20`): what the duration bound
    /// is chosen from.
    pub by_duration_ratio: BTreeMap<String, Group>,
    /// Per pair, in `outcome.pairs` order (`None` when it could not be scored).
    #[serde(skip)]
    pub scores: Vec<Option<PairScore>>,
}

/// Scores every pair of `outcome` against the target's own track in `own[target]`.
pub fn validate(
    items: &[CorpusItem],
    outcome: &Outcome,
    own: &[Option<Result<VisemeTrack, AugmentError>>],
    min_run: usize,
) -> Validation {
    let mut v = Validation::default();
    for r in &outcome.pairs {
        let score = score_pair(r, outcome, own, min_run);
        v.scores.push(score);
        let (a, b) = (&items[r.pair.reference], &items[r.pair.target]);
        let key = format!("{}->{}", a.speaker, b.speaker);
        let gender_group = if r.pair.same_gender {
            &mut v.same_gender
        } else {
            &mut v.cross_gender
        };
        for g in [
            &mut v.all,
            gender_group,
            v.per_speaker_pair.entry(key).or_default(),
        ] {
            tally(g, r, score);
        }
        if let Some(cost) = r.cost.filter(|_| score.is_some()) {
            let gender = if r.pair.same_gender { "same" } else { "cross" };
            let bin = format!("{gender} {}", cost_bin(cost));
            tally(v.by_cost.entry(bin).or_default(), r, score);
            let bin = format!("{gender} {}", ratio_bin(r.duration_ratio));
            tally(v.by_duration_ratio.entry(bin).or_default(), r, score);
        }
    }
    v
}

/// Half-unit bins of normalised cost, labelled by upper edge (`≤3.5`), `>8` above.
fn cost_bin(cost: f64) -> String {
    let edge = (cost * 2.0).ceil() / 2.0;
    if edge > 8.0 {
        ">8.0".into()
    } else {
        format!("<={edge:.1}")
    }
}

/// Duration-ratio bins of 0.1, labelled by upper edge, `>1.6` above.
fn ratio_bin(ratio: f64) -> String {
    let edge = (ratio * 10.0 - 1e-9).ceil() / 10.0;
    if edge > 1.6 {
        ">1.6".into()
    } else {
        format!("<={:.1}", edge.max(1.0))
    }
}

fn tally(g: &mut Group, r: &PairResult, score: Option<PairScore>) {
    g.pairs += 1;
    if let Some(s) = score {
        g.aligned_dtw.add(s.dtw);
        g.aligned_linear.add(s.linear);
    }
    match &r.rejection {
        None => {
            g.accepted += 1;
            if let Some(s) = score {
                g.dtw.add(s.dtw);
                g.linear.add(s.linear);
            }
        }
        Some(why) => {
            *g.rejected.entry(why.kind().to_string()).or_default() += 1;
            if let Some(s) = score {
                g.rejected_dtw.add(s.dtw);
            }
        }
    }
}

fn score_pair(
    r: &PairResult,
    outcome: &Outcome,
    own: &[Option<Result<VisemeTrack, AugmentError>>],
    min_run: usize,
) -> Option<PairScore> {
    let track = r.track.as_ref()?;
    let own = own[r.pair.target].as_ref()?.as_ref().ok()?;
    let reference = outcome.references[r.pair.reference]
        .as_ref()?
        .as_ref()
        .ok()?;
    let linear = transfer_track(
        reference,
        &linear_warp(r.steps.0, r.steps.1),
        r.target_frames,
        min_run,
    );
    Some(PairScore {
        dtw: Agreement::of(&track.frames, &own.frames),
        linear: Agreement::of(&linear.frames, &own.frames),
    })
}

fn pct(num: usize, den: usize) -> String {
    if den == 0 {
        "–".into()
    } else {
        format!("{:.1}%", 100.0 * num as f64 / den as f64)
    }
}

fn group_row(name: &str, g: &Group) -> String {
    let rejected: Vec<String> = g.rejected.iter().map(|(k, n)| format!("{k} {n}")).collect();
    format!(
        "| {name} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
        g.pairs,
        pct(g.pairs - g.accepted, g.pairs),
        if rejected.is_empty() {
            "–".into()
        } else {
            rejected.join(", ")
        },
        pct(g.dtw.same_viseme, g.dtw.frames),
        pct(g.dtw.same_mouth, g.dtw.frames),
        pct(g.linear.same_viseme, g.linear.frames),
        pct(g.linear.same_mouth, g.linear.frames),
        pct(g.aligned_dtw.same_viseme, g.aligned_dtw.frames),
        pct(g.aligned_linear.same_viseme, g.aligned_linear.frames),
    )
}

impl Validation {
    /// The figures as Markdown tables (groups, speaker pairs, cost bins).
    pub fn markdown(&self) -> String {
        let header = "| pairs | n | rejected | reasons | DTW 12-set | DTW mouth | linear 12-set | \
                      linear mouth | all aligned: DTW 12-set | linear 12-set |\n\
                      |---|---|---|---|---|---|---|---|---|---|";
        let mut out = vec![header.to_string()];
        out.push(group_row("all", &self.all));
        out.push(group_row("same gender", &self.same_gender));
        out.push(group_row("cross gender", &self.cross_gender));
        out.push(String::new());
        out.push(header.replace("| pairs |", "| speaker pair |"));
        for (k, g) in &self.per_speaker_pair {
            out.push(group_row(k, g));
        }
        out.push(String::new());
        out.push(
            "| normalised cost / duration ratio | pairs | accepted | DTW 12-set (accepted) | DTW 12-set (rejected) |\n\
             |---|---|---|---|---|"
                .into(),
        );
        let bins = self.by_cost.iter().chain(&self.by_duration_ratio);
        for (bin, g) in bins {
            out.push(format!(
                "| {bin} | {} | {} | {} | {} |",
                g.pairs,
                g.accepted,
                pct(g.dtw.same_viseme, g.dtw.frames),
                pct(g.rejected_dtw.same_viseme, g.rejected_dtw.frames)
            ));
        }
        out.join("\n") + "\n"
    }
}
