//! Decoding the audio fixtures of `fixtures/audio/` (made by `tools/make_fixtures.sh`).

mod common;

use std::path::Path;

use common::{assert_one_warning, audio_fixture};
use mouthpiece_io::audio::{load_audio, Audio, AudioError};

/// `austen-0870` is 7.1 s at 16 kHz.
const CLIP_LEN: usize = 113_600;

fn load(name: &str) -> Audio {
    load_audio(&audio_fixture(name)).unwrap_or_else(|e| panic!("{e}"))
}

fn reference() -> Vec<f32> {
    load("clip-16k.wav").samples
}

/// Least-squares gain of `y` against `x` and the residual RMS relative to `x`'s RMS, over the
/// part both cover, skipping the edges where resampling filters see the clip boundary.
fn fit(x: &[f32], y: &[f32]) -> (f64, f64) {
    let n = x.len().min(y.len());
    let range = 800..n - 800;
    let (mut xy, mut xx) = (0.0f64, 0.0f64);
    for k in range.clone() {
        xy += f64::from(x[k]) * f64::from(y[k]);
        xx += f64::from(x[k]) * f64::from(x[k]);
    }
    let gain = xy / xx;
    let residual: f64 = range
        .map(|k| (f64::from(y[k]) - gain * f64::from(x[k])).powi(2))
        .sum();
    (gain, (residual / xx).sqrt())
}

/// The lag (in samples, within ±`max`) at which `y` best matches `x`, judged on 0.5 s of speech
/// (the whole clip makes the test slow in debug builds and decides nothing more).
fn best_lag(x: &[f32], y: &[f32], max: i64) -> i64 {
    let n = x.len().min(y.len()) as i64;
    let window = 16_000..(24_000).min(n - max);
    let score = |lag: i64| -> f64 {
        window
            .clone()
            .map(|k| f64::from(x[k as usize]) * f64::from(y[(k + lag) as usize]))
            .sum()
    };
    (-max..=max)
        .max_by(|&a, &b| score(a).total_cmp(&score(b)))
        .unwrap()
}

fn assert_mono_16k(a: &Audio, source_rate: u32, channels: usize, len: usize) {
    assert_eq!(a.sample_rate, 16_000);
    assert_eq!((a.source_rate, a.source_channels), (source_rate, channels));
    assert_eq!(a.samples.len(), len);
    assert!((a.duration_s - len as f64 / 16_000.0).abs() < 1e-12);
}

/// Loads the clip encoded as `name` (at `source_rate` with `channels`), checks that it is
/// mono 16 kHz, full length and not shifted (within ±`max_lag`), and fits it to the reference:
/// the audio, gain and residual.
fn aligned_clip(name: &str, source_rate: u32, channels: usize, max_lag: i64) -> (Audio, f64, f64) {
    let a = load(name);
    assert_mono_16k(&a, source_rate, channels, CLIP_LEN);
    let r = reference();
    assert_eq!(best_lag(&r, &a.samples, max_lag), 0, "{name}");
    let (gain, residual) = fit(&r, &a.samples);
    (a, gain, residual)
}

#[test]
fn wav_16k_decodes_as_is() {
    let a = load("clip-16k.wav");
    assert_mono_16k(&a, 16_000, 1, CLIP_LEN);
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    assert!(!a.incomplete);
    assert!(a.samples.iter().all(|x| x.abs() <= 1.0));
}

#[test]
fn flac_is_bit_identical_to_wav() {
    let a = load("clip.flac");
    assert_mono_16k(&a, 16_000, 1, CLIP_LEN);
    assert_eq!(a.samples, reference());
}

#[test]
fn wav_24_bit_is_exact() {
    let a = load("clip-24bit.wav");
    assert_mono_16k(&a, 16_000, 1, 32_000);
    assert_eq!(a.samples[..], reference()[..32_000]);
}

/// 8-bit WAV is unsigned: a wrong offset would show as a DC shift of the whole clip.
#[test]
fn wav_8_bit_is_within_one_step() {
    let a = load("clip-8bit.wav");
    assert_mono_16k(&a, 16_000, 1, 32_000);
    let r = reference();
    let diff: Vec<f32> = a.samples.iter().zip(&r).map(|(x, y)| x - y).collect();
    let max = diff.iter().fold(0.0f32, |m, d| m.max(d.abs()));
    let mean = diff.iter().sum::<f32>() / diff.len() as f32;
    assert!(max <= 1.0 / 128.0 + 1e-6, "max diff {max}");
    assert!(mean.abs() < 2e-3, "DC offset {mean}");
}

