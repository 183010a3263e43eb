//! Transcript mode's untrusted inputs: any script text parses, and aligns against posteriors
//! made from the same bytes, without a panic; the phones cover the steps without gaps.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mouthpiece_align::{align, AlignConfig, PhonePosteriors, Script};

const CLASSES: usize = 40;

fuzz_target!(|data: &[u8]| {
    let script = Script::parse(&String::from_utf8_lossy(data));
    let steps = 1 + data.len() % 400;
    let probs: Vec<f32> = (0..steps * CLASSES)
        .map(|i| f32::from(data.get(i % data.len().max(1)).copied().unwrap_or(1)) / 255.0)
        .collect();
    let posteriors = PhonePosteriors::new(CLASSES, 10.0, &probs).expect("valid by construction");
    let alignment = align(&script, &posteriors, &AlignConfig::default());
    for pair in alignment.phones.windows(2) {
        assert_eq!(pair[0].end, pair[1].start);
    }
});
