//! The streaming engine against its offline form, and its timing rules.

use mouthpiece_core::features::{extract_features, FeatureMatrix};
use mouthpiece_core::{sync_samples, EngineConfig, Fps, LipSync, Model, OwnedVisemeEvent, Viseme};
use proptest::prelude::*;

/// A deterministic speech-like test signal: voiced bursts with pauses, varying pitch and level.
fn test_signal(seconds: f64, rate: u32) -> Vec<f32> {
    let n = (seconds * rate as f64) as usize;
    let mut noise = 0x2545_F491_4F6C_DD1Du64;
    (0..n)
        .map(|i| {
            let t = i as f64 / rate as f64;
            noise ^= noise << 13;
            noise ^= noise >> 7;
            noise ^= noise << 17;
            let hiss = (noise >> 40) as f64 / (1u64 << 24) as f64 - 0.5;
            let syllable = (t * 4.0).fract();
            let envelope = if syllable < 0.7 {
                (syllable * std::f64::consts::PI / 0.7).sin()
            } else {
                0.0
            };
            let f0 = 110.0 + 40.0 * (t * 1.3).sin();
            let voice: f64 = (1..8)
                .map(|h| (2.0 * std::f64::consts::PI * f0 * h as f64 * t).sin() / h as f64)
                .sum();
            let fricative = if (t * 2.0).fract() > 0.8 { hiss } else { 0.0 };
            (0.3 * envelope * voice * (0.5 + 0.5 * (t * 0.7).cos()) + 0.2 * fricative) as f32
        })
        .collect()
}

/// A seeded random model whose normalisation fits the test signal, so its predictions vary
/// (identity normalisation would saturate the LSTM into one constant viseme).
fn model() -> Model {
    let seeded = Model::seeded(24, 6, 42);
    let meta = seeded.metadata().clone();
    let features = extract_features(&meta.features, &test_signal(3.0, 16_000)).unwrap();
    let (mean, std) = column_stats(&features);
    Model::new(meta, mean, std, seeded.weights().clone()).unwrap()
}

fn column_stats(m: &FeatureMatrix) -> (Vec<f32>, Vec<f32>) {
    let n = m.frames as f32;
    let mean: Vec<f32> = (0..m.dim)
        .map(|d| m.rows().map(|r| r[d]).sum::<f32>() / n)
        .collect();
    let std = (0..m.dim)
        .map(|d| {
            (m.rows().map(|r| (r[d] - mean[d]).powi(2)).sum::<f32>() / n)
                .sqrt()
                .max(1e-3)
        })
        .collect();
    (mean, std)
}

fn streamed(
    model: &Model,
    config: EngineConfig,
    samples: &[f32],
    cuts: &[usize],
) -> Vec<OwnedVisemeEvent> {
    let mut engine = LipSync::new(model, config).unwrap();
    let mut events = Vec::new();
    let mut start = 0;
    for &cut in cuts {
        let end = (start + cut).min(samples.len());
        engine.push(&samples[start..end], |e| events.push(e.to_owned()));
        start = end;
    }
    engine.push(&samples[start..], |e| events.push(e.to_owned()));
    engine.finish(|e| events.push(e.to_owned()));
    events
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn streaming_equals_offline_for_any_chunking(cuts in proptest::collection::vec(0usize..3000, 0..40)) {
        let model = model();
        let config = EngineConfig::default();
        let samples = test_signal(2.0, 16_000);
        let offline = sync_samples(&model, config, &samples).unwrap();
        prop_assert_eq!(streamed(&model, config, &samples, &cuts), offline);
    }

    #[test]
    fn resampled_streaming_equals_offline(cuts in proptest::collection::vec(0usize..5000, 0..20)) {
        let model = model();
        let config = EngineConfig { input_rate: 44_100, ..EngineConfig::default() };
        let samples = test_signal(1.5, 44_100);
        let offline = sync_samples(&model, config, &samples).unwrap();
        prop_assert_eq!(streamed(&model, config, &samples, &cuts), offline);
    }
}

#[test]
fn one_event_per_frame_in_order_covering_the_clip() {
    let model = model();
    for fps in [24, 25, 30, 60] {
        let config = EngineConfig {
            fps: Fps::from(fps),
            ..EngineConfig::default()
        };
        let samples = test_signal(1.37, 16_000);
        let events = sync_samples(&model, config, &samples).unwrap();
        let expected = (samples.len() as u64 * fps as u64 / 16_000) as usize;
        assert_eq!(events.len(), expected, "{fps} fps");
        for (k, e) in events.iter().enumerate() {
            assert_eq!(e.frame, k as u64);
            assert_eq!(e.time, k as f64 / fps as f64);
            assert!((e.probabilities.iter().sum::<f32>() - 1.0).abs() < 1e-4);
        }
    }
}

#[test]
fn same_input_same_output() {
    let model = model();
    let samples = test_signal(1.0, 16_000);
    let a = sync_samples(&model, EngineConfig::default(), &samples).unwrap();
    let b = sync_samples(&model, EngineConfig::default(), &samples).unwrap();
    assert_eq!(a, b);
}