/// Left = clip, right = clip / 2: the average is 0.75 × clip, aligned to the sample.
#[test]
fn stereo_44k_is_averaged_and_resampled_in_place() {
    let (_, gain, residual) = aligned_clip("clip-44k-stereo.wav", 44_100, 2, 50);
    assert!((gain - 0.75).abs() < 0.005, "gain {gain}");
    assert!(residual < 0.02, "residual {residual}");
}

/// lame writes a LAME tag with its encoder delay and padding; symphonia trims both, so the MP3
/// has the clip's exact length and timing.
#[test]
fn tagged_mp3_is_gapless_and_aligned() {
    let (a, gain, residual) = aligned_clip("clip.mp3", 16_000, 1, 1200);
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    assert!(
        gain > 0.9 && residual < 0.1,
        "gain {gain} residual {residual}"
    );
}

/// Without the tag the 529-sample decoder delay is removed but LAME's 576-sample encoder delay
/// cannot be known: the audio is 576 samples late, and a warning says so.
#[test]
fn untagged_mp3_keeps_only_the_encoder_delay() {
    let a = load("clip-notag.mp3");
    assert_eq!((a.source_rate, a.source_channels), (16_000, 1));
    assert!(a.samples.len() > CLIP_LEN);
    assert_one_warning(&a, "gapless");
    assert_eq!(best_lag(&reference(), &a.samples, 1200), 576);
}

#[test]
fn ogg_vorbis_is_aligned() {
    let (_, gain, residual) = aligned_clip("clip.ogg", 16_000, 1, 1200);
    assert!(
        (gain - 1.0).abs() < 0.02 && residual < 0.15,
        "gain {gain} residual {residual}"
    );
}

#[test]
fn truncated_wav_keeps_what_is_there_with_a_warning() {
    let a = load("truncated.wav");
    assert!(a.incomplete);
    assert_mono_16k(&a, 16_000, 1, 24_000);
    assert_eq!(a.samples[..], reference()[..24_000]);
    assert_one_warning(&a, "truncated.wav: incomplete audio");
    assert!(a.warnings[0].contains("7.100 s") && a.warnings[0].contains("1.500 s"));
}

#[test]
fn silence_is_a_warning() {
    let a = load("silence.wav");
    assert_mono_16k(&a, 16_000, 1, 16_000);
    assert_one_warning(&a, "silent");
}

#[test]
fn empty_wav_is_an_error() {
    let err = load_audio(&audio_fixture("empty.wav")).unwrap_err();
    assert!(matches!(err, AudioError::Empty { .. }), "{err:?}");
    assert!(err.to_string().contains("empty.wav"));
}

#[test]
fn text_file_is_not_audio() {
    let err = load_audio(&audio_fixture("not-audio.wav")).unwrap_err();
    assert!(matches!(err, AudioError::NotAudio { .. }), "{err:?}");
    assert!(
        err.to_string().contains("not-audio.wav: not an audio file"),
        "{err}"
    );
}

#[test]
fn nan_sample_is_located() {
    let err = load_audio(&audio_fixture("nan.wav")).unwrap_err();
    match &err {
        AudioError::NonFinite {
            frame,
            time_s,
            value,
            ..
        } => {
            assert_eq!((*frame, value.as_str()), (4000, "NaN"));
            assert!((time_s - 0.25).abs() < 1e-12);
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("0.2500 s"), "{err}");
}

#[test]
fn missing_file_and_directory() {
    let err = load_audio(&audio_fixture("no-such-file.wav")).unwrap_err();
    assert!(matches!(err, AudioError::NotFound { .. }), "{err:?}");
    assert!(err.to_string().contains("no-such-file.wav: file not found"));
    let err = load_audio(&audio_fixture("")).unwrap_err();
    assert!(matches!(err, AudioError::Unreadable { .. }), "{err:?}");
}

/// The five LibriVox clips are 16 kHz mono FLAC and decode without warnings.
#[test]
fn librivox_clips_decode() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/librivox");
    let mut total = 0.0;
    for stem in ["0870", "0880", "0890", "0920", "0930"] {
        let a = load_audio(&dir.join(format!("austen-{stem}.flac"))).unwrap();
        assert_eq!((a.source_rate, a.source_channels), (16_000, 1));
        assert!(a.warnings.is_empty(), "{:?}", a.warnings);
        total += a.duration_s;
    }
    assert!((total - 24.7).abs() < 0.1, "total {total}");
}
