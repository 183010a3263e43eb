//! Test helpers shared by the Mouthpiece crates (a dev-dependency only).
//!
//! Tests that need `../shared` find it here and skip with a note without it; synthetic corpora
//! get their phone labels as TextGrids from here. Tests that need
//! a well-formed WAV file write it here, with hound; tests that write odd or
//! broken headers on purpose (`mouthpiece-io`'s format tests, `tools/make_bad_inputs.sh`) build
//! their bytes by hand.

use std::io::{Cursor, Seek, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use hound::{SampleFormat, WavSpec, WavWriter};

/// Writes mono 16-bit PCM at `rate`, sample by sample (hours of it never sit in memory).
pub fn write_wav(path: &Path, rate: u32, samples: impl IntoIterator<Item = i16>) {
    let spec = WavSpec {
        channels: 1,
        sample_rate: rate,
        bits_per_sample: 16,
        sample_format: SampleFormat::Int,
    };
    let file = std::fs::File::create(path).map(std::io::BufWriter::new);
    file.map_err(hound::Error::from)
        .and_then(|mut w| encode(&mut w, spec, samples))
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
}

/// A mono 32-bit float WAV file at `rate`, in memory: the samples come back from a decoder
/// exactly.
pub fn wav_f32(rate: u32, samples: &[f32]) -> Vec<u8> {
    let spec = WavSpec {
        channels: 1,
        sample_rate: rate,
        bits_per_sample: 32,
        sample_format: SampleFormat::Float,
    };
    let mut bytes = Cursor::new(Vec::new());
    encode(&mut bytes, spec, samples.iter().copied()).expect("writing to memory cannot fail");
    bytes.into_inner()
}

/// Full scale of 16-bit PCM: `x` in [-1, 1] as a sample (clipped beyond).
pub fn pcm16(x: f32) -> i16 {
    (x.clamp(-1.0, 1.0) * 32767.0) as i16
}

/// Writes a Praat TextGrid (the long text layout) with one interval tier, `phones`, of
/// `(start, end, label)` intervals from 0 s to the last one's end.
pub fn write_phones_textgrid(path: &Path, phones: &[(f64, f64, &str)]) {
    let end = phones.last().map_or(0.0, |p| p.1);
    let mut s = format!(
        "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0\nxmax = {end}\n\
         tiers? <exists>\nsize = 1\nitem []:\n    item [1]:\n        class = \"IntervalTier\"\n\
         \x20       name = \"phones\"\n        xmin = 0\n        xmax = {end}\n\
         \x20       intervals: size = {}\n",
        phones.len()
    );
    for (k, (from, to, label)) in phones.iter().enumerate() {
        s += &format!(
            "        intervals [{}]:\n            xmin = {from}\n            xmax = {to}\n            text = \"{label}\"\n",
            k + 1
        );
    }
    std::fs::write(path, s).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
}

/// `REL` inside `../shared` (the corpora and reference outputs beside the repository), or
/// `None` with a note on stderr that `skipping` is skipped where it is absent.
pub fn shared(rel: &str, skipping: &str) -> Option<PathBuf> {
    // Every crate sits two folders below the repository root, as this one does.
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared")
        .join(rel);
    if path.exists() {
        Some(path)
    } else {
        eprintln!("note: {} is missing; skipping {skipping}", path.display());
        None
    }
}

/// Runs `command` to the end and checks that it succeeded (the failure shows its stderr).
pub fn run_ok(command: &mut Command) -> Output {
    let program = command.get_program().to_string_lossy().into_owned();
    let out = command
        .output()
        .unwrap_or_else(|e| panic!("cannot run {program}: {e}"));
    assert!(
        out.status.success(),
        "{program} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn encode<W: Write + Seek, S: hound::Sample>(
    out: W,
    spec: WavSpec,
    samples: impl IntoIterator<Item = S>,
) -> hound::Result<()> {
    let mut writer = WavWriter::new(out, spec)?;
    for s in samples {
        writer.write_sample(s)?;
    }
    writer.finalize()
}
