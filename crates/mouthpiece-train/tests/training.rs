//! Training a tiny model on generated sequences: deterministic, learning, resumable exactly;
//! and the gradients are those of the loss.

use mouthpiece_core::NUM_VISEMES;
use mouthpiece_train::batch::{build_batch, Segment, TargetMix};
use mouthpiece_train::checkpoint::{self, RunIdentity};
use mouthpiece_train::dataset::TAIL_FRAMES;
use mouthpiece_train::export::export_model;
use mouthpiece_train::network::{weighted_cross_entropy, Network};
use mouthpiece_train::rng::Rng;
use mouthpiece_train::trainer::{train, Schedule, Silent, TrainState};
use mouthpiece_train::{Dataset, NormStats, Recipe, StopReason, Utterance};

const F: usize = 6;

/// Utterances whose features are a noisy class centroid of the label: learnable in a few
/// epochs by a tiny network.
fn generated(n: usize, seed: u64) -> Dataset {
    let mut rng = Rng::new(seed);
    let centroids: Vec<f32> = (0..NUM_VISEMES * F).map(|_| rng.symmetric(1.5)).collect();
    let mut rng = Rng::new(seed + 1);
    let utterances = (0..n)
        .map(|i| {
            let steps = 80 + rng.below(60);
            let mut labels = Vec::with_capacity(steps);
            while labels.len() < steps {
                let v = rng.below(4) as u8 * 3;
                labels.extend(std::iter::repeat_n(v, 4 + rng.below(8)));
            }
            labels.truncate(steps);
            let mut features = Vec::with_capacity((steps + TAIL_FRAMES) * F);
            for t in 0..steps + TAIL_FRAMES {
                for k in 0..F {
                    let c = labels
                        .get(t)
                        .map_or(0.0, |&l| centroids[l as usize * F + k]);
                    features.push(c + rng.symmetric(0.3));
                }
            }
            Utterance {
                name: format!("gen{i}"),
                speaker: "gen".into(),
                source: i,
                features,
                labels,
                phones: Vec::new(),
                soft: Vec::new(),
                taught_only: false,
            }
        })
        .collect();
    Dataset { dim: F, utterances }
}

fn tiny_recipe() -> Recipe {
    Recipe {
        name: "tiny".into(),
        hidden: 8,
        shift: 2,
        learning_rate: 0.02,
        lr_decay: 0.9,
        dropout: 0.2,
        batch_size: 4,
        max_epochs: 3,
        patience: 10,
        grad_clip: Some(5.0),
        ..Recipe::paper()
    }
}

fn fresh_state(recipe: &Recipe, seed: u64, train_set: &Dataset) -> TrainState {
    let net = Network::init(
        F,
        recipe.hidden,
        NUM_VISEMES,
        recipe.bidirectional,
        recipe.layers,
        &mut Rng::derive(seed, "init", 0),
    )
    .unwrap();
    TrainState::new(net, NormStats::compute(train_set), recipe)
}

/// Trains `epochs` epochs from scratch; returns the final state.
fn run(recipe: &Recipe, seed: u64, epochs: usize) -> TrainState {
    let (train_set, val_set) = (generated(12, 1), generated(4, 2));
    let mut state = fresh_state(recipe, seed, &train_set);
    let stop = train(
        &mut state,
        &train_set,
        &val_set,
        Schedule {
            recipe,
            seed,
            max_epochs: epochs,
        },
        &mut Silent,
        &mut |_| Ok(()),
    )
    .unwrap();
    assert_eq!(stop, StopReason::MaxEpochs);
    state
}

fn model_bytes(state: &TrainState, recipe: &Recipe) -> Vec<u8> {
    let best = state.best.as_ref().unwrap();
    // The tiny model's input is not the engine's 28-dimensional frame: export it with a feature
    // configuration of matching size (2 MFCCs + log energy, and their deltas).
    let features = mouthpiece_core::features::FeatureConfig {
        n_mfcc: F / 2 - 1,
        ..Default::default()
    };
    export_model(
        &best.weights,
        &state.norm,
        &features,
        mouthpiece_core::ModelOutputs::Visemes,
        recipe.shift,
        Default::default(),
    )
    .unwrap()
    .to_bytes()
}

