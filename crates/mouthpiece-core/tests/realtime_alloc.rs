//! The real-time promise: after warm-up, pushing audio allocates nothing, whether in the feature
//! extractor alone or through the whole engine, with or without input resampling. This test
//! binary counts allocations per thread with its own global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mouthpiece_core::features::{synth, FeatureConfig, FeatureExtractor};
use mouthpiece_core::{EngineConfig, Fps, LipSync, Model};

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

struct CountingAllocator;

// SAFETY: defers to `System`; counting touches only a const-initialised thread local.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn streaming_push_does_not_allocate() {
    let x = synth::speech_like(16_000, 2.0, 3);
    let mut fx = FeatureExtractor::new(&FeatureConfig::default()).unwrap();
    let mut frames = 0u64;
    let before = ALLOCATIONS.with(Cell::get);
    for chunk in x.chunks(37).chain(x.chunks(1000)) {
        fx.push(chunk, |_, f| frames += u64::from(f[0].is_finite()));
    }
    fx.reset();
    fx.push(&x, |_, _| frames += 1);
    assert_eq!(ALLOCATIONS.with(Cell::get), before);
    assert!(frames > 500);
}

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn engine_push_does_not_allocate() {
    let single = Model::seeded(200, 6, 1);
    let stacked = Model::seeded_layers(96, 6, 2, 1);
    let runs = [
        (&single, 16_000),
        (&single, 44_100),
        (&single, 48_000),
        (&stacked, 16_000),
    ];
    for (model, rate) in runs {
        let x = synth::speech_like(rate, 3.0, 5);
        let config = EngineConfig {
            fps: Fps::from(24),
            input_rate: rate,
        };
        let mut engine = LipSync::new(model, config).unwrap();
        let mut events = 0;
        // Warm-up: the first second.
        engine.push(&x[..rate as usize], |_| events += 1);
        let n = allocations_during(|| {
            for chunk in x[rate as usize..].chunks(113) {
                engine.push(chunk, |e| {
                    events += usize::from(e.probabilities.len() == 12)
                });
            }
        });
        assert_eq!(n, 0, "{rate} Hz input allocated {n} times");
        assert!(events > 24, "{rate} Hz: only {events} events");
    }
}
