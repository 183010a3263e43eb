//! The streaming engine: push samples, pull one event per output frame.

use std::collections::VecDeque;

use mouthpiece_core::{EngineConfig, LipSync, Model, VisemeEvent};

use crate::model::{builtin, MpModel};
use crate::status::{guard, infallible, non_null, non_null_mut, write_out, Failure, MpStatus};
use crate::{frame_rate, MpEvent, MP_NUM_VISEMES};

/// Samples converted from `i16` per step, so the conversion buffer stays small.
const I16_BLOCK: usize = 1024;

/// A lip-sync stream (opaque). Used by one thread at a time.
pub struct MpEngine {
    lipsync: LipSync,
    latency_ms: f64,
    /// Events produced and not yet pulled (its capacity is kept, so steady streaming does not
    /// allocate).
    pending: VecDeque<MpEvent>,
    /// `i16` samples converted to `f32`.
    converted: Vec<f32>,
}

impl MpEngine {
    fn new(model: &Model, sample_rate: u32, fps: u32) -> Result<MpEngine, Failure> {
        let config = EngineConfig {
            fps: frame_rate(fps),
            input_rate: sample_rate,
        };
        let lipsync = LipSync::new(model, config).map_err(|e| Failure::new(MpStatus::Engine, e))?;
        Ok(MpEngine {
            latency_ms: lipsync.latency_ms(model),
            lipsync,
            pending: VecDeque::with_capacity(64),
            converted: Vec::with_capacity(I16_BLOCK),
        })
    }

    /// Pushes samples, refusing the whole buffer if one is not audio (NaN would poison every
    /// feature frame it touches).
    fn push(&mut self, samples: &[f32]) -> Result<(), Failure> {
        if let Some((index, value)) = mouthpiece_sync::first_bad_sample(samples) {
            return Err(Failure::new(
                MpStatus::InvalidArgument,
                format!(
                    "sample {index} of the pushed buffer is {value}, not audio; nothing was pushed"
                ),
            ));
        }
        let pending = &mut self.pending;
        self.lipsync.push(samples, |e| pending.push_back(event(e)));
        Ok(())
    }
}

fn event(e: &VisemeEvent<'_>) -> MpEvent {
    let mut probabilities = [0.0; MP_NUM_VISEMES];
    probabilities.copy_from_slice(e.probabilities);
    MpEvent {
        frame: e.frame,
        time: e.time,
        viseme: e.viseme.index() as u32,
        probabilities,
    }
}

/// Borrows `len` samples at `samples` (NULL is allowed when `len` is 0).
fn samples_arg<'a, T>(samples: *const T, len: usize) -> Result<&'a [T], Failure> {
    if len == 0 {
        return Ok(&[]);
    }
    non_null(samples, "samples")?;
    // SAFETY: the caller passes `len` readable samples at `samples`.
    Ok(unsafe { std::slice::from_raw_parts(samples, len) })
}

/// Creates an engine for mono audio at `sample_rate` Hz (8000 to 384000; other rates than
/// 16000 are resampled) with `fps` output frames per second (12, 24, 25, 30, 50 or 60), running
/// `model`, or the built-in model when `model` is NULL. Free it with mp_engine_free.
#[no_mangle]
pub extern "C" fn mp_engine_new(
    model: *const MpModel,
    sample_rate: u32,
    fps: u32,
    out: *mut *mut MpEngine,
) -> MpStatus {
    guard(|| {
        // SAFETY: NULL or a model from this library.
        let engine = match unsafe { model.as_ref() } {
            Some(model) => MpEngine::new(&model.0, sample_rate, fps)?,
            None => MpEngine::new(&builtin()?, sample_rate, fps)?,
        };
        write_out(out, "out", Box::into_raw(Box::new(engine)))
    })
}

/// Pushes `len` mono samples (nominally in [-1, 1]) at the engine's sample rate; the frames
/// they complete become pending events (mp_engine_pull). A buffer holding NaN, an infinity or
/// a value beyond ±1000 is refused whole (MP_STATUS_INVALID_ARGUMENT).
#[no_mangle]
pub extern "C" fn mp_engine_push_f32(
    engine: *mut MpEngine,
    samples: *const f32,
    len: usize,
) -> MpStatus {
    guard(|| {
        let engine = non_null_mut(engine, "engine")?;
        engine.push(samples_arg(samples, len)?)
    })
}

/// As mp_engine_push_f32 for 16-bit samples (full scale 32768).
#[no_mangle]
pub extern "C" fn mp_engine_push_i16(
    engine: *mut MpEngine,
    samples: *const i16,
    len: usize,
) -> MpStatus {
    guard(|| {
        let engine = non_null_mut(engine, "engine")?;
        for block in samples_arg(samples, len)?.chunks(I16_BLOCK) {
            let mut converted = std::mem::take(&mut engine.converted);
            converted.clear();
            converted.extend(block.iter().map(|&s| f32::from(s) / 32768.0));
            let pushed = engine.push(&converted);
            engine.converted = converted;
            pushed?;
        }
        Ok(())
    })
}

/// Ends the stream: the remaining frames (up to the end of the audio pushed) become pending
/// events, and the engine starts a new stream at time 0 with the next push.
#[no_mangle]
pub extern "C" fn mp_engine_finish(engine: *mut MpEngine) -> MpStatus {
    guard(|| {
        let engine = non_null_mut(engine, "engine")?;
        let pending = &mut engine.pending;
        engine.lipsync.finish(|e| pending.push_back(event(e)));
        Ok(())
    })
}

/// The number of pending events; 0 for NULL.
#[no_mangle]
pub extern "C" fn mp_engine_pending(engine: *const MpEngine) -> usize {
    infallible(0, || {
        non_null(engine, "engine").map_or(0, |e| e.pending.len())
    })
}

/// Moves up to `capacity` pending events, oldest first, into `events`; returns how many.
#[no_mangle]
pub extern "C" fn mp_engine_pull(
    engine: *mut MpEngine,
    events: *mut MpEvent,
    capacity: usize,
) -> usize {
    infallible(0, || {
        let Ok(engine) = non_null_mut(engine, "engine") else {
            return 0;
        };
        if events.is_null() {
            return 0;
        }
        let n = capacity.min(engine.pending.len());
        for (i, event) in engine.pending.drain(..n).enumerate() {
            // SAFETY: the caller passes room for `capacity` events at `events`.
            unsafe { events.add(i).write(event) };
        }
        n
    })
}

/// Algorithmic latency in milliseconds: from a sample's arrival to the frame showing it
/// (the model's latency plus the resampler's delay); 0 for NULL.
#[no_mangle]
pub extern "C" fn mp_engine_latency_ms(engine: *const MpEngine) -> f64 {
    infallible(0.0, || {
        non_null(engine, "engine").map_or(0.0, |e| e.latency_ms)
    })
}

/// Frees an engine (NULL is ignored).
#[no_mangle]
pub extern "C" fn mp_engine_free(engine: *mut MpEngine) {
    if !engine.is_null() {
        // SAFETY: `engine` came from mp_engine_new and is freed once.
        infallible((), || drop(unsafe { Box::from_raw(engine) }));
    }
}