#[test]
fn tiny_training_is_deterministic_and_learns() {
    let recipe = tiny_recipe();
    let a = run(&recipe, 7, 2);
    let b = run(&recipe, 7, 2);
    assert_eq!(model_bytes(&a, &recipe), model_bytes(&b, &recipe));
    assert_eq!(
        a.history,
        b.history
            .iter()
            .map(|r| {
                // Timings differ between runs; everything else must not.
                let mut r = r.clone();
                r.train_seconds = a.history[r.epoch - 1].train_seconds;
                r.val_seconds = a.history[r.epoch - 1].val_seconds;
                r
            })
            .collect::<Vec<_>>()
    );
    let (first, second) = (&a.history[0], &a.history[1]);
    assert!(
        second.train_loss < first.train_loss,
        "{} → {}",
        first.train_loss,
        second.train_loss
    );
    assert!(
        second.val_loss < first.val_loss,
        "{} → {}",
        first.val_loss,
        second.val_loss
    );
    let c = run(&recipe, 8, 2);
    assert_ne!(model_bytes(&a, &recipe), model_bytes(&c, &recipe));
}

#[test]
fn resume_continues_exactly() {
    resume_matches_a_straight_run(tiny_recipe(), "plain");
    let averaged = Recipe {
        weight_average: Some(0.9),
        ..tiny_recipe()
    };
    resume_matches_a_straight_run(averaged, "averaged");
    let stacked = Recipe {
        layers: 2,
        weight_average: Some(0.9),
        epoch_average: Some(2),
        ..tiny_recipe()
    };
    resume_matches_a_straight_run(stacked, "two layers, epochs averaged");
}

