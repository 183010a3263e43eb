//! `mouthpiece live --serve` access options: a non-loopback address without a token is a usage
//! error (exit 2, before anything starts); `--token` or `MOUTHPIECE_TOKEN` allows it.

mod common;

use std::path::PathBuf;
use std::process::{Command, Output};

use common::{assert_fails_with, stderr};
use mouthpiece_core::Model;

fn fixture(name: &str) -> PathBuf {
    common::fixtures().join(name)
}

/// `live --fast` on the fixture clip with a seeded model, plus `args`.
fn live(args: &[&str], token_env: Option<&str>) -> Output {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("seeded.safetensors");
    std::fs::write(&model, Model::seeded(16, 6, 9).to_bytes()).unwrap();
    let clip = fixture("audio/clip-16k.wav");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mouthpiece"));
    cmd.arg("live")
        .arg("-m")
        .arg(&model)
        .arg("--input")
        .arg(&clip)
        .args(["--fast", "--quiet"])
        .args(args)
        .env_remove("MOUTHPIECE_TOKEN");
    if let Some(t) = token_env {
        cmd.env("MOUTHPIECE_TOKEN", t);
    }
    cmd.output().unwrap()
}

#[test]
fn serving_beyond_loopback_without_a_token_is_refused() {
    let out = live(&["--serve", "0.0.0.0:0"], None);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("refusing to serve on 0.0.0.0:0"), "{err}");
    assert!(
        err.contains("--token") && err.contains("MOUTHPIECE_TOKEN"),
        "{err}"
    );
}

#[test]
fn a_token_from_the_option_or_the_environment_allows_it() {
    let out = live(&["--serve", "0.0.0.0:0", "--token", "cli-test-token"], None);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = live(&["--serve", "0.0.0.0:0"], Some("env-test-token"));
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn bad_tokens_and_origins_are_usage_errors() {
    let out = live(&["--serve", "--token", "short"], None);
    assert_fails_with(&out, 2, "access token must be");
    let out = live(&["--serve", "--allow-origin", "studio.lan"], None);
    assert_fails_with(&out, 2, "is not an origin");
}

#[test]
fn view_listens_on_loopback_only() {
    let clip = fixture("audio/clip-16k.wav");
    let cues = fixture("../crates/mouthpiece-io/tests/data/rhubarb/TF2-200012.basic-shapes.tsv");
    let out = common::mouthpiece(&[
        "view",
        clip.to_str().unwrap(),
        cues.to_str().unwrap(),
        "--serve",
        "0.0.0.0:0",
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("loopback addresses only"),
        "{}",
        stderr(&out)
    );
}
