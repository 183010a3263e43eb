//! Writing a run: label files a corpus scan reads back, links to the audio, and the report.
//!
//! Layout under the output folder, mirroring the corpus (`<rel>` is the corpus-relative path
//! without extension, e.g. `train/TF1/100001`):
//!
//! - `<rel>.tsv`: the transferred track as a Rhubarb TSV file in 12-set names (`Neutral`,
//!   `Ah`, … `W-Oo`), which `mouthpiece_io::corpus` reads as labels.
//! - `<rel>.<audio ext>`: a symbolic link to the corpus audio (no copy).
//! - with `--include-references`, the same two files for each reference recording, its own
//!   track written out, so the folder alone is a training set.
//! - `speakers.tsv`: speaker and gender of every written item, so a scan of the folder knows
//!   the genders.
//! - `augment-report.tsv`: one line per planned pair (see [`REPORT_HEADER`]).
//!
//! Nothing that exists is replaced unless `force` is set.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use mouthpiece_core::animator::VisemeTrack;
use mouthpiece_io::corpus::CorpusItem;
use mouthpiece_io::cues::{write_cues, CueFormat, CueTrack, WriteOptions};

use crate::pipeline::{Outcome, PairResult};
use crate::plan::rel_key;
use crate::validate::Validation;

/// Columns of `augment-report.tsv`.
pub const REPORT_HEADER: &str = "reference\ttarget\tsame_gender\treference_s\ttarget_s\t\
duration_ratio\tnormalised_cost\tband_frames\tstatus\treason\twritten\tagreement_viseme\t\
agreement_mouth\tlinear_viseme\tlinear_mouth";

/// For each target, the accepted pair with the lowest cost: the track that gets written.
pub fn chosen_pairs(outcome: &Outcome) -> BTreeMap<usize, usize> {
    let mut best: BTreeMap<usize, usize> = BTreeMap::new();
    for (k, r) in outcome.pairs.iter().enumerate() {
        if !r.accepted() || r.track.is_none() {
            continue;
        }
        let cost = |k: usize| outcome.pairs[k].cost.unwrap_or(f64::INFINITY);
        let e = best.entry(r.pair.target).or_insert(k);
        if cost(k) < cost(*e) {
            *e = k;
        }
    }
    best
}

/// One label file to write: an item and its track.
#[derive(Clone, Copy, Debug)]
pub struct LabelFile<'a> {
    /// The corpus item's index.
    pub item: usize,
    /// Its transferred track.
    pub track: &'a VisemeTrack,
    /// The audio's duration: the last cue runs to it.
    pub duration_s: f64,
}

/// The chosen pairs' tracks, plus (with `include_references`) each reference's own track, so
/// the output folder alone is a training set of references and augmented recordings.
pub fn label_files<'a>(
    outcome: &'a Outcome,
    chosen: &BTreeMap<usize, usize>,
    include_references: bool,
) -> Vec<LabelFile<'a>> {
    let mut files: BTreeMap<usize, LabelFile<'a>> = BTreeMap::new();
    for (&target, &k) in chosen {
        let r = &outcome.pairs[k];
        if let Some(track) = &r.track {
            files.insert(
                target,
                LabelFile {
                    item: target,
                    track,
                    duration_s: r.target_s,
                },
            );
        }
    }
    if include_references {
        for (item, track) in outcome.references.iter().enumerate() {
            let recording = outcome.recordings[item]
                .as_ref()
                .and_then(|r| r.as_ref().ok());
            if let (Some(Ok(track)), Some(rec)) = (track, recording) {
                files.entry(item).or_insert(LabelFile {
                    item,
                    track,
                    duration_s: rec.duration_s,
                });
            }
        }
    }
    files.into_values().collect()
}

/// The files written for one item.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlannedFile {
    /// The corpus item's index.
    pub item: usize,
    /// The label file written.
    pub label: PathBuf,
    /// The link to the audio, beside the label file.
    pub link: PathBuf,
    /// The audio it links to.
    pub audio: PathBuf,
}