#[test]
fn engine_is_reusable_after_finish() {
    let model = model();
    let samples = test_signal(0.8, 16_000);
    let mut engine = LipSync::new(&model, EngineConfig::default()).unwrap();
    let run = |engine: &mut LipSync| {
        let mut events = Vec::new();
        engine.push(&samples, |e| events.push(e.to_owned()));
        engine.finish(|e| events.push(e.to_owned()));
        events
    };
    let first = run(&mut engine);
    assert_eq!(run(&mut engine), first);
}

#[test]
fn no_single_frame_visemes_in_output() {
    let model = model();
    let events = sync_samples(&model, EngineConfig::default(), &test_signal(5.0, 16_000)).unwrap();
    let frames: Vec<Viseme> = events.iter().map(|e| e.viseme).collect();
    let runs = mouthpiece_core::animator::run_lengths(&frames);
    assert!(
        runs.len() > 5,
        "the test model should change viseme: {runs:?}"
    );
    assert!(
        runs[..runs.len() - 1].iter().all(|&(_, n)| n >= 2),
        "{runs:?}"
    );
}

#[test]
fn latency_is_the_papers_for_its_configuration() {
    let model = model();
    // 32.5 ms feature lookahead + 6 × 10 ms shift + 3 × 10 ms noise filter.
    assert!((model.latency_ms() - 122.5).abs() < 1e-9);
    let engine = LipSync::new(&model, EngineConfig::default()).unwrap();
    assert!((engine.latency_ms(&model) - 122.5).abs() < 1e-9);
}

/// NTSC rates are exact fractions: 29.97 fps is 30000/1001, so 34 s hold ⌊34 · 30000/1001⌋ =
/// 1018 frames (at 30 fps: 1020), and frame 1001 starts at 1001 · 1001/30000 s.
#[test]
fn ntsc_frames_are_counted_and_timed_exactly() {
    let model = model();
    let config = EngineConfig {
        fps: Fps::ntsc(30),
        ..EngineConfig::default()
    };
    let events = sync_samples(&model, config, &test_signal(34.0, 16_000)).unwrap();
    assert_eq!(events.len(), 1018);
    assert_eq!(events[1001].time, 1001.0 * 1001.0 / 30000.0);
    for (k, e) in events.iter().enumerate() {
        assert_eq!(e.frame, k as u64);
        assert_eq!(e.time, (k as f64 * 1001.0) / 30000.0);
    }
    for fps in [Fps::ntsc(24), Fps::ntsc(60)] {
        let config = EngineConfig {
            fps,
            ..EngineConfig::default()
        };
        let n = sync_samples(&model, config, &test_signal(2.0, 16_000))
            .unwrap()
            .len();
        assert_eq!(n as u64, fps.frames_in(32_000, 16_000), "{fps}");
    }
}

#[test]
fn unsupported_frame_rate_is_refused() {
    let err = LipSync::new(
        &model(),
        EngineConfig {
            fps: Fps::from(13),
            ..EngineConfig::default()
        },
    )
    .err()
    .unwrap();
    assert_eq!(
        err.to_string(),
        "unsupported output frame rate 13 fps (supported: 12, 23.976, 24, 25, 29.97, 30, 50, 59.94, \
         60)"
    );
}

#[test]
fn empty_and_tiny_inputs() {
    let model = model();
    assert!(sync_samples(&model, EngineConfig::default(), &[])
        .unwrap()
        .is_empty());
    // 50 ms holds one 24 fps frame.
    assert_eq!(
        sync_samples(&model, EngineConfig::default(), &vec![0.0; 800])
            .unwrap()
            .len(),
        1
    );
}

#[test]
fn non_finite_samples_read_as_silence_at_any_rate() {
    let model = model();
    for rate in [16_000, 44_100] {
        let config = EngineConfig {
            input_rate: rate,
            ..EngineConfig::default()
        };
        let clean = test_signal(1.0, rate);
        let mut dirty = clean.clone();
        let mut zeroed = clean.clone();
        for i in (0..dirty.len()).step_by(997) {
            dirty[i] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY][i % 3];
            zeroed[i] = 0.0;
        }
        let a = sync_samples(&model, config, &dirty).unwrap();
        assert!(a
            .iter()
            .all(|e| e.probabilities.iter().all(|p| p.is_finite())));
        assert_eq!(
            a,
            sync_samples(&model, config, &zeroed).unwrap(),
            "{rate} Hz"
        );
    }
}

/// Regression (found by the `engine_push` fuzz target): values near `f32::MAX` made rubato's FFT
/// overflow and panic when the input was resampled.
#[test]
fn huge_samples_do_not_break_resampling() {
    let model = model();
    let config = EngineConfig {
        input_rate: 8_000,
        ..EngineConfig::default()
    };
    let samples: Vec<f32> = (0..8_000)
        .map(|i| if i % 3 == 0 { f32::MAX } else { -3.0e38 })
        .collect();
    let events = sync_samples(&model, config, &samples).unwrap();
    assert_eq!(events.len(), 24);
    assert!(events
        .iter()
        .all(|e| e.probabilities.iter().all(|p| p.is_finite())));
}
