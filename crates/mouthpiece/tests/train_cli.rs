//! `mouthpiece train` end to end on the repository's LibriVox fixture (five files with
//! forced-aligned phones): what it writes, what it refuses, resuming, determinism, and signal
//! augmentation.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{arg, mouthpiece, printed};

use mouthpiece_core::Model;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/librivox")
}

fn train(out: &Path, extra: &[&str]) -> Output {
    let corpus = corpus();
    let mut args = vec![
        "train",
        corpus.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--quiet",
        "--recipe",
        "paper",
    ];
    args.extend_from_slice(extra);
    mouthpiece(&args)
}

/// Trains into `model` with the `extra` arguments, checks that it succeeded and loads it.
fn trained(model: &Path, extra: &[&str]) -> Model {
    let out = train(model, extra);
    assert!(out.status.success(), "{}", printed(&out));
    Model::from_bytes(&std::fs::read(model).unwrap()).unwrap()
}

#[test]
fn trains_a_usable_model_and_refuses_to_overwrite_it() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.safetensors");
    let out = train(&model, &["--epochs", "2"]);
    assert!(out.status.success(), "{}", printed(&out));
    assert!(printed(&out).contains("best epoch"), "{}", printed(&out));
    assert!(
        printed(&out).contains("% (the decided 24 fps tracks)"),
        "{}",
        printed(&out)
    );
    let loaded = Model::from_bytes(&std::fs::read(&model).unwrap()).unwrap();
    assert_eq!(loaded.metadata().hidden, 200);
    assert_eq!(loaded.metadata().shift, 6);
    let provenance = serde_json::to_string(&loaded.metadata().provenance).unwrap();
    assert!(provenance.contains("\"paper\""), "{provenance}");

    let again = train(&model, &["--epochs", "2"]);
    assert!(!again.status.success());
    assert!(printed(&again).contains("--force"), "{}", printed(&again));
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_resume_continues() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (
        dir.path().join("a.safetensors"),
        dir.path().join("b.safetensors"),
    );
    assert!(train(&a, &["--epochs", "2", "--seed", "4"])
        .status
        .success());
    // b: one epoch, then resumed to two.
    assert!(train(&b, &["--epochs", "1", "--seed", "4"])
        .status
        .success());
    let resumed = train(&b, &["--epochs", "2", "--seed", "4", "--resume"]);
    assert!(resumed.status.success(), "{}", printed(&resumed));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn augmentation_adds_copies_and_is_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("aug.safetensors");
    let augment = "speed,vtlp,noise,reverb,phone,copies=2";
    let loaded = trained(&model, &["--epochs", "1", "--augment", augment]);
    let recipe = &loaded.metadata().provenance["recipe"];
    assert_eq!(recipe["augment"]["copies"], 2, "{recipe}");

    let bad = train(&dir.path().join("x.safetensors"), &["--augment", "echo"]);
    assert!(!bad.status.success());
    assert!(
        printed(&bad).contains("unknown perturbation \"echo\""),
        "{}",
        printed(&bad)
    );
}

#[test]
fn past_only_deltas_and_shift_zero_give_the_lowest_latency() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("d0.safetensors");
    let loaded = trained(
        &model,
        &["--epochs", "1", "--past-only-deltas", "--set", "shift=0"],
    );
    assert!(loaded.metadata().features.past_only_deltas);
    assert_eq!(loaded.shift(), 0);
    // 12.5 ms of window + no shift + the 30 ms noise filter.
    assert!(
        (loaded.latency_ms() - 42.5).abs() < 1e-9,
        "{}",
        loaded.latency_ms()
    );
    // And the engine runs it, streaming as offline.
    let clip = corpus().join("austen-0880.flac");
    let sync = mouthpiece(&["sync", arg(&clip), "--model", arg(&model)]);
    assert!(sync.status.success(), "{}", printed(&sync));
    assert!(String::from_utf8_lossy(&sync.stdout).lines().count() > 2);
}

#[test]
fn stacked_layers_train_stream_and_say_so_at_the_same_latency() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("l2.safetensors");
    let extra = ["--epochs", "1", "--set", "layers=2", "--set", "hidden=32"];
    let loaded = trained(&model, &extra);
    assert_eq!(loaded.metadata().layers, 2);
    assert_eq!(loaded.weights().upper_layers.len(), 1);
    assert!(
        (loaded.latency_ms() - 122.5).abs() < 1e-9,
        "{}",
        loaded.latency_ms()
    );
    let info = mouthpiece(&["info", "-m", arg(&model)]);
    assert!(
        printed(&info).contains("network:      2-layer LSTM, 28 inputs, 32 hidden"),
        "{}",
        printed(&info)
    );
    let clip = corpus().join("austen-0880.flac");
    let sync = mouthpiece(&["sync", arg(&clip), "--model", arg(&model)]);
    assert!(sync.status.success(), "{}", printed(&sync));
    assert!(String::from_utf8_lossy(&sync.stdout).lines().count() > 2);
    // Fine-tuning keeps the model's shape, whatever the (paper) recipe says.
    let tuned_path = dir.path().join("tuned.safetensors");
    let tune = train(&tuned_path, &["--epochs", "1", "--init", arg(&model)]);
    assert!(tune.status.success(), "{}", printed(&tune));
    let tuned = Model::from_bytes(&std::fs::read(&tuned_path).unwrap()).unwrap();
    assert_eq!((tuned.metadata().layers, tuned.metadata().hidden), (2, 32));
    let both = [
        "--force",
        "--set",
        "layers=2",
        "--set",
        "bidirectional=true",
    ];
    let offline = train(&model, &both);
    assert!(!offline.status.success());
    assert!(
        printed(&offline).contains("bidirectional"),
        "{}",
        printed(&offline)
    );
}

