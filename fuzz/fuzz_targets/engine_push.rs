//! The engine's push path: arbitrary samples (NaN, infinities, huge values) in arbitrary chunks
//! at any supported rate never panic, and produce the same events as one offline call.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use mouthpiece_core::fps::SUPPORTED_FPS;
use mouthpiece_core::{sync_samples, EngineConfig, LipSync, Model};

const RATES: [u32; 4] = [16_000, 8_000, 44_100, 48_000];

fn model() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| Model::seeded(16, 6, 1))
}

fuzz_target!(|data: &[u8]| {
    let Some((&selector, bytes)) = data.split_first() else {
        return;
    };
    let config = EngineConfig {
        fps: SUPPORTED_FPS[selector as usize % SUPPORTED_FPS.len()],
        input_rate: RATES[(selector as usize / SUPPORTED_FPS.len()) % RATES.len()],
    };
    let samples: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    let mut engine = LipSync::new(model(), config).expect("supported configuration");
    let mut streamed = Vec::new();
    for chunk in samples.chunks(1 + selector as usize * 7) {
        engine.push(chunk, |e| streamed.push(e.to_owned()));
    }
    engine.finish(|e| streamed.push(e.to_owned()));
    let offline = sync_samples(model(), config, &samples).expect("supported configuration");
    assert_eq!(streamed.len(), offline.len());
    for (a, b) in streamed.iter().zip(&offline) {
        assert_eq!((a.frame, a.viseme), (b.frame, b.viseme));
    }
});
