//! How much the input conditioner makes features independent of the input level.
//!
//! ```text
//! cargo run --release -p mouthpiece-core --example conditioner_effect [-- FILE]
//! ```
//!
//! FILE is a 16 kHz mono 16-bit WAV or headerless little-endian 16-bit PCM; without it a
//! synthetic speech-like signal (`features::synth::speech_like`, 20 s) is used. The clip is played
//! at −30, −20, −10, 0 and +6 dB (clamped to [−1, 1], as an ADC would) and, with the conditioner
//! on and off, each level's features are compared with the 0 dB clip's: the mean over frames and
//! dimensions of |f − f_0dB| / std_0dB, each dimension scaled by its standard deviation over the
//! 0 dB clip. 0 means level-independent; 1 means errors as large as the features' own spread.

use std::process::ExitCode;

use mouthpiece_core::features::{extract_features, synth, FeatureConfig, FeatureMatrix};
use mouthpiece_core::SAMPLE_RATE;

const GAINS_DB: [f32; 5] = [-30.0, -20.0, -10.0, 0.0, 6.0];

fn main() -> ExitCode {
    let (name, clip) = match std::env::args().nth(1) {
        Some(path) => match read_pcm16(&path) {
            Ok(x) => (path, x),
            Err(e) => {
                eprintln!("{path}: {e}");
                return ExitCode::FAILURE;
            }
        },
        None => (
            "synthetic speech-like, 20 s".to_owned(),
            synth::speech_like(16_000, 20.0, 1),
        ),
    };
    println!("clip: {name} ({:.1} s)", clip.len() as f64 / 16_000.0);
    println!(
        "mean |f − f(0 dB)| / std(0 dB): all 28 dims | c0, logE and their deltas | the other 24"
    );
    println!(
        "{:>8}  {:>26}  {:>26}",
        "gain dB", "conditioner on", "conditioner off"
    );
    let on = measure(&clip, true);
    let off = measure(&clip, false);
    for ((g, a), b) in GAINS_DB.iter().zip(&on).zip(&off) {
        println!(
            "{g:>8.0}  {:>7.3} {:>8.3} {:>8.3}  {:>7.3} {:>8.3} {:>8.3}",
            a[0], a[1], a[2], b[0], b[1], b[2]
        );
    }
    ExitCode::SUCCESS
}

/// For each gain: [all dims, level dims, other dims] scaled mean absolute difference.
fn measure(clip: &[f32], conditioner: bool) -> Vec<[f64; 3]> {
    let mut config = FeatureConfig::default();
    config.conditioner.enabled = conditioner;
    let at = |db: f32| {
        let g = 10f32.powf(db / 20.0);
        let x: Vec<f32> = clip.iter().map(|v| (v * g).clamp(-1.0, 1.0)).collect();
        extract_features(&config, &x).expect("default config is valid")
    };
    let reference = at(0.0);
    let std = column_std(&reference);
    let level_dims = [
        0,
        config.n_mfcc,
        config.base_dim(),
        config.base_dim() + config.n_mfcc,
    ];
    GAINS_DB
        .iter()
        .map(|&db| {
            let m = at(db);
            let err = |keep: &dyn Fn(usize) -> bool| scaled_error(&m, &reference, &std, keep);
            [
                err(&|_| true),
                err(&|d| level_dims.contains(&d)),
                err(&|d| !level_dims.contains(&d)),
            ]
        })
        .collect()
}

fn column_std(m: &FeatureMatrix) -> Vec<f64> {
    (0..m.dim)
        .map(|d| {
            let col = m.rows().map(|r| f64::from(r[d]));
            let mean = col.clone().sum::<f64>() / m.frames as f64;
            let var = col.map(|v| (v - mean).powi(2)).sum::<f64>() / m.frames as f64;
            var.sqrt().max(1e-9)
        })
        .collect()
}

fn scaled_error(
    m: &FeatureMatrix,
    r: &FeatureMatrix,
    std: &[f64],
    keep: &dyn Fn(usize) -> bool,
) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for (a, b) in m.rows().zip(r.rows()) {
        for d in (0..m.dim).filter(|&d| keep(d)) {
            sum += (f64::from(a[d]) - f64::from(b[d])).abs() / std[d];
            n += 1;
        }
    }
    sum / n as f64
}

/// 16-bit mono PCM: a WAV file (16 kHz, 1 channel, 16 bits; read with hound) or raw
/// little-endian samples.
fn read_pcm16(path: &str) -> Result<Vec<f32>, Box<dyn std::error::Error>> {
    let bytes = std::fs::read(path)?;
    let scale = |s: i16| f32::from(s) / 32768.0;
    if !bytes.starts_with(b"RIFF") {
        let raw = bytes
            .chunks_exact(2)
            .map(|b| i16::from_le_bytes([b[0], b[1]]));
        return Ok(raw.map(scale).collect());
    }
    let reader = hound::WavReader::new(&bytes[..])?;
    let spec = reader.spec();
    if (
        spec.channels,
        spec.sample_rate,
        spec.bits_per_sample,
        spec.sample_format,
    ) != (1, SAMPLE_RATE, 16, hound::SampleFormat::Int)
    {
        return Err("needs 16 kHz mono 16-bit PCM".into());
    }
    let samples = reader.into_samples::<i16>().map(|s| s.map(scale));
    Ok(samples.collect::<Result<_, _>>()?)
}
