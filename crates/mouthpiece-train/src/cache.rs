//! On-disk cache of feature matrices, so repeated trainings skip decoding and feature
//! extraction.
//!
//! An entry's key is the SHA-256 of the audio file's bytes, the feature configuration's JSON, the
//! number of trailing silence frames, and a *fingerprint of the feature code*: the features of a
//! fixed synthetic signal computed by this build. A change to the engine's feature code or
//! configuration therefore misses the cache instead of serving stale features. A perturbed
//! copy's key adds the perturbation code's fingerprint (fixed draws applied to the same signal)
//! and, for babble, the recordings the babble is mixed from: a copy's features depend on them
//! too, and a run must not learn from copies another build or another training set made.
//! Entries are written to a temporary file and renamed, so a crash never leaves a half-written
//! entry in place.

use std::io::Write;
use std::path::{Path, PathBuf};

use mouthpiece_core::features::{extract_features, synth, FeatureConfig, FeatureMatrix};
use mouthpiece_perturb::{BabblePool, Draw, NoiseDraw};
use sha2::{Digest, Sha256};

/// Bumped when the entry layout or the meaning of a key changes.
const CACHE_VERSION: &str = "mouthpiece-feature-cache-1";
const MAGIC: &[u8; 8] = b"MPFEAT01";

/// A folder of cached feature matrices for one feature configuration.
#[derive(Debug, Clone)]
pub struct FeatureCache {
    dir: PathBuf,
    /// Hash state of everything in the key except the audio bytes.
    prefix: Sha256,
    /// The same with the perturbation code's fingerprint: the keys of perturbed copies.
    variant_prefix: Sha256,
}

impl FeatureCache {
    /// A cache in `dir` (created if missing) for features computed with `config` and
    /// `tail_frames` frames of trailing silence.
    pub fn new(dir: &Path, config: &FeatureConfig, tail_frames: usize) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let mut prefix = Sha256::new();
        prefix.update(CACHE_VERSION.as_bytes());
        prefix.update(serde_json::to_vec(config).expect("feature config serialises"));
        prefix.update((tail_frames as u64).to_le_bytes());
        prefix.update(code_fingerprint(config));
        let mut variant_prefix = prefix.clone();
        variant_prefix.update(perturb_fingerprint(config.sample_rate));
        Ok(FeatureCache {
            dir: dir.to_path_buf(),
            prefix,
            variant_prefix,
        })
    }

    /// The folder holding the entries.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The key of an audio file's features, from the file's bytes.
    pub fn key(&self, audio_bytes: &[u8]) -> String {
        let mut h = self.prefix.clone();
        h.update(audio_bytes);
        hex(&h.finalize())
    }

    /// The key of the features of a perturbed copy of an audio file: the file's bytes, the
    /// exact name of the perturbation and `mixed_from`, what else the copy is made of (the
    /// babble recordings' fingerprint; empty for a copy of its recording alone).
    pub fn key_variant(&self, audio_bytes: &[u8], variant: &str, mixed_from: &[u8]) -> String {
        let mut h = self.variant_prefix.clone();
        h.update(audio_bytes);
        h.update(b"\0variant\0");
        h.update(variant.as_bytes());
        h.update(b"\0mixed from\0");
        h.update(mixed_from);
        hex(&h.finalize())
    }

    /// The cached matrix for `key`, if present and intact.
    pub fn get(&self, key: &str) -> Option<FeatureMatrix> {
        read_matrix(&self.path(key))
    }

    /// Stores `features` under `key`.
    pub fn put(&self, key: &str, features: &FeatureMatrix) -> std::io::Result<()> {
        write_matrix(&self.path(key), features)
    }

    fn path(&self, key: &str) -> PathBuf {
        self.dir.join(format!("{key}.feat"))
    }
}

/// The matrix stored at `path`, if present and intact (also the teachers' soft targets,
/// [`crate::teacher`]).
pub(crate) fn read_matrix(path: &Path) -> Option<FeatureMatrix> {
    decode(&std::fs::read(path).ok()?)
}

