//! Streaming: `LipSync` takes blocks of samples and returns an `Event` per finished frame.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use mouthpiece_core::{EngineConfig, Fps, LipSync, Viseme, VisemeEvent, NUM_VISEMES};

use crate::{error, frame_rate, viseme_set, with_model, PyModel};

/// One output frame.
#[pyclass(module = "mouthpiece", name = "Event", frozen)]
pub struct PyEvent {
    /// Frame index at the output rate, from the start of the stream.
    #[pyo3(get)]
    frame: u64,
    /// Start of the frame in seconds of stream time (frame / fps).
    #[pyo3(get)]
    time: f64,
    viseme: Viseme,
    probabilities: [f32; NUM_VISEMES],
}

#[pymethods]
impl PyEvent {
    /// The viseme shown, by its 12-set name (`"Neutral"` is the rest shape).
    #[getter]
    fn viseme(&self) -> &'static str {
        self.viseme.name()
    }

    /// The viseme's id, 0–11, the index into `mouthpiece.VISEMES` and `probabilities`.
    #[getter]
    fn viseme_id(&self) -> usize {
        self.viseme.index()
    }

    /// The model's probability of each viseme for this frame's 10 ms step, before the filter
    /// (a float32 array of 12).
    #[getter]
    fn probabilities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.probabilities)
    }

    /// The shape shown in chart `viseme_set` (`"rhubarb"`: A–H, X).
    fn shape(&self, viseme_set: &str) -> PyResult<&'static str> {
        Ok(self::viseme_set(viseme_set)?.shape(self.viseme))
    }

    fn __repr__(&self) -> String {
        // Visemes are named without quotes or backslashes, so this is Python's repr.
        format!(
            "Event(frame={}, time={:?}, viseme='{}')",
            self.frame,
            self.time,
            self.viseme.name()
        )
    }
}

impl From<&VisemeEvent<'_>> for PyEvent {
    fn from(e: &VisemeEvent<'_>) -> PyEvent {
        let owned = e.to_owned();
        PyEvent {
            frame: owned.frame,
            time: owned.time,
            viseme: owned.viseme,
            probabilities: owned.probabilities,
        }
    }
}

/// A real-time lip-sync stream of mono audio at `sample_rate` Hz (other rates than 16000 are
/// resampled), `fps` frames per second, running `model` (default: the built-in model).
///
/// `push(samples)` returns the frames the samples complete; `finish()` the rest, after which
/// the stream starts again at time 0. One stream is used by one thread at a time; many streams
/// may run in parallel threads (the GIL is released while they run).
#[pyclass(module = "mouthpiece", name = "LipSync")]
pub struct PyLipSync {
    engine: LipSync,
    latency_ms: f64,
    sample_rate: u32,
    /// The pushed block as `float32`, reused between pushes.
    block: Vec<f32>,
}

#[pymethods]
impl PyLipSync {
    #[new]
    #[pyo3(signature = (sample_rate=16000, model=None, fps=None))]
    fn new(
        sample_rate: u32,
        model: Option<&Bound<'_, PyModel>>,
        fps: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyLipSync> {
        let config = EngineConfig {
            fps: fps.map(frame_rate).transpose()?.unwrap_or(Fps::from(24)),
            input_rate: sample_rate,
        };
        with_model(model, |model| {
            let engine = LipSync::new(model, config).map_err(error)?;
            Ok(PyLipSync {
                latency_ms: engine.latency_ms(model),
                engine,
                sample_rate,
                block: Vec::new(),
            })
        })
    }

    /// Pushes mono samples (a 1-D numpy array of float32, float64 or int16, or a sequence of
    /// numbers); returns the events of the frames they complete. A block holding NaN, an
    /// infinity or a value beyond ±1000 is refused whole.
    fn push(&mut self, py: Python<'_>, samples: &Bound<'_, PyAny>) -> PyResult<Vec<PyEvent>> {
        let mut block = std::mem::take(&mut self.block);
        let read = read_samples(samples, &mut block);
        let events = read.and_then(|()| {
            if let Some((index, value)) = mouthpiece_sync::first_bad_sample(&block) {
                return Err(PyValueError::new_err(format!(
                    "sample {index} of the block is {value}, not audio; nothing was pushed"
                )));
            }
            let engine = &mut self.engine;
            Ok(py.detach(|| {
                let mut events = Vec::new();
                engine.push(&block, |e| events.push(PyEvent::from(e)));
                events
            }))
        });
        self.block = block;
        events
    }

    /// Ends the stream: returns the remaining frames, up to the end of the audio pushed.
    fn finish(&mut self, py: Python<'_>) -> Vec<PyEvent> {
        let engine = &mut self.engine;
        py.detach(|| {
            let mut events = Vec::new();
            engine.finish(|e| events.push(PyEvent::from(e)));
            events
        })
    }

    /// Forgets the stream so far; the next push starts a new stream at time 0.
    fn reset(&mut self) {
        self.engine.reset();
    }

    /// Algorithmic latency in milliseconds (the model's, plus the resampler's delay).
    #[getter]
    fn latency_ms(&self) -> f64 {
        self.latency_ms
    }

    /// Output frames per second (29.97 for 30000/1001).
    #[getter]
    fn fps(&self) -> f64 {
        self.engine.fps().as_f64()
    }

    /// The rate of the pushed samples, in Hz.
    #[getter]
    fn sample_rate(&self) -> u32 {
        self.sample_rate
    }
}

/// Reads a block of mono samples into `block` as `float32` (int16 at full scale 32768).
fn read_samples(samples: &Bound<'_, PyAny>, block: &mut Vec<f32>) -> PyResult<()> {
    block.clear();
    if let Ok(array) = samples.extract::<PyReadonlyArray1<'_, f32>>() {
        match array.as_slice() {
            Ok(slice) => block.extend_from_slice(slice),
            Err(_) => block.extend(array.as_array().iter().copied()),
        }
    } else if let Ok(array) = samples.extract::<PyReadonlyArray1<'_, i16>>() {
        block.extend(array.as_array().iter().map(|&s| f32::from(s) / 32768.0));
    } else if let Ok(array) = samples.extract::<PyReadonlyArray1<'_, f64>>() {
        block.extend(array.as_array().iter().map(|&s| s as f32));
    } else {
        let converted = to_float32(samples)?;
        let array = converted
            .extract::<PyReadonlyArray1<'_, f32>>()
            .map_err(|_| {
                PyTypeError::new_err("samples must be one channel: a 1-D array or a flat sequence")
            })?;
        block.extend(array.as_array().iter().copied());
    }
    Ok(())
}

/// `numpy.asarray(samples, dtype=float32)`, with a clear error for what is not numbers.
pub(crate) fn to_float32<'py>(samples: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let numpy = samples.py().import("numpy")?;
    let float32 = numpy.getattr("float32")?;
    numpy
        .call_method1("asarray", (samples, float32))
        .map_err(|e| {
            PyTypeError::new_err(format!(
                "samples must be a numpy array or a sequence of numbers: {e}"
            ))
        })
}
