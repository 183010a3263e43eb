//! End-to-end latency: from a sample's arrival (in the capture callback, or on the file
//! reader's clock) to the event leaving an output, split into three parts:
//!
//! - **algorithmic**: the engine's lookahead (feature window, temporal shift, noise filter,
//!   resampler), fixed by the model; the audio simply has not arrived any earlier;
//! - **processing**: from the engine thread taking the completing chunk off the ring buffer to
//!   the event being written to the socket (inference, serialisation, channel hops, the send);
//! - **buffering**: the rest: waiting for the callback's buffer to fill, for the engine to poll
//!   the ring, and the granularity of the output frames.
//!
//! The reference sample of an event is the centre of the 10 ms model step its frame is drawn
//! from (the step containing the frame's centre): that is the audio the mouth drawing stands
//! for, and the point the model's algorithmic latency is counted from. Delaying the audio by
//! the total puts sound and picture back in sync.

use std::collections::VecDeque;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::ring::Mark;

/// One event's latency, in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct LatencyBreakdown {
    /// Sample arrival to out of the output, in milliseconds: the sum of the three parts.
    pub total: f64,
    /// The model's lookahead (and the resampler's delay), in milliseconds.
    pub algorithmic: f64,
    /// Waiting for the callback, the poll and the step, in milliseconds.
    pub buffering: f64,
    /// Engine input to out of the output, in milliseconds.
    pub processing: f64,
}

/// The instants an event carries so that any output can work out its latency when it sends it.
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    /// Arrival of the reference sample (the centre of the step the frame is drawn from).
    pub arrival: Instant,
    /// When the engine took the chunk that completed the event off the ring buffer.
    pub dequeued: Instant,
    /// The engine's algorithmic latency for this stream.
    pub algorithmic_ms: f64,
}

impl Timing {
    /// The breakdown for an event leaving at `out`.
    pub fn breakdown(&self, out: Instant) -> LatencyBreakdown {
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1000.0;
        let total = ms(out.saturating_duration_since(self.arrival));
        let processing = ms(out.saturating_duration_since(self.dequeued));
        LatencyBreakdown {
            total,
            algorithmic: self.algorithmic_ms,
            buffering: total - self.algorithmic_ms - processing,
            processing,
        }
    }
}

/// Maps a frame index of the input stream to the instant it arrived, from the writer's marks.
/// A callback delivers a block at once, but its samples were recorded one after the other: a
/// sample counts as having arrived the callback's time minus the duration of the samples after
/// it in the block, so that the time spent filling the block is counted as buffering.
/// Events come out in order, so marks behind the last query are dropped as it goes.
pub struct ArrivalClock {
    marks: VecDeque<Mark>,
    rate: f64,
}

impl ArrivalClock {
    /// A clock for a stream of `rate` frames per second.
    pub fn new(rate: u32) -> Self {
        ArrivalClock {
            marks: VecDeque::with_capacity(4096),
            rate: rate.max(1) as f64,
        }
    }

    /// Adds a mark (marks come in order).
    pub fn push(&mut self, mark: Mark) {
        if self.marks.len() == self.marks.capacity() {
            // Bounded: an event never looks back more than its latency, far less than this.
            self.marks.pop_front();
        }
        self.marks.push_back(mark);
    }

    /// When input frame `index` arrived (the first mark past it), if known.
    pub fn arrival_of(&mut self, index: u64) -> Option<Instant> {
        while self.marks.len() > 1 && self.marks[0].end <= index {
            self.marks.pop_front();
        }
        let m = self.marks.front().filter(|m| m.end > index)?;
        let after = Duration::from_secs_f64((m.end - 1 - index) as f64 / self.rate);
        Some(m.at.checked_sub(after).unwrap_or(m.at))
    }
}

/// Latency figures collected from one output (the WebSocket, or the engine's own output),
/// for the whole session in memory of constant size: a [`LatencyRecord`] allocated once when
/// the stats are created, plus the latest figure for the status line.
#[derive(Default)]
pub struct LatencyStats {
    inner: Mutex<Collected>,
}

#[derive(Default)]
struct Collected {
    record: LatencyRecord,
    last: Option<(Instant, LatencyBreakdown)>,
}

