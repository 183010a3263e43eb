//! The engine thread: takes audio off the ring buffers, runs the lip-sync engine, stamps and
//! publishes the events.
//!
//! Each input [`Segment`] (a file, or one opening of a device) gets its own engine at the
//! segment's native rate — the engine resamples internally — and frames keep counting across
//! segments, so clients see one continuous stream even when a microphone is unplugged and
//! plugged back in.

use std::sync::mpsc::Receiver;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use mouthpiece_core::{EngineConfig, LipSync, Model, VisemeEvent};

use crate::error::{LiveError, Result};
use crate::event::{Hub, LiveEvent, HUB_CAPACITY};
use crate::latency::{ArrivalClock, Timing};
use crate::ring::Segment;
use crate::status::{LevelMeter, Status};

/// How long the engine sleeps when the ring is empty. Polling (rather than being woken by the
/// callback) keeps the callback free of system calls; it costs at most this much buffering.
const POLL: Duration = Duration::from_millis(1);

/// Engine thread settings.
pub struct EngineOptions {
    /// The model to run.
    pub model: Arc<Model>,
    /// Output frames per second.
    pub fps: u32,
    /// Offline playback: wait for slow outputs instead of letting them skip events.
    pub lossless: bool,
}

/// What the engine did, for the final report.
#[derive(Debug, Clone, Copy, Default)]
pub struct EngineSummary {
    /// Events published.
    pub events: u64,
    /// Seconds of audio taken in.
    pub input_seconds: f64,
    /// Time spent in the engine.
    pub processing: Duration,
    /// The model's algorithmic latency in milliseconds (with the resampler's at the input's rate).
    pub algorithmic_ms: f64,
}

/// Starts the engine thread. It ends (dropping `hub`, which tells every output the stream is
/// over) once `segments` is closed and the last segment is drained.
pub fn spawn(
    opts: EngineOptions,
    segments: Receiver<Segment>,
    hub: Hub,
    status: Arc<Status>,
) -> Result<JoinHandle<Result<EngineSummary>>> {
    std::thread::Builder::new()
        .name("mouthpiece-engine".into())
        .spawn(move || run(opts, segments, hub, status))
        .map_err(LiveError::io("cannot start the engine thread"))
}

fn run(
    opts: EngineOptions,
    segments: Receiver<Segment>,
    hub: Hub,
    status: Arc<Status>,
) -> Result<EngineSummary> {
    let mut out = Publisher {
        hub,
        status,
        fps: opts.fps,
        lossless: opts.lossless,
        frame_base: 0,
        summary: EngineSummary {
            algorithmic_ms: opts.model.latency_ms(),
            ..Default::default()
        },
    };
    for segment in segments {
        out.run_segment(&opts.model, segment)?;
    }
    Ok(out.summary)
}

/// Turns engine events into published [`LiveEvent`]s.
struct Publisher {
    hub: Hub,
    status: Arc<Status>,
    fps: u32,
    lossless: bool,
    /// Frames emitted by earlier segments.
    frame_base: u64,
    summary: EngineSummary,
}

/// Per-segment state the event callback needs.
struct SegmentClock {
    arrivals: ArrivalClock,
    rate: u32,
    /// Duration of one model step in seconds.
    step_s: f64,
    algorithmic_ms: f64,
    dequeued: Instant,
}

impl Publisher {
    fn run_segment(&mut self, model: &Model, mut seg: Segment) -> Result<()> {
        let config = EngineConfig {
            fps: self.fps.into(),
            input_rate: seg.rate,
        };
        let mut engine = LipSync::new(model, config).map_err(|source| LiveError::Engine {
            input: seg.name.clone(),
            source,
        })?;
        let mut clock = SegmentClock {
            arrivals: ArrivalClock::new(seg.rate),
            rate: seg.rate,
            step_s: model.step_ms() / 1000.0,
            algorithmic_ms: engine.latency_ms(model),
            dequeued: Instant::now(),
        };
        self.summary.algorithmic_ms = clock.algorithmic_ms;
        let mut meter = LevelMeter::new(seg.rate);
        // 20 ms at a time: fine enough that an event never waits on a large read.
        let mut mono = vec![0.0f32; (seg.rate as usize / 50).max(64)];
        let first_frame = self.frame_base;
        let mut input_frames = 0u64;
        loop {
            seg.drain_marks(|m| clock.arrivals.push(m));
            if seg.available_frames() == 0 {
                if seg.is_finished() {
                    break;
                }
                std::thread::sleep(POLL);
                continue;
            }
            clock.dequeued = Instant::now();
            let n = seg.read_mono(&mut mono);
            input_frames += n as u64;
            meter.push(&mono[..n], |l| self.status.set_level(l));
            let started = Instant::now();
            engine.push(&mono[..n], |e| self.publish(e, &mut clock, false));
            self.summary.processing += started.elapsed();
        }
        clock.dequeued = Instant::now();
        engine.finish(|e| self.publish(e, &mut clock, true));
        self.summary.input_seconds += input_frames as f64 / seg.rate as f64;
        self.frame_base = first_frame + input_frames * self.fps as u64 / seg.rate as u64;
        Ok(())
    }

    /// `flushed`: the frame comes from [`LipSync::finish`], not from live audio.
    fn publish(&mut self, e: &VisemeEvent<'_>, clock: &mut SegmentClock, flushed: bool) {
        // The reference sample: the centre of the model step the frame is drawn from (the step
        // containing the frame's centre), where the model's algorithmic latency counts from.
        let centre = e.time + 0.5 / self.fps as f64;
        let step = (centre / clock.step_s).floor();
        let index = ((step + 0.5) * clock.step_s * clock.rate as f64) as u64;
        let arrival = clock.arrivals.arrival_of(index).unwrap_or(clock.dequeued);
        let frame = self.frame_base + e.frame;
        let mut probabilities = [0.0; mouthpiece_core::NUM_VISEMES];
        probabilities.copy_from_slice(e.probabilities);
        let event = Arc::new(LiveEvent {
            frame,
            time: frame as f64 / self.fps as f64,
            viseme: e.viseme,
            probabilities,
            timing: Timing {
                arrival,
                dequeued: clock.dequeued,
                algorithmic_ms: clock.algorithmic_ms,
            },
            flushed,
        });
        if self.lossless {
            self.wait_for_room();
        }
        self.status.set_viseme(e.viseme);
        // An error only means nobody is listening right now.
        let _ = self.hub.send(event.clone());
        if !flushed {
            self.status
                .emit_latency
                .record(event.timing.breakdown(Instant::now()));
        }
        self.summary.events += 1;
    }

    /// Offline playback outruns real time; rather than make slow outputs skip, wait for them
    /// (bounded, so a stuck client cannot hang the run).
    fn wait_for_room(&self) {
        let deadline = Instant::now() + Duration::from_secs(5);
        while self.hub.len() >= HUB_CAPACITY * 3 / 4 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_micros(500));
        }
    }
}
