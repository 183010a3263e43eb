//! `mouthpiece sync --dialog` / `--dialog-auto` / `--phones`: transcript mode's refusals, its
//! messages and exit codes, and (where the binary has a phone model) its outputs.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{fixtures, mouthpiece, seeded_model, stderr};
use mouthpiece_io::read_textgrid;

fn librivox(name: &str) -> PathBuf {
    fixtures().join("librivox").join(name)
}

fn run(args: &[&str]) -> Output {
    mouthpiece(args)
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Transcript mode with the built-in phone model, if this binary has one; `None` (with a
/// note) when it does not.
fn with_builtin_phone_model(args: &[&str]) -> Option<Output> {
    let out = run(args);
    if stderr(&out).contains("no phone model is built into") {
        eprintln!("skipped: this binary has no built-in phone model");
        return None;
    }
    Some(out)
}

/// The built-in phone models' files: `models/phones.safetensors`, then `phones-2`, … while
/// they exist (what build.rs embeds).
fn builtin_phone_model_files() -> Vec<PathBuf> {
    let models = fixtures().join("../models");
    (1..)
        .map(|k| match k {
            1 => models.join("phones.safetensors"),
            _ => models.join(format!("phones-{k}.safetensors")),
        })
        .take_while(|p| p.exists())
        .collect()
}

/// The arguments of `mouthpiece sync CLIP --dialog SCRIPT --phones PHONES`.
fn phones_args<'a>(clip: &'a Path, script: &'a Path, phones: &'a Path) -> [&'a str; 6] {
    [
        "sync",
        arg(clip),
        "--dialog",
        arg(script),
        "--phones",
        arg(phones),
    ]
}

/// `mouthpiece sync CLIP --dialog SCRIPT --phones PHONES`.
fn sync_with_phones(clip: &Path, script: &Path, phones: &Path) -> Output {
    run(&phones_args(clip, script, phones))
}

/// The run succeeded and warned with `text`.
fn succeeds_warning(out: &Output, text: &str) {
    assert!(out.status.success(), "{}", stderr(out));
    assert!(stderr(out).contains(text), "{}", stderr(out));
}

/// Without a script, `--phones` writes the phones recognition heard: a phones tier, the same
/// phones as `label` reads with the plain decision, and words with no text.
#[test]
fn recognition_writes_the_phones_it_heard() {
    let tmp = tempfile::tempdir().unwrap();
    let clip = librivox("austen-0880.flac");
    let grid = tmp.path().join("heard.TextGrid");
    let out = run(&[
        "sync",
        arg(&clip),
        "--closed-lips",
        "0",
        "--phones",
        arg(&grid),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let heard = mouthpiece_io::labels::read_textgrid(&grid).unwrap();
    let tier = |grid: &mouthpiece_io::labels::TextGrid, name: &str| {
        let tier = grid.tiers.iter().find(|t| t.name == name).unwrap();
        tier.intervals
            .iter()
            .map(|i| i.text.clone())
            .collect::<Vec<_>>()
    };
    assert!(tier(&heard, "words").iter().all(String::is_empty));
    let labelled = tmp.path().join("labelled");
    let out = run(&["label", arg(&clip), "-o", arg(&labelled), "-q"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let read = mouthpiece_io::labels::read_textgrid(&labelled.join("austen-0880.TextGrid"));
    let phones = tier(&heard, "phones");
    assert!(phones.len() > 20, "{phones:?}");
    assert_eq!(phones, tier(&read.unwrap(), "phones"));
}

#[test]
fn refused_combinations_exit_2_before_any_audio_is_read() {
    let tmp = tempfile::tempdir().unwrap();
    let clip = librivox("austen-0880.flac");
    let script = librivox("austen-0880.txt");
    let (clip, script) = (arg(&clip), arg(&script));
    let other = librivox("austen-0870.flac");
    let out_dir = tmp.path().join("out");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["sync", clip, "--live-model", "--phones", "p.tsv"],
            "a lip-sync model hears none",
        ),
        (
            vec![
                "sync",
                clip,
                arg(&other),
                "--dialog",
                script,
                "-o",
                arg(&out_dir),
            ],
            "--dialog names the script of one input",
        ),
        (
            vec!["sync", "-", "--dialog-auto"],
            "standard input has none",
        ),
        (
            vec!["sync", clip, "--dialog", script, "--phones", "p.json"],
            "name a .tsv or .TextGrid file",
        ),
        (
            vec![
                "sync",
                clip,
                arg(&other),
                "--dialog-auto",
                "--phones",
                "p.tsv",
                "-o",
                arg(&out_dir),
            ],
            "--phones FILE takes one input",
        ),
        (
            vec!["sync", clip, "--dialog", script, "--phones", "tsv"],
            "the cues go to standard output",
        ),
        (
            vec!["sync", clip, "--dialog", script, "--dialog-auto"],
            "cannot be used with",
        ),
    ];
    for (args, message) in cases {
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(message), "{args:?}: {}", stderr(&out));
        assert!(out.stdout.is_empty());
    }
    assert!(!out_dir.exists(), "nothing was written");
}

#[test]
fn bad_scripts_and_models_are_named_and_exit_1() {
    let tmp = tempfile::tempdir().unwrap();
    let clip = librivox("austen-0880.flac");
    let latin1 = tmp.path().join("latin1.txt");
    std::fs::write(&latin1, b"caf\xe9 au lait\n").unwrap();
    let viseme_model = seeded_model(tmp.path());
    let script = librivox("austen-0880.txt");
    let cases: Vec<(Vec<&str>, String)> = vec![
        (
            vec!["sync", arg(&clip), "--dialog", "no-such-script.txt"],
            "cannot read the script no-such-script.txt".into(),
        ),
        (
            vec!["sync", arg(&clip), "--dialog", arg(&latin1)],
            format!(
                "{}: the script is not UTF-8 text (byte 3 is not)",
                latin1.display()
            ),
        ),
        (
            vec![
                "sync",
                arg(&clip),
                "--dialog",
                arg(&script),
                "--phone-model",
                arg(&viseme_model),
            ],
            format!(
                "{} is not a phone model: it gives 12 classes (lip-sync)",
                viseme_model.display()
            ),
        ),
    ];
    for (args, message) in cases {
        let out = run(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {}", stderr(&out));
        assert!(
            stderr(&out).contains(&message),
            "{args:?}: {}",
            stderr(&out)
        );
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn an_existing_phones_file_is_not_overwritten_unasked() {
    let tmp = tempfile::tempdir().unwrap();
    let phones = tmp.path().join("take.TextGrid");
    std::fs::write(&phones, "mine").unwrap();
    let clip = librivox("austen-0880.flac");
    let script = librivox("austen-0880.txt");
    let out = sync_with_phones(&clip, &script, &phones);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("pass --force to overwrite"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read_to_string(&phones).unwrap(), "mine");
}

#[test]
fn the_right_script_gives_phones_for_every_word() {
    let tmp = tempfile::tempdir().unwrap();
    let clip = librivox("austen-0880.flac");
    let script = librivox("austen-0880.txt");
    let grid_path = tmp.path().join("take.TextGrid");
    let tsv_path = tmp.path().join("take.tsv");
    let Some(out) = with_builtin_phone_model(&phones_args(&clip, &script, &grid_path)) else {
        return;
    };
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("0.00\t"));
    let grid = read_textgrid(&grid_path).unwrap();
    let words: Vec<&str> = grid
        .tier("words")
        .unwrap()
        .intervals
        .iter()
        .map(|i| i.text.as_str())
        .filter(|t| !t.is_empty())
        .collect();
    assert_eq!(
        words.join(" "),
        std::fs::read_to_string(&script).unwrap().trim()
    );
    let phones = grid.tier("phones").unwrap();
    assert!(phones
        .intervals
        .iter()
        .all(|p| mouthpiece_core::phones::phone_class(&p.text).is_ok()));
    let out = sync_with_phones(&clip, &script, &tsv_path);
    assert!(out.status.success(), "{}", stderr(&out));
    let tsv = std::fs::read_to_string(&tsv_path).unwrap();
    assert!(tsv.starts_with("start\tend\tphone\tword\n"), "{tsv}");
    assert_eq!(tsv.lines().count(), phones.intervals.len() + 1);
}

#[test]
fn another_files_script_gives_the_audio_only_cues_with_a_warning() {
    let clip = librivox("austen-0880.flac");
    let wrong = librivox("austen-0870.txt");
    let Some(out) = with_builtin_phone_model(&["sync", arg(&clip), "--dialog", arg(&wrong)]) else {
        return;
    };
    succeeds_warning(&out, "does not match this audio");
    let audio_only = run(&["sync", arg(&clip)]);
    assert_eq!(out.stdout, audio_only.stdout);
}

#[test]
fn phone_models_given_twice_are_averaged_and_each_is_checked() {
    let clip = librivox("austen-0880.flac");
    let script = librivox("austen-0880.txt");
    let sync = ["sync", arg(&clip), "--dialog", arg(&script)];
    let Some(builtin) = with_builtin_phone_model(&sync) else {
        return;
    };
    assert!(builtin.status.success(), "{}", stderr(&builtin));
    // The built-in ensemble is the mean of its member files (models/phones.safetensors,
    // phones-2.safetensors, …) given in order.
    let members = builtin_phone_model_files();
    let given: Vec<&str> = members
        .iter()
        .flat_map(|m| ["--phone-model", arg(m)])
        .collect();
    let explicit = run(&[&sync[..], &given].concat());
    assert!(explicit.status.success(), "{}", stderr(&explicit));
    assert_eq!(explicit.stdout, builtin.stdout);
    // The mean of a model with itself is the model.
    let phones = &members[0];
    let once = run(&[&sync[..], &["--phone-model", arg(phones)]].concat());
    let twice = run(&[&sync[..], &["--phone-model", arg(phones)].repeat(2)].concat());
    assert!(twice.status.success(), "{}", stderr(&twice));
    assert_eq!(twice.stdout, once.stdout);
    let visemes = fixtures().join("../models/default.safetensors");
    let mixed = run(&[
        &sync[..],
        &["--phone-model", arg(phones), "--phone-model", arg(&visemes)],
    ]
    .concat());
    assert_eq!(mixed.status.code(), Some(1));
    assert!(
        stderr(&mixed).contains("default.safetensors is not a phone model"),
        "{}",
        stderr(&mixed)
    );
}

#[test]
fn dialog_auto_finds_scripts_beside_the_audio_and_names_the_missing() {
    let tmp = tempfile::tempdir().unwrap();
    let corpus = tmp.path().join("corpus");
    std::fs::create_dir(&corpus).unwrap();
    for name in ["austen-0880.flac", "austen-0880.txt", "austen-0870.flac"] {
        std::fs::copy(librivox(name), corpus.join(name)).unwrap();
    }
    let out_dir = tmp.path().join("cues");
    let Some(out) = with_builtin_phone_model(&[
        "sync",
        arg(&corpus),
        "--dialog-auto",
        "--phones",
        "textgrid",
        "-o",
        arg(&out_dir),
    ]) else {
        return;
    };
    succeeds_warning(
        &out,
        "austen-0870.txt beside it; lip-synced from the audio alone",
    );
    assert!(out_dir.join("austen-0880.tsv").is_file());
    assert!(out_dir.join("austen-0880.TextGrid").is_file());
    assert!(out_dir.join("austen-0870.tsv").is_file());
    // No script: the phones recognition heard, with no words.
    let heard = mouthpiece_io::labels::read_textgrid(&out_dir.join("austen-0870.TextGrid"));
    let heard = heard.unwrap();
    let words = heard.tiers.iter().find(|t| t.name == "words").unwrap();
    assert!(words.intervals.iter().all(|i| i.text.is_empty()));
}

/// The real phone model on files with known phone times: six dev recordings (TF2, SM2) with
/// their transcripts; the aligned phone boundaries against the corpus's forced alignment.
/// Skips without `../shared` or without a built-in phone model.
#[test]
fn the_phone_model_finds_the_corpus_phone_times() {
    let Some(dev) = mouthpiece_testkit::shared("corpora/vcc2016/eval", "the phone-time check")
    else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let mut errors_ms = Vec::new();
    for (spk, id) in [
        ("TF2", "200001"),
        ("TF2", "200020"),
        ("TF2", "200040"),
        ("SM2", "200005"),
        ("SM2", "200025"),
        ("SM2", "200050"),
    ] {
        let audio = dev.join(spk).join(format!("{id}.flac"));
        let grid_path = tmp.path().join(format!("{spk}-{id}.TextGrid"));
        let script = audio.with_extension("txt");
        let Some(out) = with_builtin_phone_model(&phones_args(&audio, &script, &grid_path)) else {
            return;
        };
        assert!(out.status.success(), "{}", stderr(&out));
        let truth = read_textgrid(&audio.with_extension("TextGrid")).unwrap();
        let bounds: Vec<f64> = truth
            .tier("phones")
            .unwrap()
            .intervals
            .iter()
            .map(|i| i.start)
            .collect();
        let mine = read_textgrid(&grid_path).unwrap();
        for p in &mine.tier("phones").unwrap().intervals[1..] {
            let nearest = bounds
                .iter()
                .map(|b| (b - p.start).abs())
                .fold(f64::INFINITY, f64::min);
            errors_ms.push(nearest * 1000.0);
        }
    }
    errors_ms.sort_by(f64::total_cmp);
    let median = errors_ms[errors_ms.len() / 2];
    eprintln!(
        "{} phone boundaries: median {median:.0} ms from the corpus's",
        errors_ms.len()
    );
    assert!(median <= 25.0, "median boundary error {median} ms");
}
