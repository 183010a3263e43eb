//! The lock-free hand-over between the audio callback (or file reader) and the engine thread.
//!
//! Two single-producer single-consumer ring buffers ([`rtrb`]) per input stream: interleaved
//! samples, and one [`Mark`] per callback saying how many frames had arrived by when. The writer
//! side never blocks, locks or allocates, so it can run inside a real-time audio callback; when
//! the engine falls behind and the sample ring is full, the frames that do not fit are dropped and
//! counted as an overrun.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rtrb::{Consumer, Producer, RingBuffer};

/// When the frames up to (not including) `end` had arrived.
#[derive(Debug, Clone, Copy)]
pub struct Mark {
    /// Frames written before this mark.
    pub end: u64,
    /// When they arrived (as far as the callback can tell).
    pub at: Instant,
}

/// Counters the writer side updates for the status line.
#[derive(Debug, Default)]
pub struct InputStats {
    /// Frames dropped because the ring was full (the engine fell behind).
    pub overrun_frames: AtomicU64,
    /// Overruns the audio backend itself reported (xruns).
    pub device_xruns: AtomicU64,
    /// Frames accepted in all.
    pub frames: AtomicU64,
}

impl InputStats {
    /// Frames lost: dropped on a full ring plus the backend's own xruns.
    pub fn overruns(&self) -> u64 {
        self.overrun_frames.load(Ordering::Relaxed) + self.device_xruns.load(Ordering::Relaxed)
    }
}

/// Callback side of one input stream.
pub struct SampleWriter {
    samples: Producer<f32>,
    marks: Producer<Mark>,
    channels: usize,
    written: u64,
    stats: Arc<InputStats>,
}

/// Engine side of one input stream (a "segment": one device opening, or one file).
pub struct Segment {
    samples: Consumer<f32>,
    marks: Consumer<Mark>,
    /// Frames per second of this segment.
    pub rate: u32,
    /// Channels per frame (interleaved in the ring).
    pub channels: usize,
    /// A human-readable name of the source, for messages.
    pub name: String,
}

/// A ring pair holding `capacity` of audio.
pub fn segment(
    rate: u32,
    channels: usize,
    capacity: Duration,
    name: String,
    stats: Arc<InputStats>,
) -> (SampleWriter, Segment) {
    let channels = channels.max(1);
    let frames = ((rate as f64 * capacity.as_secs_f64()) as usize).max(1024);
    let (sp, sc) = RingBuffer::new(frames * channels);
    // One mark per callback; callbacks are rarely shorter than 1 ms.
    let (mp, mc) = RingBuffer::new(((capacity.as_millis() as usize) + 16).max(256));
    let writer = SampleWriter {
        samples: sp,
        marks: mp,
        channels,
        written: 0,
        stats,
    };
    let reader = Segment {
        samples: sc,
        marks: mc,
        rate,
        channels,
        name,
    };
    (writer, reader)
}

impl SampleWriter {
    /// Copies as many whole frames of `data` as fit (converting each sample with `convert`) and
    /// marks them as arrived at `at`. Real-time safe: no locks, no allocation, no waiting.
    /// Returns the number of frames accepted.
    pub fn write<T: Copy>(&mut self, data: &[T], at: Instant, convert: impl Fn(T) -> f32) -> usize {
        let frames = data.len() / self.channels;
        let room = self.samples.slots() / self.channels;
        let take = frames.min(room);
        if take < frames {
            let lost = (frames - take) as u64;
            self.stats.overrun_frames.fetch_add(lost, Ordering::Relaxed);
        }
        if take == 0 {
            return 0;
        }
        let n = take * self.channels;
        if let Ok(chunk) = self.samples.write_chunk_uninit(n) {
            chunk.fill_from_iter(data[..n].iter().map(|&s| convert(s)));
        }
        self.written += take as u64;
        self.stats.frames.fetch_add(take as u64, Ordering::Relaxed);
        // A full mark ring only makes latency figures coarser (later frames share a mark).
        let _ = self.marks.push(Mark {
            end: self.written,
            at,
        });
        take
    }