/// Width of a histogram bin of the total, in milliseconds.
pub const BIN_MS: f64 = 0.1;
/// Totals from 0 up to this many milliseconds fall in a bin; longer ones are only counted (and
/// the longest is kept exactly).
pub const HISTOGRAM_MS: f64 = 2000.0;
const BINS: usize = (HISTOGRAM_MS / BIN_MS) as usize;

/// A fixed-size record of any number of breakdowns: running sums of each part (for the means),
/// the exact minimum and maximum of the total, and a histogram of the total in [`BIN_MS`] bins
/// from 0 to [`HISTOGRAM_MS`] plus an overflow count. The histogram (160 KB) is allocated
/// once, when the record is created; recording never allocates, so memory stays flat however
/// long the session. (Zeroed pages are mapped in as their bins are first used, so RSS may rise
/// by up to those 160 KB, then no more.)
///
/// Means, count and maximum are exact. Percentiles are read from the histogram: the centre of
/// the bin holding the rank, clamped to the exact minimum and maximum, so they are accurate to
/// half a bin (±0.05 ms) within the histogram's range. A percentile whose rank falls among the
/// totals beyond [`HISTOGRAM_MS`] is reported as the maximum (an upper bound).
pub struct LatencyRecord {
    count: u64,
    sum: LatencyBreakdown,
    min_total: f64,
    max_total: f64,
    /// `bins[i]` counts totals in `[i, i + 1) * BIN_MS` ms.
    bins: Box<[u64]>,
    /// Totals of `HISTOGRAM_MS` or more.
    overflow: u64,
}

impl Default for LatencyRecord {
    fn default() -> Self {
        LatencyRecord {
            count: 0,
            sum: LatencyBreakdown::default(),
            min_total: f64::INFINITY,
            max_total: f64::NEG_INFINITY,
            bins: vec![0; BINS].into_boxed_slice(),
            overflow: 0,
        }
    }
}

impl LatencyRecord {
    /// An empty record.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one breakdown (no allocation).
    pub fn record(&mut self, b: LatencyBreakdown) {
        self.count += 1;
        self.sum.total += b.total;
        self.sum.algorithmic += b.algorithmic;
        self.sum.buffering += b.buffering;
        self.sum.processing += b.processing;
        self.min_total = self.min_total.min(b.total);
        self.max_total = self.max_total.max(b.total);
        // Negative or NaN totals (never produced by `Timing`) count in the first bin.
        let bin = (b.total / BIN_MS).floor();
        if bin < BINS as f64 {
            self.bins[if bin > 0.0 { bin as usize } else { 0 }] += 1;
        } else {
            self.overflow += 1;
        }
    }

    /// Breakdowns recorded so far.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The total at nearest rank `round((count - 1) * p)` (0-based, as a sorted list would
    /// give it), to the bin's accuracy; see the type's documentation.
    fn percentile(&self, p: f64) -> f64 {
        let rank = ((self.count - 1) as f64 * p).round() as u64;
        let mut seen = 0u64;
        for (i, &n) in self.bins.iter().enumerate() {
            seen += n;
            if seen > rank {
                let centre = (i as f64 + 0.5) * BIN_MS;
                // (Not `clamp`, which panics on an unordered pair.)
                return centre.max(self.min_total).min(self.max_total);
            }
        }
        self.max_total
    }

    /// Mean of each part and the total's distribution; `None` for no samples.
    pub fn summary(&self) -> Option<LatencySummary> {
        if self.count == 0 {
            return None;
        }
        let n = self.count as f64;
        Some(LatencySummary {
            count: self.count as usize,
            mean: LatencyBreakdown {
                total: self.sum.total / n,
                algorithmic: self.sum.algorithmic / n,
                buffering: self.sum.buffering / n,
                processing: self.sum.processing / n,
            },
            p50_total: self.percentile(0.5),
            p95_total: self.percentile(0.95),
            max_total: self.max_total,
        })
    }
}

/// Summary statistics of a series of breakdowns.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct LatencySummary {
    /// Breakdowns recorded.
    pub count: usize,
    /// Means of each part (exact).
    pub mean: LatencyBreakdown,
    /// Percentiles of the total, to a histogram bin's accuracy (see [`LatencyRecord`]).
    pub p50_total: f64,
    /// The 95th percentile of the total, to a histogram bin's accuracy.
    pub p95_total: f64,
    /// The longest total (exact).
    pub max_total: f64,
}

