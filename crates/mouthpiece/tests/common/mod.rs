//! Helpers shared by the command-line tests: the repository's fixtures, a seeded model, running
//! the binary and reading what it printed. Each test file uses some of them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use mouthpiece_core::Model;

/// The repository's `fixtures/` folder.
pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

/// A small seeded model written into `dir` (the binary may have no built-in model).
pub fn seeded_model(dir: &Path) -> PathBuf {
    let path = dir.join("seeded.safetensors");
    std::fs::write(&path, Model::seeded(32, 6, 9).to_bytes()).unwrap();
    path
}

/// Runs `mouthpiece ARGS…` to the end.
pub fn mouthpiece(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mouthpiece"))
        .args(args)
        .output()
        .unwrap()
}

/// What it wrote to stderr.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Everything it wrote, stdout then stderr.
pub fn printed(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Checks that the run exited with `code` and said `message` on stderr.
pub fn assert_fails_with(out: &Output, code: i32, message: &str) {
    assert_eq!(out.status.code(), Some(code), "{}", stderr(out));
    assert!(stderr(out).contains(message), "{}", stderr(out));
}