    /// Writes all of `data`, waiting for room; for offline (`--fast`) playback, never for a
    /// device callback. Returns false if the engine went away.
    pub fn write_all(&mut self, mut data: &[f32], clock: impl Fn() -> Instant) -> bool {
        while !data.is_empty() {
            if self.samples.is_abandoned() {
                return false;
            }
            let frames = data.len() / self.channels;
            let fit = (self.samples.slots() / self.channels).min(frames);
            if fit == 0 || self.marks.is_full() {
                std::thread::sleep(Duration::from_micros(200));
                continue;
            }
            let (now, rest) = data.split_at(fit * self.channels);
            self.write(now, clock(), |s| s);
            data = rest;
        }
        true
    }

    /// True once the engine side was dropped.
    pub fn is_abandoned(&self) -> bool {
        self.samples.is_abandoned()
    }
}

impl Segment {
    /// Whole frames waiting to be read.
    pub fn available_frames(&self) -> usize {
        self.samples.slots() / self.channels
    }

    /// True when the writer is gone and everything it wrote has been read.
    pub fn is_finished(&self) -> bool {
        self.samples.is_abandoned() && self.samples.is_empty()
    }

    /// Moves up to `mono.len()` frames out of the ring, averaging the channels (summing would
    /// clip loud stereo, one channel would lose a voice panned to the other). Returns the number
    /// of frames read.
    pub fn read_mono(&mut self, mono: &mut [f32]) -> usize {
        let frames = self.available_frames().min(mono.len());
        let Ok(chunk) = self.samples.read_chunk(frames * self.channels) else {
            return 0;
        };
        let (a, b) = chunk.as_slices();
        let ch = self.channels;
        let scale = 1.0 / ch as f32;
        let mut it = a.iter().chain(b.iter());
        for out in &mut mono[..frames] {
            let mut sum = 0.0;
            for _ in 0..ch {
                sum += it.next().copied().unwrap_or(0.0);
            }
            *out = sum * scale;
        }
        chunk.commit_all();
        frames
    }

    /// Moves the arrival marks written so far into `sink`.
    pub fn drain_marks(&mut self, mut sink: impl FnMut(Mark)) {
        while let Ok(m) = self.marks.pop() {
            sink(m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(channels: usize) -> (SampleWriter, Segment, Arc<InputStats>) {
        let stats = Arc::new(InputStats::default());
        let (w, r) = segment(
            1000,
            channels,
            Duration::from_secs(1),
            "test".into(),
            stats.clone(),
        );
        (w, r, stats)
    }

    #[test]
    fn stereo_is_averaged_to_mono_in_order() {
        let (mut w, mut r, _) = pair(2);
        let t = Instant::now();
        assert_eq!(w.write(&[1.0f32, 0.0, 0.5, 0.5, -1.0, 1.0], t, |s| s), 3);
        let mut mono = [9.0; 8];
        assert_eq!(r.read_mono(&mut mono), 3);
        assert_eq!(&mono[..3], &[0.5, 0.5, 0.0]);
        let mut marks = vec![];
        r.drain_marks(|m| marks.push(m.end));
        assert_eq!(marks, vec![3]);
    }

    #[test]
    fn a_full_ring_drops_and_counts_instead_of_blocking() {
        let (mut w, mut r, stats) = pair(1);
        let cap = r.available_frames() + w.samples.slots();
        let big = vec![0.25f32; cap + 100];
        let t = Instant::now();
        assert_eq!(w.write(&big, t, |s| s), cap);
        assert_eq!(stats.overrun_frames.load(Ordering::Relaxed), 100);
        assert_eq!(w.write(&big[..10], t, |s| s), 0);
        assert_eq!(stats.overruns(), 110);
        let mut mono = vec![0.0; cap];
        assert_eq!(r.read_mono(&mut mono), cap);
    }

    #[test]
    fn integer_samples_are_converted_in_the_callback() {
        let (mut w, mut r, _) = pair(1);
        w.write(&[i16::MAX, 0, i16::MIN], Instant::now(), |s| {
            s as f32 / 32768.0
        });
        let mut mono = [0.0; 3];
        r.read_mono(&mut mono);
        assert!((mono[0] - 1.0).abs() < 1e-3 && mono[1] == 0.0 && mono[2] == -1.0);
    }

    #[test]
    fn segment_finishes_when_writer_is_dropped_and_drained() {
        let (mut w, mut r, _) = pair(1);
        w.write(&[0.1f32; 5], Instant::now(), |s| s);
        drop(w);
        assert!(!r.is_finished());
        let mut mono = [0.0; 8];
        r.read_mono(&mut mono);
        assert!(r.is_finished());
    }
}