/// Where the label file and audio link of each of `files` go.
pub fn planned_files(
    dir: &Path,
    items: &[CorpusItem],
    files: &[LabelFile<'_>],
) -> Vec<PlannedFile> {
    files
        .iter()
        .map(|f| {
            let item = &items[f.item];
            let ext = item
                .audio
                .extension()
                .map(|e| e.to_string_lossy().into_owned())
                .unwrap_or_else(|| "wav".into());
            PlannedFile {
                item: f.item,
                label: item.path_in(dir, "tsv"),
                link: item.path_in(dir, &ext),
                audio: item.audio.clone(),
            }
        })
        .collect()
}

/// Paths among `paths` that already exist (links included, even broken ones).
pub fn existing<'a>(paths: impl IntoIterator<Item = &'a Path>) -> Vec<PathBuf> {
    paths
        .into_iter()
        .filter(|p| std::fs::symlink_metadata(p).is_ok())
        .map(Path::to_path_buf)
        .collect()
}

/// A track as a Rhubarb TSV in 12-set names, lasting `duration_s` (the audio's length).
pub fn track_tsv(track: &VisemeTrack, duration_s: f64) -> Result<Vec<u8>, std::io::Error> {
    let names: Vec<&str> = track.frames.iter().map(|v| v.name()).collect();
    let mut cues = CueTrack::from_frame_shapes("", &names, f64::from(track.fps));
    // The last frame runs to the end of the audio, as in the corpus's own reference tracks.
    if duration_s > cues.duration {
        cues.duration = duration_s;
        if let Some(last) = cues.cues.last_mut() {
            last.end = duration_s;
        }
    }
    let opts = WriteOptions {
        rest_shape: "Neutral",
        ..WriteOptions::default()
    };
    let mut buf = Vec::new();
    write_cues(&cues, CueFormat::Tsv, &opts, &mut buf).map_err(std::io::Error::other)?;
    Ok(buf)
}

/// Writes `bytes` to a new file at `path`; what is there is replaced only with `force`.
pub fn replace_file(path: &Path, bytes: &[u8], force: bool) -> std::io::Result<()> {
    if force && std::fs::symlink_metadata(path).is_ok() {
        std::fs::remove_file(path)?;
    }
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)?;
    f.write_all(bytes)
}

/// Links `link` to the audio at `target` (a copy where there are no symbolic links),
/// replacing what is there only with `force`.
pub fn link_audio(link: &Path, target: &Path, force: bool) -> std::io::Result<()> {
    let absolute = std::fs::canonicalize(target)?;
    if force && std::fs::symlink_metadata(link).is_ok() {
        std::fs::remove_file(link)?;
    }
    #[cfg(unix)]
    return std::os::unix::fs::symlink(absolute, link);
    #[cfg(not(unix))]
    return std::fs::copy(absolute, link).map(|_| ());
}

/// Writes `files` (label file and audio link each) and `speakers.tsv`; returns the label files.
pub fn write_labels(
    dir: &Path,
    items: &[CorpusItem],
    files: &[LabelFile<'_>],
    force: bool,
) -> std::io::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let mut speakers: BTreeMap<String, char> = BTreeMap::new();
    for (f, planned) in files.iter().zip(planned_files(dir, items, files)) {
        if let Some(parent) = planned.label.parent() {
            std::fs::create_dir_all(parent)?;
        }
        replace_file(&planned.label, &track_tsv(f.track, f.duration_s)?, force)?;
        link_audio(&planned.link, &planned.audio, force)?;
        let item = &items[f.item];
        if let Some(g) = item.gender {
            speakers.insert(item.speaker.clone(), g);
        }
        written.push(planned.label);
    }
    let table: String = std::iter::once("speaker\tgender\n".to_string())
        .chain(speakers.iter().map(|(s, g)| format!("{s}\t{g}\n")))
        .collect();
    if !speakers.is_empty() {
        replace_file(&dir.join("speakers.tsv"), table.as_bytes(), force)?;
    }
    Ok(written)
}

fn fmt_rate(num: usize, den: usize) -> String {
    if den == 0 {
        String::new()
    } else {
        format!("{:.4}", num as f64 / den as f64)
    }
}

