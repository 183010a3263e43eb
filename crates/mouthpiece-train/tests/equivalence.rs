//! The trainer's candle forward pass and the engine's inference (`Lstm::step` on the model as
//! exported and re-read from bytes) compute the same logits.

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
    let mut rng = Rng::new(11);
    // Trained-looking weights are larger than the initial ones: scale them up so the gates
    // saturate sometimes, where rounding differences would show.
    let mut weights = Network::init(F, 200, NUM_VISEMES, &mut rng)
        .unwrap()
        .to_weights()
        .unwrap();
    for w in weights.weight_ih.iter_mut().chain(&mut weights.weight_hh) {
        *w *= 4.0;
    }
    let net = Network::from_weights(&weights).unwrap();
    let norm = NormStats {
        mean: (0..F).map(|k| k as f32 * 0.1).collect(),
        std: (0..F).map(|k| 2.0 + k as f32 * 0.3).collect(),
    };
    let model = export_model(
        &weights,
        &norm,
        &Default::default(),
        ModelOutputs::Visemes,
        6,
        Default::default(),
    )
    .unwrap();
    let model = Model::from_bytes(&model.to_bytes()).unwrap();

    // Three sequences of 5 s (500 steps) in one batch.
    let (steps, batch) = (500, 3);
    let raw: Vec<Vec<f32>> = (0..batch)
        .map(|_| random_features(steps, &mut rng))
        .collect();
    let mut inputs = vec![0.0f32; steps * batch * (F + 1)];
    for (b, seq) in raw.iter().enumerate() {
        for t in 0..steps {
            let row = &mut inputs[(t * batch + b) * (F + 1)..(t * batch + b + 1) * (F + 1)];
            for k in 0..F {
                row[k] = (seq[t * F + k] - norm.mean[k]) * (1.0 / norm.std[k]);
            }
            row[F] = 1.0;
        }
    }
    let x = Tensor::from_vec(inputs, (steps, batch, F + 1), &Device::Cpu).unwrap();
    let logits = net
        .forward(&x, None, false)
        .unwrap()
        .to_vec2::<f32>()
        .unwrap();

    let lstm = Lstm::new(model.weights());
    let inv_std: Vec<f32> = model.norm_std().iter().map(|s| 1.0 / s).collect();
    let mut worst = 0.0f32;
    for (b, seq) in raw.iter().enumerate() {
        let mut state = lstm.new_state();
        let mut out = vec![0.0; NUM_VISEMES];
        for t in 0..steps {
            let normed: Vec<f32> = (0..F)
                .map(|k| (seq[t * F + k] - model.norm_mean()[k]) * inv_std[k])
                .collect();
            lstm.step(&mut state, &normed, &mut out);
            for (a, e) in logits[t * batch + b].iter().zip(&out) {
                worst = worst.max((a - e).abs());
            }
        }
    }
    eprintln!("largest logit difference over 3 × 5 s: {worst:e}");
    assert!(worst < 1e-4, "largest logit difference {worst}");
}
