//! One resampler: a microphone at 44.1 or 48 kHz (the engine resamples what is pushed, in
//! callback-sized chunks) and a file at the same rate (decoded and resampled here) give the same
//! 16 kHz samples, and so the same visemes.

use mouthpiece_core::features::synth::speech_like;
use mouthpiece_core::resample::BlockResampler;
use mouthpiece_core::{EngineConfig, Fps, LipSync, Model, OwnedVisemeEvent, SAMPLE_RATE};
use mouthpiece_io::audio::{decode_audio, Audio};
use mouthpiece_testkit::wav_f32;

/// What a microphone at `rate` delivers, and the same samples decoded from a 32-bit float WAV
/// file.
fn recording(rate: u32) -> (Vec<f32>, Audio) {
    let samples = speech_like(rate, 3.0, 7);
    let file = decode_audio(&wav_f32(rate, &samples), Some("wav"), "talk.wav").unwrap();
    (samples, file)
}

/// Pushes `samples` in `chunk`-sized callbacks, without finishing: a live stream so far.
fn live_events(model: &Model, rate: u32, samples: &[f32], chunk: usize) -> Vec<OwnedVisemeEvent> {
    let config = EngineConfig {
        fps: Fps::from(24),
        input_rate: rate,
    };
    let mut engine = LipSync::new(model, config).unwrap();
    let mut events = Vec::new();
    for part in samples.chunks(chunk) {
        engine.push(part, |e| events.push(e.to_owned()));
    }
    events
}

#[test]
fn microphone_and_file_give_identical_samples() {
    for rate in [44_100, 48_000] {
        let (samples, file) = recording(rate);
        assert_eq!(file.sample_rate, SAMPLE_RATE);
        // The microphone path's resampler, built as the engine builds it, fed 10 ms callbacks.
        let mut live = Vec::new();
        let mut resampler = BlockResampler::new(rate, SAMPLE_RATE).unwrap();
        for part in samples.chunks(rate as usize / 100) {
            resampler.push(part, &mut |block| live.extend_from_slice(block));
        }
        // A live stream is not flushed: it lags the file by at most a block.
        assert!(
            live.len() > file.samples.len() - 1100,
            "{rate} Hz: {}",
            live.len()
        );
        assert!(
            live[..] == file.samples[..live.len()],
            "{rate} Hz: the microphone and the file paths differ"
        );
    }
}

#[test]
fn microphone_and_file_give_identical_visemes() {
    let model = Model::seeded(32, 6, 3);
    for rate in [44_100, 48_000] {
        let (samples, file) = recording(rate);
        let from_file = live_events(&model, SAMPLE_RATE, &file.samples, 160);
        for chunk in [rate as usize / 100, 256, 4096] {
            let from_microphone = live_events(&model, rate, &samples, chunk);
            assert!(from_microphone.len() > 60, "{rate} Hz: too few frames");
            assert_eq!(
                from_microphone[..],
                from_file[..from_microphone.len()],
                "{rate} Hz in {chunk}-sample chunks"
            );
        }
    }
}
