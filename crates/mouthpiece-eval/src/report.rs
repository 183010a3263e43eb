//! Sums over files and speakers, the text report, the JSON report and confusion heat maps.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use mouthpiece_plot::{write_heat_map, PlotError};

use mouthpiece_core::{MouthClass, Viseme, NUM_VISEMES};
use serde_json::{json, Value};

use crate::score::Counts;
use crate::{EvalReport, FileEval, Outcome, System};

/// Writes the 12-set confusion heat map of `counts` to `path` (PNG).
pub fn write_confusion12(path: &Path, title: &str, counts: &Counts) -> Result<(), PlotError> {
    let names: Vec<&str> = Viseme::ALL.iter().map(|v| v.name()).collect();
    write_heat_map(path, title, &names, &counts.confusion12)
}

/// Writes the mouth-class confusion heat map of `counts` to `path` (PNG).
pub fn write_confusion_class(path: &Path, title: &str, counts: &Counts) -> Result<(), PlotError> {
    let names: Vec<&str> = MouthClass::ALL.iter().map(|c| c.name()).collect();
    write_heat_map(path, title, &names, &counts.confusion_class)
}

/// One system's outcomes summed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Totals {
    /// Every scored file.
    pub overall: Counts,
    /// Scored files by speaker.
    pub speakers: BTreeMap<String, Counts>,
    /// Files the system had no output for.
    pub missing: Vec<PathBuf>,
    /// Files whose output failed, with the reason.
    pub failed: Vec<(PathBuf, String)>,
}

impl EvalReport {
    /// The sums of system `index` (an index into [`EvalReport::systems`]).
    pub fn totals(&self, index: usize) -> Totals {
        let mut totals = Totals::default();
        for file in &self.files {
            match &file.outcomes[index] {
                Outcome::Scored(c) => {
                    totals.overall.add(c);
                    totals
                        .speakers
                        .entry(file.speaker.clone())
                        .or_default()
                        .add(c);
                }
                Outcome::Missing => totals.missing.push(file.rel.clone()),
                Outcome::Failed(why) => totals.failed.push((file.rel.clone(), why.clone())),
            }
        }
        totals
    }

    /// Whether any file failed: a label file or any system's output.
    pub fn has_failures(&self) -> bool {
        !self.failed.is_empty()
            || self
                .files
                .iter()
                .any(|f| f.outcomes.iter().any(|o| matches!(o, Outcome::Failed(_))))
    }

    /// Files and frames per speaker, with the speaker's gender where known.
    fn speaker_rows(&self) -> BTreeMap<&str, (Option<char>, usize, usize)> {
        let mut rows: BTreeMap<&str, (Option<char>, usize, usize)> = BTreeMap::new();
        for f in &self.files {
            let row = rows.entry(&f.speaker).or_insert((f.gender, 0, 0));
            row.1 += 1;
            row.2 += f.frames;
        }
        rows
    }

    /// Column-group names: `mouthpiece`, then `compare1`, `compare2`, … for cue folders.
    fn system_labels(&self) -> Vec<String> {
        let mut n = 0;
        self.systems
            .iter()
            .map(|s| match s {
                System::Engine => s.name(),
                System::CueFiles(_) => {
                    n += 1;
                    format!("compare{n}")
                }
            })
            .collect()
    }

