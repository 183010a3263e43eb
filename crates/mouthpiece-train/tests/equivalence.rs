//! The trainer's candle forward pass and the engine's inference (`Lstm::run`, which equals
//! `Lstm::step` frame by frame, on the model as exported and re-read from bytes) compute the
//! same logits, for live (one layer or stacked) and offline (bidirectional) networks.

use candle_core::{Device, Tensor};
use mouthpiece_core::model::Lstm;
use mouthpiece_core::{Model, ModelOutputs, NUM_VISEMES};
use mouthpiece_train::export::export_model;
use mouthpiece_train::network::Network;
use mouthpiece_train::rng::Rng;
use mouthpiece_train::NormStats;

const F: usize = 28;

/// Random raw "features" of `steps` frames: a slowly varying signal plus noise, at roughly the
/// scale of real MFCCs, so the LSTM state moves through a realistic range.
fn random_features(steps: usize, rng: &mut Rng) -> Vec<f32> {
    (0..steps * F)
        .map(|i| ((i / F) as f32 * 0.05 + (i % F) as f32).sin() * 8.0 + rng.symmetric(3.0))
        .collect()
}

#[test]
fn candle_forward_matches_engine_lstm_step() {
    let worst = compare(false, 1, &[500, 500, 500]);
    eprintln!("largest logit difference over 3 × 5 s: {worst:e}");
    assert!(worst < 1e-4, "largest logit difference {worst}");
}

/// An offline model: the trainer's batch (sequences of different lengths, padded, each read
/// backwards from its own end) against `Lstm::run` on each sequence alone.
#[test]
fn bidirectional_forward_matches_engine_lstm_run() {
    let worst = compare(true, 1, &[500, 320, 41]);
    eprintln!("largest logit difference, bidirectional: {worst:e}");
    assert!(worst < 1e-4, "largest logit difference {worst}");
}

/// Two stacked layers, written to a model file and read back.
#[test]
fn stacked_forward_matches_engine_lstm_step() {
    let worst = compare(false, 2, &[500, 500]);
    eprintln!("largest logit difference, two layers: {worst:e}");
    assert!(worst < 1e-4, "largest logit difference {worst}");
}

/// The largest logit difference between the trainer's forward pass over one padded batch of
/// sequences of `lengths` steps and the exported model's inference on each sequence.
fn compare(bidirectional: bool, layers: usize, lengths: &[usize]) -> f32 {
    let mut rng = Rng::new(11);
    // Trained-looking weights are larger than the initial ones: scale them up so the gates
    // saturate sometimes, where rounding differences would show.
    let mut weights = Network::init(F, 200, NUM_VISEMES, bidirectional, layers, &mut rng)
        .unwrap()
        .to_weights()
        .unwrap();
    for w in weights.weight_ih.iter_mut().chain(&mut weights.weight_hh) {
        *w *= 4.0;
    }
    for d in weights.reverse.iter_mut().chain(&mut weights.upper_layers) {
        d.weight_ih
            .iter_mut()
            .chain(&mut d.weight_hh)
            .for_each(|w| *w *= 4.0);
    }
    let net = Network::from_weights(&weights).unwrap();
    let norm = NormStats {
        mean: (0..F).map(|k| k as f32 * 0.1).collect(),
        std: (0..F).map(|k| 2.0 + k as f32 * 0.3).collect(),
    };
    let shift = if bidirectional { 0 } else { 6 };
    let model = export_model(
        &weights,
        &norm,
        &Default::default(),
        ModelOutputs::Visemes,
        shift,
        Default::default(),
    )
    .unwrap();
    let model = Model::from_bytes(&model.to_bytes()).unwrap();
    assert_eq!(model.is_offline(), bidirectional);
    assert_eq!(model.metadata().layers, layers);

    let (steps, batch) = (lengths[0], lengths.len());
    let raw: Vec<Vec<f32>> = lengths
        .iter()
        .map(|&n| random_features(n, &mut rng))
        .collect();
    let mut inputs = vec![0.0f32; steps * batch * (F + 1)];
    for (b, seq) in raw.iter().enumerate() {
        for t in 0..steps {
            let row = &mut inputs[(t * batch + b) * (F + 1)..(t * batch + b + 1) * (F + 1)];
            row[F] = 1.0;
            if t * F < seq.len() {
                for k in 0..F {
                    row[k] = (seq[t * F + k] - norm.mean[k]) * (1.0 / norm.std[k]);
                }
            }
        }
    }
    let x = Tensor::from_vec(inputs, (steps, batch, F + 1), &Device::Cpu).unwrap();
    let logits = net
        .forward(&x, lengths, None, false)
        .unwrap()
        .to_vec2::<f32>()
        .unwrap();

    let lstm = Lstm::new(model.weights());
    let inv_std: Vec<f32> = model.norm_std().iter().map(|s| 1.0 / s).collect();
    let mut worst = 0.0f32;
    for (b, seq) in raw.iter().enumerate() {
        let normed: Vec<f32> = seq
            .iter()
            .enumerate()
            .map(|(i, x)| (x - model.norm_mean()[i % F]) * inv_std[i % F])
            .collect();
        let out = lstm.run(&normed);
        for (t, expected) in out.chunks_exact(NUM_VISEMES).enumerate() {
            for (a, e) in logits[t * batch + b].iter().zip(expected) {
                worst = worst.max((a - e).abs());
            }
        }
    }
    worst
}