/// One report line.
fn report_line(
    items: &[CorpusItem],
    r: &PairResult,
    written: bool,
    score: Option<&crate::validate::PairScore>,
) -> String {
    let opt = |v: Option<f64>| v.map(|v| format!("{v:.4}")).unwrap_or_default();
    let (status, reason) = match &r.rejection {
        None => ("accepted", String::new()),
        Some(why) => ("rejected", format!("{}: {why}", why.kind())),
    };
    let scores = match score {
        Some(s) => [
            fmt_rate(s.dtw.same_viseme, s.dtw.frames),
            fmt_rate(s.dtw.same_mouth, s.dtw.frames),
            fmt_rate(s.linear.same_viseme, s.linear.frames),
            fmt_rate(s.linear.same_mouth, s.linear.frames),
        ]
        .join("\t"),
        None => "\t\t\t".into(),
    };
    format!(
        "{}\t{}\t{}\t{:.3}\t{:.3}\t{:.4}\t{}\t{}\t{status}\t{}\t{}\t{scores}",
        rel_key(&items[r.pair.reference].rel),
        rel_key(&items[r.pair.target].rel),
        if r.pair.same_gender { "yes" } else { "no" },
        r.reference_s,
        r.target_s,
        r.duration_ratio,
        opt(r.cost),
        r.half_width.map(|w| w.to_string()).unwrap_or_default(),
        reason.replace(['\t', '\n'], " "),
        if written { "yes" } else { "no" },
    )
}

/// `augment-report.tsv` as text.
pub fn report_tsv(
    items: &[CorpusItem],
    outcome: &Outcome,
    chosen: &BTreeMap<usize, usize>,
    validation: Option<&Validation>,
) -> String {
    let written: std::collections::BTreeSet<usize> = chosen.values().copied().collect();
    let mut out = String::from(REPORT_HEADER);
    out.push('\n');
    for (k, r) in outcome.pairs.iter().enumerate() {
        let score = validation
            .and_then(|v| v.scores.get(k))
            .and_then(Option::as_ref);
        out.push_str(&report_line(items, r, written.contains(&k), score));
        out.push('\n');
    }
    out
}

/// Writes `name` under `dir` (refusing to replace it without `force`).
pub fn write_text(dir: &Path, name: &str, text: &str, force: bool) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let path = dir.join(name);
    replace_file(&path, text.as_bytes(), force)?;
    Ok(path)
}

/// The run as JSON: settings, counts, every pair and (when validating) the validation.
pub fn report_json(
    items: &[CorpusItem],
    outcome: &Outcome,
    chosen: &BTreeMap<usize, usize>,
    config: &crate::pipeline::AugmentConfig,
    validation: Option<&Validation>,
) -> serde_json::Value {
    let mut reasons: BTreeMap<&str, usize> = BTreeMap::new();
    for r in &outcome.pairs {
        if let Some(why) = &r.rejection {
            *reasons.entry(why.kind()).or_default() += 1;
        }
    }
    let written: std::collections::BTreeSet<usize> = chosen.values().copied().collect();
    let pairs: Vec<serde_json::Value> = outcome
        .pairs
        .iter()
        .enumerate()
        .map(|(k, r)| {
            serde_json::json!({
                "reference": rel_key(&items[r.pair.reference].rel),
                "target": rel_key(&items[r.pair.target].rel),
                "same_gender": r.pair.same_gender,
                "reference_s": r.reference_s,
                "target_s": r.target_s,
                "duration_ratio": finite(r.duration_ratio),
                "normalised_cost": r.cost,
                "band_frames": r.half_width,
                "accepted": r.accepted(),
                "reason": r.rejection.as_ref().map(|w| w.kind()),
                "detail": r.rejection.as_ref().map(|w| w.to_string()),
                "written": written.contains(&k),
                "score": validation.and_then(|v| v.scores.get(k).copied().flatten()),
            })
        })
        .collect();
    let accepted = outcome.pairs.iter().filter(|r| r.accepted()).count();
    serde_json::json!({
        "settings": {
            "dtw": config.dtw,
            "features": config.features.id(),
            "bounds": config.bounds,
            "cross_gender": config.plan.cross_gender,
            "fps": config.fps,
            "style": config.style.id(),
        },
        "pairs_planned": outcome.pairs.len(),
        "accepted": accepted,
        "rejected": reasons,
        "targets_written": chosen.len(),
        "validation": validation,
        "pairs": pairs,
    })
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}