    /// The text report: what was scored, the table, the confusion matrices and the problems.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        self.write_header(&mut out);
        self.write_table(&mut out);
        self.write_recall(&mut out);
        for (i, label) in self.system_labels().iter().enumerate() {
            let totals = self.totals(i);
            out.push('\n');
            out.push_str(&confusion_text(label, &totals.overall));
        }
        self.write_problems(&mut out);
        // Column padding leaves trailing blanks on header lines.
        out.lines()
            .map(|l| l.trim_end().to_string() + "\n")
            .collect()
    }

    fn write_header(&self, out: &mut String) {
        let frames: usize = self.files.iter().map(|f| f.frames).sum();
        let _ = writeln!(
            out,
            "{} files, {frames} frames at {} fps, reference: rule animator ({} style)",
            self.files.len(),
            self.fps,
            self.style.id()
        );
        if !self.skipped.is_empty() || !self.failed.is_empty() {
            let _ = writeln!(
                out,
                "skipped: {} audio files without labels, {} files whose labels failed",
                self.skipped.len(),
                self.failed.len()
            );
        }
        for (label, system) in self.system_labels().iter().zip(&self.systems) {
            if let System::CueFiles(dir) = system {
                let _ = writeln!(out, "{label}: cue files in {}", dir.display());
            }
        }
    }

    fn write_table(&self, out: &mut String) {
        let labels = self.system_labels();
        let totals: Vec<Totals> = (0..self.systems.len()).map(|i| self.totals(i)).collect();
        let _ = write!(out, "\n{:<12}{:>6}{:>9}", "", "", "");
        for label in &labels {
            let _ = write!(out, " | {label:<28}");
        }
        let _ = write!(out, "\n{:<12}{:>6}{:>9}", "speaker", "files", "frames");
        for _ in &labels {
            let _ = write!(
                out,
                " | {:>6} {:>6} {:>7} {:>6}",
                "acc12", "mouth", "rh-set", "trans"
            );
        }
        out.push('\n');
        let all_frames: usize = self.files.iter().map(|f| f.frames).sum();
        let overall: Vec<&Counts> = totals.iter().map(|t| &t.overall).collect();
        table_row(out, "overall", self.files.len(), all_frames, &overall);
        for (speaker, (gender, files, frames)) in self.speaker_rows() {
            let name = match gender {
                Some(g) => format!("{speaker} ({g})"),
                None => speaker.to_string(),
            };
            let counts: Vec<&Counts> = totals
                .iter()
                .map(|t| t.speakers.get(speaker).unwrap_or(&EMPTY))
                .collect();
            table_row(out, &name, files, frames, &counts);
        }
        for (label, t) in labels.iter().zip(&totals) {
            if !t.missing.is_empty() || !t.failed.is_empty() {
                let _ = writeln!(
                    out,
                    "{label}: scored on {} files ({} without output, {} failed)",
                    t.overall.files,
                    t.missing.len(),
                    t.failed.len()
                );
            }
        }
    }

    /// Per-viseme and per-class recall of every system, the visemes viewers miss first on top.
    fn write_recall(&self, out: &mut String) {
        let labels = self.system_labels();
        let counts: Vec<Counts> = (0..self.systems.len())
            .map(|i| self.totals(i).overall)
            .collect();
        let _ = write!(
            out,
            "\nrecall: % of the reference's frames of each viseme (class) shown as it\n{:<16}",
            "viseme (class)"
        );
        for label in &labels {
            let _ = write!(out, " {label:>11}");
        }
        out.push('\n');
        // Other charts' shapes have mouth classes only.
        let twelve_set = counts.iter().any(|c| c.frames12 > 0);
        let visemes: &[Viseme] = if twelve_set { &RECALL_ORDER } else { &[] };
        for &v in visemes {
            let name = format!("{} ({})", v.name(), v.mouth_class().name());
            let cells: Vec<Option<f64>> = counts.iter().map(|c| c.recall12()[v.index()]).collect();
            recall_row(out, &name, &cells);
        }
        for (i, class) in MouthClass::ALL.iter().enumerate() {
            let cells: Vec<Option<f64>> =
                counts.iter().map(|c| c.recall_mouth_class()[i]).collect();
            recall_row(out, &format!("class {}", class.name()), &cells);
        }
    }

    fn write_problems(&self, out: &mut String) {
        let labels = self.system_labels();
        let mut lines: Vec<String> = self
            .failed
            .iter()
            .map(|f| format!("failed: {}", f.reason))
            .collect();
        for (i, label) in labels.iter().enumerate() {
            for (_, why) in self.totals(i).failed {
                lines.push(format!("failed ({label}): {why}"));
            }
        }
        lines.extend(
            self.files
                .iter()
                .flat_map(|f| f.warnings.iter().map(|w| format!("warning: {w}"))),
        );
        if !lines.is_empty() {
            out.push('\n');
            for line in lines {
                let _ = writeln!(out, "{line}");
            }
        }
    }

    /// The machine-readable report: figures named as `score.py --json` names them, the raw
    /// counts, per-speaker and per-file figures, and every problem.
    pub fn to_json(&self) -> Value {
        let labels = self.system_labels();
        let systems: Vec<Value> = (0..self.systems.len())
            .map(|i| system_json(&labels[i], &self.systems[i], &self.totals(i), self.fps))
            .collect();
        let skipped: Vec<Value> = self
            .skipped
            .iter()
            .map(|s| json!({"path": s.path, "reason": s.reason}))
            .collect();
        let failed: Vec<Value> = self
            .failed
            .iter()
            .map(|s| json!({"path": s.path, "reason": s.reason}))
            .collect();
        let files: Vec<Value> = self
            .files
            .iter()
            .map(|f| file_json(f, &labels, self.fps))
            .collect();
        json!({
            "fps": self.fps,
            "style": self.style.id(),
            "files": self.files.len(),
            "frames": self.files.iter().map(|f| f.frames).sum::<usize>(),
            "skipped": skipped,
            "failed": failed,
            "systems": systems,
            "per_file": files,
        })
    }
}

