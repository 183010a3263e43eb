//! Helpers shared by `mouthpiece-io`'s tests. Each test file uses some of them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use mouthpiece_io::audio::Audio;

/// `fixtures/audio/NAME` (made by `tools/make_fixtures.sh`).
pub fn audio_fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/audio")
        .join(name)
}

/// Checks that `audio` came with exactly one warning, and that it says `needle`.
pub fn assert_one_warning(audio: &Audio, needle: &str) {
    assert_eq!(audio.warnings.len(), 1, "{:?}", audio.warnings);
    assert!(audio.warnings[0].contains(needle), "{:?}", audio.warnings);
}