#[test]
fn an_epoch_average_exports_the_mean_of_the_last_epochs_models() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.safetensors");
    let extra = [
        "--epochs",
        "3",
        "--keep-epochs",
        "--set",
        "epoch_average=2",
        "--set",
        "hidden=32",
    ];
    let out = train(&model, &extra);
    assert!(out.status.success(), "{}", printed(&out));
    assert!(
        printed(&out).contains("exported the mean of epochs 2–3: validation accuracy"),
        "{}",
        printed(&out)
    );
    let weights = |name: &str| {
        let bytes = std::fs::read(dir.path().join(name)).unwrap();
        Model::from_bytes(&bytes).unwrap().weights().clone()
    };
    let (two, three) = (
        weights("m.epoch2.safetensors"),
        weights("m.epoch3.safetensors"),
    );
    // Each weight the mean of the two epochs' (computed here in f64, rounded once).
    let mean = |a: &[f32], b: &[f32]| -> Vec<f32> {
        a.iter()
            .zip(b)
            .map(|(&x, &y)| ((f64::from(x) + f64::from(y)) / 2.0) as f32)
            .collect()
    };
    let exported = weights("m.safetensors");
    assert_ne!(two.weight_ih, three.weight_ih);
    assert_eq!(exported.weight_ih, mean(&two.weight_ih, &three.weight_ih));
    assert_eq!(exported.weight_hh, mean(&two.weight_hh, &three.weight_hh));
    assert_eq!(exported.bias_ih, mean(&two.bias_ih, &three.bias_ih));
    assert_eq!(
        exported.output_weight,
        mean(&two.output_weight, &three.output_weight)
    );
    assert_eq!(
        exported.output_bias,
        mean(&two.output_bias, &three.output_bias)
    );
    let info = mouthpiece(&["info", "-m", arg(&model)]);
    assert!(
        printed(&info).contains("; exported: the mean of epochs 2–3 (validation accuracy"),
        "{}",
        printed(&info)
    );
}

#[test]
fn keep_epochs_writes_every_epochs_model_and_the_best_is_the_output() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.safetensors");
    let out = train(&model, &["--epochs", "2", "--keep-epochs"]);
    assert!(out.status.success(), "{}", printed(&out));
    let best = printed(&out)
        .split("best epoch ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next()?.parse::<usize>().ok())
        .expect("the summary names the best epoch");
    let clip = corpus().join("austen-0880.flac");
    let cues = |m: &Path| {
        let sync = mouthpiece(&["sync", arg(&clip), "--model", arg(m)]);
        assert!(sync.status.success(), "{}", printed(&sync));
        sync.stdout
    };
    for epoch in 1..=2 {
        let path = dir.path().join(format!("m.epoch{epoch}.safetensors"));
        let loaded = Model::from_bytes(&std::fs::read(&path).unwrap()).unwrap();
        assert_eq!(loaded.metadata().provenance["epoch"]["epoch"], epoch);
        if epoch == best {
            assert_eq!(cues(&path), cues(&model), "epoch {epoch} is the best");
        }
    }
    // An earlier run's epoch models are not overwritten unasked.
    std::fs::remove_file(&model).unwrap();
    let again = train(&model, &["--epochs", "1", "--keep-epochs", "--resume"]);
    assert!(again.status.success(), "{}", printed(&again));
    std::fs::remove_file(&model).unwrap();
    let refused = train(&model, &["--epochs", "1", "--keep-epochs"]);
    assert!(!refused.status.success());
    assert!(
        printed(&refused).contains("m.epoch1.safetensors exists: pass --force"),
        "{}",
        printed(&refused)
    );
    // Starting over removes them all: a shorter run leaves none of the longer one's.
    let shorter = train(&model, &["--epochs", "1", "--keep-epochs", "--force"]);
    assert!(shorter.status.success(), "{}", printed(&shorter));
    assert!(dir.path().join("m.epoch1.safetensors").exists());
    assert!(!dir.path().join("m.epoch2.safetensors").exists());
}
