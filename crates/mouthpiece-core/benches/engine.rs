//! Engine cost: one 10 ms hop of one stream, and offline throughput.
//!
//! `cargo bench -p mouthpiece-core --bench engine`. Models of the paper's size (200 hidden), the
//! built-in live model's (256 hidden) and two stacked layers of 256 (`train --set layers=2`),
//! d = 6, and offline the offline lip-sync model's (256 hidden each way,
//! `models/offline.safetensors`), with seeded weights: inference cost does not depend on the
//! weights' values.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use mouthpiece_core::features::synth::speech_like;
use mouthpiece_core::{sync_samples, EngineConfig, LipSync, Model};

/// The live networks measured, `(hidden, layers)`: the paper's, the built-in model's, and two
/// stacked layers of the built-in model's size.
const LIVE_SHAPES: [(usize, usize); 3] = [(200, 1), (256, 1), (256, 2)];

/// A benchmark name's description of a live network.
fn shape_name((hidden, layers): (usize, usize)) -> String {
    match layers {
        1 => format!("{hidden} hidden"),
        n => format!("{n} layers × {hidden} hidden"),
    }
}

fn hop(c: &mut Criterion) {
    let audio = speech_like(16_000, 10.0, 1);
    let mut group = c.benchmark_group("stream");
    group.throughput(Throughput::Elements(1));
    for shape in LIVE_SHAPES {
        let model = Model::seeded_layers(shape.0, 6, shape.1, 1);
        let mut engine = LipSync::new(&model, EngineConfig::default()).unwrap();
        // Warm up past the start-up frames so every hop runs the full pipeline.
        engine.push(&audio[..16_000], |_| {});
        let mut offset = 16_000;
        group.bench_function(format!("one 10 ms hop ({})", shape_name(shape)), |b| {
            b.iter(|| {
                if offset + 160 > audio.len() {
                    offset = 16_000;
                }
                let mut n = 0;
                engine.push(&audio[offset..offset + 160], |_| n += 1);
                offset += 160;
                n
            })
        });
    }
    group.finish();
}

fn offline(c: &mut Criterion) {
    let seconds = 10.0f32;
    let audio = speech_like(16_000, seconds, 2);
    let mut group = c.benchmark_group("offline");
    group.sample_size(10);
    group.throughput(Throughput::Elements(seconds as u64));
    let live = LIVE_SHAPES.map(|s| (shape_name(s), Model::seeded_layers(s.0, 6, s.1, 1)));
    let offline = (
        "offline, 2 × 256 hidden".to_string(),
        Model::seeded_offline(256, 1),
    );
    for (size, model) in live.into_iter().chain([offline]) {
        let name = format!("10 s of audio, one core, {size} (elements = audio seconds)");
        group.bench_function(name, |b| {
            b.iter_batched(
                || audio.clone(),
                |a| sync_samples(&model, EngineConfig::default(), &a).unwrap(),
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, hop, offline);
criterion_main!(benches);