/// Stores `matrix` at `path` by way of a temporary file.
pub(crate) fn write_matrix(path: &Path, matrix: &FeatureMatrix) -> std::io::Result<()> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    let mut file = std::fs::File::create(&tmp)?;
    // No fsync: a cache entry lost or cut short by a power failure is detected (its length
    // is checked) and recomputed, and syncing thousands of entries cost minutes.
    file.write_all(&encode(matrix))?;
    std::fs::rename(&tmp, path)
}

/// Features of a fixed synthetic signal, hashed: changes whenever the feature code does.
fn code_fingerprint(config: &FeatureConfig) -> [u8; 32] {
    let probe = synth::speech_like(config.sample_rate, 0.3, 7);
    let mut h = Sha256::new();
    if let Ok(m) = extract_features(config, &probe) {
        for v in &m.data {
            h.update(v.to_le_bytes());
        }
    }
    h.finalize().into()
}

/// Fixed draws of every perturbation applied to a fixed synthetic signal (babble from two
/// others), hashed: changes whenever the perturbation code does.
fn perturb_fingerprint(sample_rate: u32) -> [u8; 32] {
    let probe = synth::speech_like(sample_rate, 0.3, 7);
    let pool = BabblePool::new(vec![
        probe.clone(),
        synth::speech_like(sample_rate, 0.3, 8),
        synth::speech_like(sample_rate, 0.3, 9),
    ]);
    let mut h = Sha256::new();
    for babble in [false, true] {
        let draw = Draw {
            speed: 1.05,
            vtlp: 1.0,
            noise: Some(NoiseDraw {
                babble,
                snr_db: 10.0,
            }),
            rt60_s: Some(0.3),
            phone: true,
            seed: 11,
        };
        if let Ok(y) = draw.apply(&probe, &pool, Some(0)) {
            y.iter().for_each(|v| h.update(v.to_le_bytes()));
        }
    }
    h.finalize().into()
}

pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn encode(m: &FeatureMatrix) -> Vec<u8> {
    let mut out = Vec::with_capacity(24 + 4 * m.data.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(m.frames as u64).to_le_bytes());
    out.extend_from_slice(&(m.dim as u64).to_le_bytes());
    for v in &m.data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

fn decode(bytes: &[u8]) -> Option<FeatureMatrix> {
    let header = bytes.get(..24)?;
    if &header[..8] != MAGIC {
        return None;
    }
    let word = |i: usize| u64::from_le_bytes(header[i..i + 8].try_into().unwrap()) as usize;
    let (frames, dim) = (word(8), word(16));
    let body = &bytes[24..];
    if body.len() != frames.checked_mul(dim)?.checked_mul(4)? {
        return None;
    }
    let data = body
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    Some(FeatureMatrix { frames, dim, data })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("mp-cache-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn round_trip_and_keys() {
        let dir = temp_dir("rt");
        let config = FeatureConfig::default();
        let cache = FeatureCache::new(&dir, &config, 32).unwrap();
        let m = FeatureMatrix {
            frames: 2,
            dim: 3,
            data: vec![1.0, -2.0, 3.5, 0.0, f32::MIN_POSITIVE, 9.0],
        };
        let key = cache.key(b"audio");
        assert!(cache.get(&key).is_none());
        cache.put(&key, &m).unwrap();
        assert_eq!(cache.get(&key), Some(m));
        assert_ne!(cache.key(b"audio2"), key);
        assert_ne!(cache.key_variant(b"audio", "speed 1.1", b""), key);
        assert_ne!(
            cache.key_variant(b"audio", "speed 1.1", b""),
            cache.key_variant(b"audio", "speed 0.9", b"")
        );
        assert_ne!(
            cache.key_variant(b"audio", "babble 20 dB", b"pool 1"),
            cache.key_variant(b"audio", "babble 20 dB", b"pool 2")
        );
        let other_tail = FeatureCache::new(&dir, &config, 31).unwrap();
        assert_ne!(other_tail.key(b"audio"), key);
        let mut other = config.clone();
        other.n_mfcc = 12;
        assert_ne!(
            FeatureCache::new(&dir, &other, 32).unwrap().key(b"audio"),
            key
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn corrupt_entries_are_misses() {
        let dir = temp_dir("corrupt");
        let cache = FeatureCache::new(&dir, &FeatureConfig::default(), 0).unwrap();
        std::fs::write(dir.join("k.feat"), b"MPFEAT01short").unwrap();
        assert!(cache.get("k").is_none());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
