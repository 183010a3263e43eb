//! `mouthpiece augment`: the paper's DTW data augmentation. Carries the tracks of reference
//! recordings onto the other recordings of the same sentence (same gender) and writes them as
//! ordinary label files with links to the audio, so `mouthpiece train OUT_DIR` takes them.
//! `--validate` scores the transferred tracks against each target's own labels instead.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use mouthpiece_augment::output::{
    chosen_pairs, existing, label_files, planned_files, report_json, report_tsv, write_labels,
    write_text, LabelFile,
};
use mouthpiece_augment::{
    augment, unlabelled_items, validate, AugmentConfig, AugmentError, DtwFeatures, Outcome,
    ReferenceSpec, StepPattern, Validation,
};
use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_io::corpus::{reference_track, scan_corpus, CorpusItem, CorpusOptions};
use rayon::prelude::*;

#[derive(Args)]
#[command(after_help = crate::help!(
    "mouthpiece augment corpus/ --references SF1,SM1 -o aug/    carry SF1's and SM1's tracks",
    "mouthpiece train corpus/ aug/ -o my.safetensors            then train on both"
))]
pub struct AugmentArgs {
    /// Corpus folder: audio, with label files beside the references' (audio without labels
    /// can only receive); the parent folder is the speaker, the file stem the sentence (same
    /// stem = same sentence), genders from speakers.tsv.
    corpus: PathBuf,
    /// Which recordings carry the track: speakers (`SF1,SM1`: their recordings are the
    /// references, everyone else receives), `all`, or `@FILE` (one corpus-relative recording
    /// per line, e.g. `train/SF1/100001`).
    #[arg(long, value_name = "SPEC")]
    references: String,
    /// Output folder: `<rel>.tsv` label files, audio links, speakers.tsv, augment-report.tsv
    /// and augment-report.json.
    #[arg(long, short = 'o', value_name = "OUT_DIR")]
    output: PathBuf,
    /// Score transferred tracks against each target's own labels (every speaker pair of the
    /// references, rejected pairs aligned too); writes reports only, no label files.
    #[arg(long)]
    validate: bool,
    /// Also pair speakers of different gender.
    #[arg(long)]
    cross_gender: bool,
    /// Reject pairs whose durations differ by more than this factor.
    #[arg(long, value_name = "R", default_value_t = 1.5)]
    max_duration_ratio: f64,
    /// Reject alignments whose normalised path cost (mean feature distance) is above this.
    #[arg(long, value_name = "C", default_value_t = 5.0)]
    max_cost: f64,
    /// Sakoe–Chiba band half-width as a fraction of the longer recording.
    #[arg(long, value_name = "F", default_value_t = 0.25)]
    band: f64,
    /// DTW step pattern: symmetricP05 (slope in [1/3, 3]), symmetricP1 ([1/2, 2]) or
    /// symmetric2 (no slope limit).
    #[arg(long, default_value = "symmetricP05")]
    step: StepPattern,
    /// DTW features: all (MFCC, energy and deltas) or mfcc (no energy terms).
    #[arg(long, default_value = "all")]
    features: DtwFeatures,
    /// Rule-animator style of phone-label references: default or smooth.
    #[arg(long, default_value = "default")]
    style: AnimatorStyle,
    /// TSV naming path, speaker, gender, sentence per audio file (instead of the layout).
    #[arg(long)]
    manifest: Option<PathBuf>,
    /// Also write each reference recording's own track (and audio link), so OUT_DIR alone
    /// holds references and augmented recordings for `mouthpiece train OUT_DIR`.
    #[arg(long, conflicts_with = "validate")]
    include_references: bool,
    /// Replace existing output files.
    #[arg(long)]
    force: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

impl AugmentArgs {
    fn config(&self) -> Result<AugmentConfig> {
        if !(self.band > 0.0 && self.max_duration_ratio >= 1.0 && self.max_cost > 0.0) {
            bail!("--band and --max-cost must be positive and --max-duration-ratio at least 1");
        }
        let mut config = AugmentConfig {
            features: self.features,
            style: self.style,
            align_rejected: self.validate,
            ..AugmentConfig::default()
        };
        config.dtw.band = self.band;
        config.dtw.step = self.step;
        config.bounds.max_duration_ratio = self.max_duration_ratio;
        config.bounds.max_cost = self.max_cost;
        config.plan.cross_gender = self.cross_gender;
        config.plan.reference_targets = self.validate;
        Ok(config)
    }
}

/// Exit code 1 when some recording could not be read (the other pairs are still done).
pub fn run(args: AugmentArgs) -> Result<ExitCode> {
    let config = args.config()?;
    let spec = ReferenceSpec::parse(&args.references)?;
    let opts = CorpusOptions {
        manifest: args.manifest.clone(),
        ..CorpusOptions::default()
    };
    let corpus = scan_corpus(&args.corpus, &opts)?;
    // Audio without labels can receive a track (the usual case: one speaker animated).
    let mut items = corpus.items.clone();
    items.extend(unlabelled_items(&corpus));
    let start = Instant::now();
    let outcome = augment(&items, &spec, &config);
    if outcome.pairs.is_empty() {
        bail!(
            "no pairs: no other recording shares a sentence (and gender, unless --cross-gender) \
             with the references {:?}",
            args.references
        );
    }
    let items = &items;
    let (chosen, validation) = match args.validate {
        true => (
            Default::default(),
            Some(run_validation(items, &outcome, &config)),
        ),
        false => (chosen_pairs(&outcome), None),
    };
    let files = label_files(&outcome, &chosen, args.include_references);
    refuse_overwrites(&args, items, &files)?;
    let written = write_labels(&args.output, items, &files, args.force)
        .with_context(|| format!("{}: cannot write labels", args.output.display()))?;
    let report = report_tsv(items, &outcome, &chosen, validation.as_ref());
    write_text(&args.output, "augment-report.tsv", &report, args.force)?;
    let json = report_json(items, &outcome, &chosen, &config, validation.as_ref());
    write_text(
        &args.output,
        "augment-report.json",
        &json.to_string(),
        args.force,
    )?;
    if let Some(v) = &validation {
        write_text(&args.output, "validation.md", &v.markdown(), args.force)?;
    }
    print_summary(
        &args,
        &outcome,
        written.len(),
        validation.as_ref(),
        &json,
        start,
    )?;
    let failed = outcome
        .pairs
        .iter()
        .any(|r| r.rejection.as_ref().is_some_and(|w| w.kind() == "error"));
    Ok(if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}

fn run_validation(items: &[CorpusItem], outcome: &Outcome, config: &AugmentConfig) -> Validation {
    let own: Vec<_> = items
        .par_iter()
        .map(|i| Some(reference_track(i, config.fps, config.style).map_err(AugmentError::from)))
        .collect();
    validate(items, outcome, &own, config.min_run())
}

fn refuse_overwrites(
    args: &AugmentArgs,
    items: &[CorpusItem],
    files: &[LabelFile<'_>],
) -> Result<()> {
    if args.force {
        return Ok(());
    }
    let files = planned_files(&args.output, items, files);
    let reports = [
        "augment-report.tsv",
        "augment-report.json",
        "validation.md",
        "speakers.tsv",
    ]
    .map(|n| args.output.join(n));
    let paths = files
        .iter()
        .flat_map(|f| [f.label.as_path(), f.link.as_path()])
        .chain(reports.iter().map(PathBuf::as_path));
    let clash = existing(paths);
    if let Some(first) = clash.first() {
        bail!(
            "{} and {} other output files exist (use --force to replace them)",
            first.display(),
            clash.len() - 1
        );
    }
    Ok(())
}

fn print_summary(
    args: &AugmentArgs,
    outcome: &Outcome,
    written: usize,
    validation: Option<&Validation>,
    json: &serde_json::Value,
    start: Instant,
) -> Result<()> {
    if args.json {
        let mut summary = json.clone();
        if let Some(obj) = summary.as_object_mut() {
            obj.remove("pairs");
        }
        println!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(());
    }
    let accepted = outcome.pairs.iter().filter(|r| r.accepted()).count();
    println!(
        "{} pairs, {} accepted, {} rejected ({}); {} label files written to {} in {:.1} s",
        outcome.pairs.len(),
        accepted,
        outcome.pairs.len() - accepted,
        json["rejected"],
        written,
        args.output.display(),
        start.elapsed().as_secs_f64()
    );
    if let Some(v) = validation {
        println!("\n{}", v.markdown());
    }
    Ok(())
}
