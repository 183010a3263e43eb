//! Validation run without the `mouthpiece` binary:
//! `cargo run --release -p mouthpiece-augment --example validate -- CORPUS [REFS] [--features mfcc|all]
//! [--step symmetricP1|symmetric2] [--band F] [--max-cost C] [--max-duration-ratio R] [--same-gender-only]`
//! Prints the validation tables; REFS defaults to `all` (every speaker pair, cross gender too).

use std::time::Instant;

use mouthpiece_augment::{augment, validate, AugmentConfig, AugmentError, ReferenceSpec};
use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_io::corpus::{reference_track, scan_corpus, CorpusOptions};
use rayon::prelude::*;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let corpus_dir = args
        .first()
        .ok_or_else(|| anyhow::anyhow!("usage: validate CORPUS"))?;
    let mut refs = "all".to_string();
    let mut config = AugmentConfig {
        align_rejected: true,
        ..AugmentConfig::default()
    };
    config.plan.cross_gender = true;
    config.plan.reference_targets = true;
    let mut it = args[1..].iter();
    while let Some(a) = it.next() {
        let mut val = || it.next().cloned().unwrap_or_default();
        match a.as_str() {
            "--features" => config.features = val().parse()?,
            "--step" => config.dtw.step = val().parse()?,
            "--band" => config.dtw.band = val().parse()?,
            "--max-cost" => config.bounds.max_cost = val().parse()?,
            "--max-duration-ratio" => config.bounds.max_duration_ratio = val().parse()?,
            "--same-gender-only" => config.plan.cross_gender = false,
            other => refs = other.to_string(),
        }
    }
    let spec = ReferenceSpec::parse(&refs)?;
    let start = Instant::now();
    let corpus = scan_corpus(corpus_dir.as_ref(), &CorpusOptions::default())?;
    let outcome = augment(&corpus.items, &spec, &config);
    let aligned = start.elapsed();
    let own: Vec<_> = corpus
        .items
        .par_iter()
        .map(|i| {
            Some(reference_track(i, config.fps, AnimatorStyle::Default).map_err(AugmentError::from))
        })
        .collect();
    let v = validate(&corpus.items, &outcome, &own, config.min_run());
    println!("{}", v.markdown());
    eprintln!(
        "{} items, {} pairs; aligned in {:.1} s, total {:.1} s; config {:?}",
        corpus.items.len(),
        outcome.pairs.len(),
        aligned.as_secs_f64(),
        start.elapsed().as_secs_f64(),
        config
    );
    Ok(())
}
