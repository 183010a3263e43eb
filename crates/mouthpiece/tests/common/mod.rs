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

/// The speech clip most tests sync: 7 s of a LibriVox reading at 16 kHz.
pub fn clip() -> PathBuf {
    fixtures().join("audio/clip-16k.wav")
}

/// A path as a command-line argument.
pub fn arg(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// A small seeded model written into `dir` (the binary may have no built-in model).
pub fn seeded_model(dir: &Path) -> PathBuf {
    let path = dir.join("seeded.safetensors");
    std::fs::write(&path, Model::seeded(32, 6, 9).to_bytes()).unwrap();
    path
}

/// A temporary folder holding a seeded model.
pub fn with_seeded_model() -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let model = seeded_model(tmp.path());
    (tmp, model)
}

/// Runs `mouthpiece ARGS…` to the end.
pub fn mouthpiece(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mouthpiece"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs `mouthpiece sync` on [`clip`] with `model` and the `extra` arguments.
pub fn sync_clip(model: &Path, extra: &[&str]) -> Output {
    let clip = clip();
    let mut args = vec!["sync", arg(&clip), "-m", arg(model)];
    args.extend_from_slice(extra);
    mouthpiece(&args)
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

/// The first line on stderr that starts with `error: `.
pub fn error_line(out: &Output) -> String {
    stderr(out)
        .lines()
        .find(|l| l.starts_with("error: "))
        .unwrap_or_else(|| panic!("no error line in:\n{}", stderr(out)))
        .to_string()
}

/// Checks that the run exited with `code` and that its error line contains `message`.
pub fn assert_error_line(out: &Output, code: i32, message: &str) {
    assert_eq!(out.status.code(), Some(code), "{}", stderr(out));
    let line = error_line(out);
    assert!(line.contains(message), "{line}");
}

/// Checks that the run exited with `code` and said `message` on stderr.
pub fn assert_fails_with(out: &Output, code: i32, message: &str) {
    assert_eq!(out.status.code(), Some(code), "{}", stderr(out));
    assert!(stderr(out).contains(message), "{}", stderr(out));
}