static EMPTY: Counts = Counts {
    files: 0,
    frames: 0,
    frames12: 0,
    correct12: 0,
    correct_class: 0,
    frames_rhubarb: 0,
    correct_rhubarb: 0,
    ref_changes: 0,
    pred_changes: 0,
    confusion12: [[0; 12]; 12],
    confusion_class: [[0; 6]; 6],
};

fn pct(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{:.1}%", 100.0 * x))
}

/// The recall table's order: first the visemes whose misses a viewer notices first (issue 14),
/// closed lips (B, M, P), lip-teeth (F, V) and the rounded W-Oo; then the others in model order.
const RECALL_ORDER: [Viseme; NUM_VISEMES] = {
    use Viseme::*;
    [M, F, WOo, Neutral, Ah, D, Ee, L, Oh, R, S, Uh]
};

fn recall_row(out: &mut String, name: &str, cells: &[Option<f64>]) {
    let _ = write!(out, "{name:<16}");
    for &cell in cells {
        let _ = write!(out, " {:>11}", pct(cell));
    }
    out.push('\n');
}

fn table_row(out: &mut String, name: &str, files: usize, frames: usize, counts: &[&Counts]) {
    let _ = write!(out, "{name:<12}{files:>6}{frames:>9}");
    for c in counts {
        let trans = c
            .transition_ratio()
            .map_or("-".into(), |r| format!("{r:.2}"));
        let _ = write!(
            out,
            " | {:>6} {:>6} {:>7} {:>6}",
            pct(c.acc12()),
            pct(c.acc_mouth_class()),
            pct(c.acc_rhubarb_set()),
            trans
        );
    }
    out.push('\n');
}

/// Row-normalised confusion matrices of one system as text (12-set when it has 12-set frames,
/// and mouth classes): rows are the reference, columns the prediction, in percent of the row.
pub fn confusion_text(label: &str, counts: &Counts) -> String {
    let mut out = String::new();
    if counts.frames12 > 0 {
        let names: Vec<&str> = Viseme::ALL.iter().map(|v| v.name()).collect();
        let rows: Vec<&[u64]> = counts.confusion12.iter().map(|r| r.as_slice()).collect();
        let _ = writeln!(out, "{label}: 12-set confusion (rows: reference, % of row)");
        out.push_str(&matrix_text(&names, &rows));
    }
    let names: Vec<&str> = MouthClass::ALL.iter().map(|c| c.name()).collect();
    let rows: Vec<&[u64]> = counts
        .confusion_class
        .iter()
        .map(|r| r.as_slice())
        .collect();
    let _ = writeln!(
        out,
        "{label}: mouth-class confusion (rows: reference, % of row)"
    );
    out.push_str(&matrix_text(&names, &rows));
    out
}