impl LatencyStats {
    /// Adds one breakdown (no allocation once created).
    pub fn record(&self, b: LatencyBreakdown) {
        let Ok(mut c) = self.inner.lock() else {
            return;
        };
        c.record.record(b);
        c.last = Some((Instant::now(), b));
    }

    /// The latest figure if it is recent (the status line shows it).
    pub fn recent(&self, within: std::time::Duration) -> Option<LatencyBreakdown> {
        let c = self.inner.lock().ok()?;
        c.last
            .filter(|(at, _)| at.elapsed() <= within)
            .map(|(_, b)| b)
    }

    /// The summary of every breakdown recorded since the stats were created.
    pub fn summary(&self) -> Option<LatencySummary> {
        let c = self.inner.lock().ok()?;
        c.record.summary()
    }
}

/// Mean of each part and the total's distribution (through a [`LatencyRecord`], so with its
/// accuracy); `None` for no samples.
pub fn summarize(all: &[LatencyBreakdown]) -> Option<LatencySummary> {
    let mut r = LatencyRecord::new();
    for &b in all {
        r.record(b);
    }
    r.summary()
}

impl std::fmt::Display for LatencySummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:.1} ms mean = {:.1} algorithmic + {:.1} buffering + {:.1} processing \
             (p50 {:.1}, p95 {:.1}, max {:.1}; {} events)",
            self.mean.total,
            self.mean.algorithmic,
            self.mean.buffering,
            self.mean.processing,
            self.p50_total,
            self.p95_total,
            self.max_total,
            self.count
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn breakdown_parts_add_up() {
        let t0 = Instant::now();
        let timing = Timing {
            arrival: t0,
            dequeued: t0 + Duration::from_millis(125),
            algorithmic_ms: 122.5,
        };
        let b = timing.breakdown(t0 + Duration::from_millis(127));
        assert!((b.total - 127.0).abs() < 1e-6);
        assert!((b.processing - 2.0).abs() < 1e-6);
        assert!((b.buffering - 2.5).abs() < 1e-6);
        assert!((b.total - b.algorithmic - b.buffering - b.processing).abs() < 1e-9);
    }

    #[test]
    fn arrival_clock_finds_the_callback_a_frame_came_in() {
        // 100 frames per callback at 10 kHz: one callback every 10 ms.
        let t0 = Instant::now() + Duration::from_secs(1);
        let mut c = ArrivalClock::new(10_000);
        for k in 1..=4u64 {
            c.push(Mark {
                end: k * 100,
                at: t0 + Duration::from_millis(k * 10),
            });
        }
        let ms = |x: f64| t0 + Duration::from_secs_f64(x / 1000.0);
        let close = |a: Option<Instant>, b: Instant| {
            let a = a.unwrap();
            a.max(b) - a.min(b) < Duration::from_micros(1)
        };
        assert!(
            close(c.arrival_of(0), ms(0.1)),
            "first sample: recorded 99 frames before the callback"
        );
        assert!(close(c.arrival_of(250), ms(25.1)));
        assert!(
            close(c.arrival_of(399), ms(40.0)),
            "last sample: at the callback"
        );
        assert_eq!(c.arrival_of(400), None);
    }

    #[test]
    fn summary_has_percentiles_of_the_total() {
        let all: Vec<_> = (1..=100)
            .map(|i| LatencyBreakdown {
                total: i as f64,
                ..Default::default()
            })
            .collect();
        let s = summarize(&all).unwrap();
        assert_eq!(s.count, 100);
        assert!((s.mean.total - 50.5).abs() < 1e-9);
        assert_eq!(s.max_total, 100.0);
        // Exact ranks: p50 = 51 (rank round(99 * 0.5) = 50), p95 = 95 (rank 94); the
        // histogram gives the centre of the bin, half a bin off at most.
        assert!((s.p50_total - 51.0).abs() <= BIN_MS / 2.0 + 1e-9, "{s:?}");
        assert!((s.p95_total - 95.0).abs() <= BIN_MS / 2.0 + 1e-9, "{s:?}");
        assert!(summarize(&[]).is_none());
    }

    /// A sorted list's nearest-rank percentile, as the summary used to compute it.
    fn exact(sorted: &[f64], p: f64) -> f64 {
        sorted[((sorted.len() - 1) as f64 * p).round() as usize]
    }

    #[test]
    fn histogram_percentiles_are_within_half_a_bin_of_the_exact_ones() {
        // A spread like a busy machine's: 120-135 ms mostly, a tail to 400 ms.
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let all: Vec<_> = (0..20_000)
            .map(|_| {
                let u = next();
                let total = if u < 0.97 {
                    120.0 + 15.0 * next()
                } else {
                    135.0 + 265.0 * next()
                };
                LatencyBreakdown {
                    total,
                    algorithmic: 122.5,
                    processing: 1.0 + next(),
                    buffering: total - 122.5 - 1.5,
                }
            })
            .collect();
        let s = summarize(&all).unwrap();
        let mut totals: Vec<f64> = all.iter().map(|b| b.total).collect();
        totals.sort_by(f64::total_cmp);
        let n = all.len() as f64;
        let mean = |f: fn(&LatencyBreakdown) -> f64| all.iter().map(f).sum::<f64>() / n;
        assert!((s.mean.total - mean(|b| b.total)).abs() < 1e-9);
        assert!((s.mean.processing - mean(|b| b.processing)).abs() < 1e-9);
        assert!((s.mean.buffering - mean(|b| b.buffering)).abs() < 1e-9);
        assert_eq!(s.mean.algorithmic, 122.5);
        assert_eq!(s.max_total, *totals.last().unwrap());
        for (got, p) in [(s.p50_total, 0.5), (s.p95_total, 0.95)] {
            let want = exact(&totals, p);
            assert!(
                (got - want).abs() <= BIN_MS / 2.0 + 1e-9,
                "p{}: {got} vs {want}",
                p * 100.0
            );
        }
    }

    #[test]
    fn totals_past_the_histogram_are_counted_and_bound_by_the_max() {
        let mut r = LatencyRecord::new();
        for i in 0..90 {
            r.record(LatencyBreakdown {
                total: 100.0 + i as f64 * 0.01,
                ..Default::default()
            });
        }
        for t in [
            2500.0, 3000.0, 4000.0, 5000.0, 6000.0, 7000.0, 8000.0, 9000.0, 9500.0, 9999.5,
        ] {
            r.record(LatencyBreakdown {
                total: t,
                ..Default::default()
            });
        }
        let s = r.summary().unwrap();
        assert_eq!(s.count, 100);
        assert_eq!(s.max_total, 9999.5);
        // Rank 50 is 100.5 ms.
        assert!((s.p50_total - 100.5).abs() <= BIN_MS / 2.0 + 1e-9, "{s:?}");
        // Rank 94 is 6000 ms, past the histogram: the maximum stands for it.
        assert_eq!(s.p95_total, 9999.5);
        // A single event's percentiles are exact (clamped to the minimum and maximum).
        let one = summarize(&[LatencyBreakdown {
            total: 127.03,
            ..Default::default()
        }])
        .unwrap();
        assert_eq!(
            (one.p50_total, one.p95_total, one.max_total),
            (127.03, 127.03, 127.03)
        );
    }

    #[test]
    fn ten_million_recordings_leave_the_record_the_same_size() {
        // The record's only heap memory is the histogram, a boxed slice (it cannot grow),
        // allocated when the stats are created; recording must not replace or resize it.
        // (`tests/latency_memory.rs` also counts allocations while recording.)
        let stats = LatencyStats::default();
        let heap = |s: &LatencyStats| {
            let c = s.inner.lock().unwrap();
            (c.record.bins.as_ptr() as usize, c.record.bins.len())
        };
        let before = heap(&stats);
        assert_eq!(before.1, BINS);
        const N: u64 = 10_000_000;
        for i in 0..N {
            // Totals sweeping 100-300 ms, and one in a thousand past the histogram.
            let total = if i % 1000 == 999 {
                2500.0
            } else {
                100.0 + (i % 2000) as f64 * 0.1
            };
            stats.record(LatencyBreakdown {
                total,
                algorithmic: 100.0,
                buffering: total - 101.0,
                processing: 1.0,
            });
        }
        assert_eq!(heap(&stats), before);
        let s = stats.summary().unwrap();
        assert_eq!(s.count as u64, N);
        assert_eq!(s.max_total, 2500.0);
        assert!((s.mean.processing - 1.0).abs() < 1e-9);
        assert!((s.p50_total - 200.0).abs() <= 0.2, "{s:?}");
    }
}
