//! The session's latency record has constant size: once created, recording any number of
//! breakdowns allocates nothing (the one-hour soak test once showed RSS growing with it).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mouthpiece_live::latency::{LatencyBreakdown, LatencyStats};

/// Counts the allocations (and reallocations) made on each thread.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: a thread being torn down may still free or allocate.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|n| n.get())
}

#[test]
fn ten_million_recordings_allocate_nothing() {
    let stats = LatencyStats::default();
    // The first record and summary, outside the count (lazy initialisation of anything).
    stats.record(LatencyBreakdown::default());
    let _ = stats.summary();
    let before = allocations();
    for i in 0..10_000_000u64 {
        let total = 100.0 + (i % 30_000) as f64 * 0.1; // 100 ms to 3.1 s, past the histogram
        stats.record(LatencyBreakdown {
            total,
            algorithmic: 100.0,
            buffering: total - 101.0,
            processing: 1.0,
        });
    }
    let s = stats.summary().unwrap();
    assert_eq!(allocations(), before, "recording or summarising allocated");
    assert_eq!(s.count, 10_000_001);
    assert!((s.max_total - 3099.9).abs() < 1e-6, "{s:?}");
}