fn matrix_text(names: &[&str], rows: &[&[u64]]) -> String {
    let mut out = format!("{:<9}", "");
    for n in names {
        let _ = write!(out, "{n:>9}");
    }
    let _ = writeln!(out, "{:>9}", "frames");
    for (name, row) in names.iter().zip(rows) {
        let total: u64 = row.iter().sum();
        let _ = write!(out, "{name:<9}");
        for &n in row.iter() {
            let cell = if total == 0 {
                "-".into()
            } else {
                format!("{:.1}", 100.0 * n as f64 / total as f64)
            };
            let _ = write!(out, "{cell:>9}");
        }
        let _ = writeln!(out, "{total:>9}");
    }
    out
}

/// `score.py --json`'s figures for `counts`, plus the counts themselves.
pub fn figures_json(counts: &Counts, fps: u32) -> Value {
    let seconds = counts.seconds(fps);
    let per_s = |n: u64| (seconds > 0.0).then(|| n as f64 / seconds);
    json!({
        "files": counts.files,
        "frames": counts.frames,
        "acc12": counts.acc12(),
        "acc_rhubarb_set": counts.acc_rhubarb_set(),
        "acc_mouth_class": counts.acc_mouth_class(),
        "transition_ratio": counts.transition_ratio(),
        "gt_changes_per_s": per_s(counts.ref_changes),
        "pred_changes_per_s": per_s(counts.pred_changes),
        "recall12": recall12_json(counts),
        "recall_mouth_class": recall_class_json(counts),
        "counts": counts,
    })
}

/// `score.py`'s `recall12`: viseme name to recall, for the visemes the reference shows; `null`
/// without 12-set predictions.
fn recall12_json(counts: &Counts) -> Value {
    let recall: serde_json::Map<String, Value> = Viseme::ALL
        .iter()
        .zip(counts.recall12())
        .filter_map(|(v, r)| Some((v.name().to_string(), r?.into())))
        .collect();
    match recall.is_empty() {
        true => Value::Null,
        false => recall.into(),
    }
}

/// `score.py`'s `recall_mouth_class`: class name to recall, for the classes the reference shows.
fn recall_class_json(counts: &Counts) -> Value {
    MouthClass::ALL
        .iter()
        .zip(counts.recall_mouth_class())
        .filter_map(|(c, r)| Some((c.name().to_string(), r?.into())))
        .collect::<serde_json::Map<String, Value>>()
        .into()
}

fn system_json(label: &str, system: &System, totals: &Totals, fps: u32) -> Value {
    let speakers: serde_json::Map<String, Value> = totals
        .speakers
        .iter()
        .map(|(s, c)| (s.clone(), figures_json(c, fps)))
        .collect();
    let failed: Vec<Value> = totals
        .failed
        .iter()
        .map(|(rel, why)| json!({"rel": rel, "reason": why}))
        .collect();
    json!({
        "label": label,
        "system": match system {
            System::Engine => Value::from("engine"),
            System::CueFiles(dir) => json!({"cue_files": dir}),
        },
        "overall": figures_json(&totals.overall, fps),
        "speakers": speakers,
        "missing": totals.missing,
        "failed": failed,
    })
}

fn file_json(file: &FileEval, labels: &[String], fps: u32) -> Value {
    let outcomes: serde_json::Map<String, Value> = labels
        .iter()
        .zip(&file.outcomes)
        .map(|(label, o)| {
            let v = match o {
                Outcome::Scored(c) => json!({
                    "acc12": c.acc12(),
                    "acc_mouth_class": c.acc_mouth_class(),
                    "acc_rhubarb_set": c.acc_rhubarb_set(),
                    "transition_ratio": c.transition_ratio(),
                    "pred_changes_per_s": (c.frames > 0).then(|| c.pred_changes as f64 / c.seconds(fps)),
                }),
                Outcome::Missing => json!("missing"),
                Outcome::Failed(why) => json!({"failed": why}),
            };
            (label.clone(), v)
        })
        .collect();
    json!({
        "rel": file.rel,
        "speaker": file.speaker,
        "gender": file.gender.map(String::from),
        "frames": file.frames,
        "systems": outcomes,
        "warnings": file.warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_recall_table_lists_every_viseme_once() {
        let mut order = RECALL_ORDER;
        order.sort();
        assert_eq!(order, Viseme::ALL);
    }
}