fn resume_matches_a_straight_run(recipe: Recipe, name: &str) {
    let straight = run(&recipe, 3, 3);

    let dir = std::env::temp_dir().join(format!("mp-resume-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("m.safetensors");
    let (train_set, val_set) = (generated(12, 1), generated(4, 2));
    let identity = RunIdentity {
        recipe: recipe.clone(),
        seed: 3,
        data_fingerprint: "fp".into(),
    };
    let mut state = fresh_state(&recipe, 3, &train_set);
    let mut save = |s: &TrainState| checkpoint::save(&model, s, &identity);
    train(
        &mut state,
        &train_set,
        &val_set,
        Schedule {
            recipe: &recipe,
            seed: 3,
            max_epochs: 2,
        },
        &mut Silent,
        &mut save,
    )
    .unwrap();
    drop(state);
    let mut resumed = checkpoint::load(&model, &identity).unwrap();
    assert_eq!(resumed.epochs_done, 2);
    train(
        &mut resumed,
        &train_set,
        &val_set,
        Schedule {
            recipe: &recipe,
            seed: 3,
            max_epochs: 3,
        },
        &mut Silent,
        &mut |_| Ok(()),
    )
    .unwrap();

    assert_eq!(
        resumed.network.to_weights().unwrap(),
        straight.network.to_weights().unwrap()
    );
    assert_eq!(resumed.adam, straight.adam);
    assert_eq!(resumed.average, straight.average);
    assert_eq!(resumed.recent, straight.recent);
    if recipe.epoch_average.is_some() {
        let span = resumed.recent.as_ref().and_then(|r| r.span());
        assert_eq!(
            span,
            Some((2, 3)),
            "the checkpoint kept epoch 2 for the mean"
        );
    }
    assert_eq!(
        model_bytes(&resumed, &recipe),
        model_bytes(&straight, &recipe)
    );
    let exported = mouthpiece_core::Model::from_bytes(&model_bytes(&resumed, &recipe)).unwrap();
    assert_eq!(exported.metadata().layers, recipe.layers);

    let other = RunIdentity {
        seed: 4,
        ..identity.clone()
    };
    let err = checkpoint::load(&model, &other).unwrap_err().to_string();
    assert!(err.contains("different seed"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_weight_average_is_what_validation_judges_and_export_keeps() {
    let recipe = Recipe {
        weight_average: Some(0.9),
        max_epochs: 2,
        ..tiny_recipe()
    };
    let state = run(&recipe, 5, 2);
    let average = state
        .average
        .as_ref()
        .expect("the recipe asks for an average");
    let judged = state.judged_network().unwrap().to_weights().unwrap();
    let last = state.network.to_weights().unwrap();
    assert_ne!(judged, last, "the average is not the last weights");
    let expected = average.weights(state.adam.step);
    assert_eq!(judged.weight_hh, expected[1]);
    // The best epoch's weights are the average as it was then.
    let best = state.best.as_ref().unwrap();
    if best.epoch == 2 {
        assert_eq!(best.weights, judged);
    }
    assert!(state.history.iter().all(|r| r.val_accuracy > 0.0));
    assert!(state
        .history
        .iter()
        .all(|r| r.val_mouth_class.is_some_and(|m| m > 0.0 && m <= 1.0)));
    // Without the field, nothing is averaged.
    assert!(run(&tiny_recipe(), 5, 1).average.is_none());
}

#[test]
fn early_stopping_keeps_the_best_epoch() {
    let mut recipe = tiny_recipe();
    recipe.patience = 1;
    // A learning rate this high makes validation accuracy fall after the first epochs.
    recipe.learning_rate = 0.5;
    let (train_set, val_set) = (generated(12, 1), generated(4, 2));
    let mut state = fresh_state(&recipe, 5, &train_set);
    let stop = train(
        &mut state,
        &train_set,
        &val_set,
        Schedule {
            recipe: &recipe,
            seed: 5,
            max_epochs: 30,
        },
        &mut Silent,
        &mut |_| Ok(()),
    )
    .unwrap();
    let best = state.best.as_ref().unwrap();
    let top = state
        .history
        .iter()
        .map(|r| r.val_accuracy)
        .fold(0.0, f64::max);
    assert_eq!(best.val_accuracy, top);
    if stop == StopReason::EarlyStopping {
        assert_eq!(state.history.len(), best.epoch + recipe.patience);
    }
}

#[test]
fn gradients_match_finite_differences() {
    check_gradients(false, &[(0, 5), (0, 40), (1, 7), (2, 2), (2, 9), (3, 13)]);
}

/// The backward direction's gradients too, on a batch whose sequences have different lengths
/// (each is reversed within its own length).
#[test]
fn bidirectional_gradients_match_finite_differences() {
    check_gradients(
        true,
        &[
            (0, 5),
            (1, 7),
            (3, 13),
            (3, 40),
            (5, 5),
            (5, 61),
            (6, 7),
            (7, 2),
            (7, 9),
        ],
    );
}

fn check_gradients(bidirectional: bool, picks: &[(usize, usize)]) {
    let shift = usize::from(!bidirectional);
    let data = generated(2, 9);
    let segs = [
        Segment {
            utt: 0,
            first: 0,
            len: 12,
        },
        Segment {
            utt: 1,
            first: 5,
            len: 7,
        },
    ];
    let batch = build_batch(
        &data,
        &segs,
        &[0, 1],
        shift,
        (NUM_VISEMES, 0),
        TargetMix::default(),
    )
    .unwrap();
    let weights = Network::init(F, 3, NUM_VISEMES, bidirectional, 1, &mut Rng::new(4))
        .unwrap()
        .to_weights()
        .unwrap();
    let loss_of = |w: &mouthpiece_core::model::LstmWeights| -> f64 {
        let net = Network::from_weights(w).unwrap();
        let logits = net
            .forward(&batch.inputs, &batch.lengths, None, false)
            .unwrap();
        let loss = weighted_cross_entropy(&logits, &batch.loss_weights).unwrap();
        f64::from(loss.to_scalar::<f32>().unwrap())
    };
    let net = Network::from_weights(&weights).unwrap();
    let logits = net
        .forward(&batch.inputs, &batch.lengths, None, true)
        .unwrap();
    let grads = weighted_cross_entropy(&logits, &batch.loss_weights)
        .unwrap()
        .backward()
        .unwrap();
    let analytic = |i: usize| -> Vec<f32> {
        grads
            .get(net.parameters()[i].as_tensor())
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1()
            .unwrap()
    };
    let eps = 1e-2f32;
    for &(param, index) in picks {
        let mut plus = weights.clone();
        let mut minus = weights.clone();
        *pick(&mut plus, param, index) += eps;
        *pick(&mut minus, param, index) -= eps;
        let numeric = (loss_of(&plus) - loss_of(&minus)) / (2.0 * f64::from(eps));
        let a = f64::from(analytic(param)[index]);
        assert!(
            (a - numeric).abs() < 2e-3 + 0.02 * numeric.abs(),
            "param {param}[{index}]: {a} vs {numeric}"
        );
    }
}

/// Weight `index` of parameter `param`, in `Network::parameters` order (0 weight_ih,
/// 1 weight_hh, 2 bias, 3 output weight; 5–7 the backward direction's weight_ih, weight_hh, bias).
fn pick(w: &mut mouthpiece_core::model::LstmWeights, param: usize, index: usize) -> &mut f32 {
    match param {
        0 => &mut w.weight_ih[index],
        1 => &mut w.weight_hh[index],
        2 => &mut w.bias_ih[index],
        5 => &mut w.reverse.as_mut().unwrap().weight_ih[index],
        6 => &mut w.reverse.as_mut().unwrap().weight_hh[index],
        7 => &mut w.reverse.as_mut().unwrap().bias_ih[index],
        _ => &mut w.output_weight[index],
    }
}
