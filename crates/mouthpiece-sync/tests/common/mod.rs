//! The LibriVox fixtures the library's tests decode, and their scripts.

use std::path::{Path, PathBuf};

use mouthpiece_align::Script;
use mouthpiece_io::audio::stream_audio;
use mouthpiece_sync::{decode_stream, read_script, Decoded, SyncOptions};

/// `fixtures/librivox/NAME`.
pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/librivox")
        .join(name)
}

/// The clip `ID.flac`, decoded whole at the default options.
pub fn decoded(id: &str) -> Decoded {
    let path = fixture(&format!("{id}.flac"));
    decode_stream(&SyncOptions::default(), format!("{id}.flac"), |on_block| {
        stream_audio(&path, on_block)
    })
    .unwrap()
}

/// The clip's own script, `ID.txt`.
pub fn script_of(id: &str) -> Script {
    read_script(&fixture(&format!("{id}.txt"))).unwrap()
}
