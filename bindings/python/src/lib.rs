//! The Python module `mouthpiece`: Mouthpiece's lip sync for Python programs.
//!
//! A thin layer over the same library functions the `mouthpiece` CLI runs
//! (`mouthpiece_sync`, `mouthpiece_core`, `mouthpiece_io`), so `mouthpiece.sync(path)` gives the
//! cues `mouthpiece sync path` writes. Every error is a `mouthpiece.MouthpieceError` carrying
//! the Rust message; the GIL is released while the engine or the decoder runs. The docstrings
//! here and `mouthpiece.pyi` describe the Python API.

mod cues;
mod stream;

use std::path::PathBuf;

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyTypeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyString};

use mouthpiece_align::Script;
use mouthpiece_core::{Fps, Model, Viseme, VisemeSet};
use mouthpiece_sync::{
    script_from_utf8, sync_recognised, sync_transcript, sync_transcript_recognised, warnings,
    Decoded, Dialog, Recogniser, SyncError, SyncOptions, Synced,
};

create_exception!(
    mouthpiece,
    MouthpieceError,
    PyException,
    "A file, model or argument Mouthpiece cannot use; the message says which and why."
);
create_exception!(
    mouthpiece,
    MouthpieceWarning,
    PyUserWarning,
    "Audio that lip-syncs but may not be what was meant (near-silence, clipping, a DC offset), \
     and what transcript mode could not use of a script (guessed words, stretches that did not \
     fit)."
);

/// Turns a library error into a `MouthpieceError` with its message.
pub(crate) fn error(e: impl std::fmt::Display) -> PyErr {
    MouthpieceError::new_err(e.to_string())
}

/// A model the engine runs: `Model.builtin()` or `Model.load(path)`.
#[pyclass(module = "mouthpiece", name = "Model", frozen)]
pub struct PyModel {
    pub(crate) model: Model,
}

#[pymethods]
impl PyModel {
    /// Loads a model file (`.safetensors`, as `mouthpiece train` writes).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyModel> {
        let model = py
            .detach(|| mouthpiece_sync::load_model(Some(&path)))
            .map_err(error)?;
        Ok(PyModel { model })
    }

    /// The model built into the package.
    #[staticmethod]
    fn builtin() -> PyResult<PyModel> {
        let model = mouthpiece_sync::builtin_model().map_err(error)?;
        Ok(PyModel { model })
    }

    /// Algorithmic latency in milliseconds at 16 kHz input (122.5 for the built-in model).
    #[getter]
    fn latency_ms(&self) -> f64 {
        self.model.latency_ms()
    }

    /// The temporal shift d: how many 10 ms steps the model looks ahead.
    #[getter]
    fn shift(&self) -> usize {
        self.model.shift()
    }

    /// Added to closed lips' (M's) log-probability in the decision (1 for the recipes' models,
    /// 0: the network's plain decision); the probabilities reported stay the network's.
    #[getter]
    fn closed_lips_bias(&self) -> f32 {
        self.model.metadata().closed_lips_bias
    }

    /// The same model deciding with closed lips raised e^`bias`-fold (within ±5): more closures
    /// above the model's own bias, fewer below it (`mouthpiece sync --closed-lips BIAS`).
    fn with_closed_lips(&self, bias: f32) -> PyResult<PyModel> {
        let mut model = self.model.clone();
        model
            .set_closed_lips_bias(bias)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PyModel { model })
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(latency_ms={}, shift={})",
            self.model.latency_ms(),
            self.model.shift()
        )
    }
}

/// `model`, or the built-in model when `None`, handed to `body`.
pub(crate) fn with_model<T>(
    model: Option<&Bound<'_, PyModel>>,
    body: impl FnOnce(&Model) -> PyResult<T>,
) -> PyResult<T> {
    match model {
        Some(model) => body(&model.get().model),
        None => body(&mouthpiece_sync::builtin_model().map_err(error)?),
    }
}

/// The one place the package reads a frame-rate argument: a supported rate by its number
/// (24, 24.0, or an NTSC rate by its usual name: 23.976, 29.97, 59.94).
pub(crate) fn frame_rate(fps: &Bound<'_, PyAny>) -> PyResult<Fps> {
    fps.extract::<f64>()
        .ok()
        .and_then(mouthpiece_core::fps::supported_fps_named)
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "fps {fps} is not a supported frame rate; accepted: {}",
                mouthpiece_core::fps::supported_fps_list()
            ))
        })
}

/// A mouth chart by name (`"ch12"`, `"rhubarb"`, `"toonboom"`).
pub(crate) fn viseme_set(name: &str) -> PyResult<VisemeSet> {
    name.parse().map_err(error)
}

/// Lip-syncs a clip; returns its cues, as `mouthpiece sync` writes them.
///
/// `path_or_array` is an audio file (WAV, FLAC, MP3, Ogg Vorbis; any rate and channel count)
/// or a numpy array of samples at `sample_rate` Hz: 1-D mono, or 2-D (frames, channels), which
/// is averaged to mono as files are. Warnings (near-silence, clipping) are issued as
/// `MouthpieceWarning`s; a truncated file is refused unless `allow_incomplete`.
///
/// `dialog` is the text of the clip's script (a `str`, or UTF-8 `bytes`): transcript mode, as
/// `mouthpiece sync --dialog` runs it with the built-in phone models. The mouths follow the
/// script's phones where the audio fits them and come from `model` elsewhere; the script's
/// warnings (guessed words, stretches that did not fit) are `MouthpieceWarning`s too.
///
/// `recognition=True` runs phone recognition, the command line's default for files, instead of
/// a lip-sync model: the built-in phone models hear the phones, which the rule animator
/// animates (the cues of `mouthpiece sync`, and with `dialog` of `mouthpiece sync --dialog`).
#[pyfunction]
#[pyo3(signature = (path_or_array, sample_rate=None, fps=None, viseme_set="ch12", model=None, allow_incomplete=false, dialog=None, recognition=false))]
#[allow(clippy::too_many_arguments)] // Python's keyword arguments
fn sync(
    py: Python<'_>,
    path_or_array: &Bound<'_, PyAny>,
    sample_rate: Option<u32>,
    fps: Option<&Bound<'_, PyAny>>,
    viseme_set: &str,
    model: Option<&Bound<'_, PyModel>>,
    allow_incomplete: bool,
    dialog: Option<&Bound<'_, PyAny>>,
    recognition: bool,
) -> PyResult<Vec<cues::PyCue>> {
    let options = SyncOptions {
        fps: fps.map(frame_rate).transpose()?.unwrap_or(Fps::from(24)),
        set: self::viseme_set(viseme_set)?,
        allow_incomplete,
    };
    let script = dialog.map(script_text).transpose()?;
    let audio = Audio::from_arg(path_or_array, sample_rate)?;
    if recognition {
        if model.is_some() {
            return Err(PyValueError::new_err(
                "recognition runs the phone models, model a lip-sync model: pass one or the other",
            ));
        }
        return recognised(py, &audio, script.as_ref(), &options);
    }
    let track = with_model(model, |model| match &script {
        None => {
            let synced = py.detach(|| audio.sync(model, &options)).map_err(error)?;
            warn_all(py, &synced.audio.warnings)?;
            Ok(synced.track)
        }
        Some(script) => {
            let phone_models = py
                .detach(|| mouthpiece_sync::load_phone_models(&[]))
                .map_err(error)?;
            let dialog = Dialog {
                script,
                phone_models: &phone_models,
            };
            let (decoded, transcribed) = py
                .detach(|| {
                    let decoded = audio.decode(&options)?;
                    let transcribed = sync_transcript(model, dialog, &decoded, &options)?;
                    Ok::<_, SyncError>((decoded, transcribed))
                })
                .map_err(error)?;
            warn_all(py, &decoded.audio.warnings)?;
            let name = &decoded.sound_file;
            warn_all(py, &warnings(&transcribed.alignment, "dialog", name))?;
            Ok(transcribed.track)
        }
    })?;
    Ok(cues::from_track(&track))
}

/// `sync(recognition=True)`: phone recognition with the built-in phone models, with the script
/// where it fits if there is one.
fn recognised(
    py: Python<'_>,
    audio: &Audio,
    script: Option<&Script>,
    options: &SyncOptions,
) -> PyResult<Vec<cues::PyCue>> {
    let (decoded, transcribed) = py
        .detach(|| {
            let recogniser = Recogniser::new(mouthpiece_sync::load_phone_models(&[])?);
            let decoded = audio.decode(options)?;
            let transcribed = match script {
                None => sync_recognised(&recogniser, &decoded, options)?,
                Some(script) => sync_transcript_recognised(&recogniser, script, &decoded, options)?,
            };
            Ok::<_, Box<dyn std::error::Error + Send + Sync>>((decoded, transcribed))
        })
        .map_err(error)?;
    warn_all(py, &decoded.audio.warnings)?;
    if script.is_some() {
        let name = &decoded.sound_file;
        warn_all(py, &warnings(&transcribed.alignment, "dialog", name))?;
    }
    Ok(cues::from_track(&transcribed.track))
}

/// The script `dialog` gives: a `str`, or `bytes` that must be UTF-8.
fn script_text(dialog: &Bound<'_, PyAny>) -> PyResult<Script> {
    if let Ok(bytes) = dialog.cast::<PyBytes>() {
        return script_from_utf8(bytes.as_bytes(), "dialog").map_err(error);
    }
    if dialog.is_instance_of::<PyString>() {
        // A str that cannot be UTF-8 (a lone surrogate) fails here.
        let text: String = dialog
            .extract()
            .map_err(|e| error(format!("dialog: the script is not UTF-8 text: {e}")))?;
        return script_from_utf8(text.as_bytes(), "dialog").map_err(error);
    }
    Err(PyTypeError::new_err(
        "dialog is the text of the script: a str (or UTF-8 bytes)",
    ))
}

/// The audio `sync` is given: a file, or samples (interleaved frames of `channels`) at `rate`.
enum Audio {
    File(PathBuf),
    Samples {
        samples: Vec<f32>,
        rate: u32,
        channels: usize,
    },
}

/// What arrays are called in messages and cue files.
const ARRAY_NAME: &str = "array";

impl Audio {
    fn from_arg(path_or_array: &Bound<'_, PyAny>, sample_rate: Option<u32>) -> PyResult<Audio> {
        if let Ok(path) = path_or_array.extract::<PathBuf>() {
            if sample_rate.is_some() {
                return Err(PyValueError::new_err(
                    "sample_rate is for arrays; a file's own rate is read from the file",
                ));
            }
            return Ok(Audio::File(path));
        }
        let rate = sample_rate
            .ok_or_else(|| PyValueError::new_err("an array of samples needs its sample_rate"))?;
        let (samples, channels) = array_samples(path_or_array)?;
        Ok(Audio::Samples {
            samples,
            rate,
            channels,
        })
    }

    /// Lip-syncs it from the audio alone.
    fn sync(&self, model: &Model, options: &SyncOptions) -> Result<Synced, SyncError> {
        match self {
            Audio::File(path) => mouthpiece_sync::sync_file(model, path, options),
            Audio::Samples {
                samples,
                rate,
                channels,
            } => {
                mouthpiece_sync::sync_buffer(model, options, samples, *rate, *channels, ARRAY_NAME)
            }
        }
    }

    /// Decodes it whole, as `sync` would.
    fn decode(&self, options: &SyncOptions) -> Result<Decoded, SyncError> {
        match self {
            Audio::File(path) => mouthpiece_sync::decode_file(path, options),
            Audio::Samples {
                samples,
                rate,
                channels,
            } => mouthpiece_sync::decode_buffer(options, samples, *rate, *channels, ARRAY_NAME),
        }
    }
}

/// A numpy array's samples as interleaved `float32` frames: mono 1-D or (frames, channels) 2-D.
fn array_samples(array: &Bound<'_, PyAny>) -> PyResult<(Vec<f32>, usize)> {
    let array = stream::to_float32(array)?;
    if let Ok(mono) = array.extract::<PyReadonlyArray1<'_, f32>>() {
        return Ok((mono.as_array().to_vec(), 1));
    }
    if let Ok(frames) = array.extract::<PyReadonlyArray2<'_, f32>>() {
        let channels = frames.shape()[1];
        // Row by row: (frames, channels) in frame order is the interleaved layout.
        return Ok((frames.as_array().iter().copied().collect(), channels));
    }
    Err(PyValueError::new_err(
        "an array of samples is 1-D (mono) or 2-D (frames, channels)",
    ))
}

/// Decodes an audio file (WAV, FLAC, MP3, Ogg Vorbis; any rate and channel count) as `sync`
/// does: returns `(samples, 16000)`, mono float32 samples at 16 kHz. A truncated file is
/// refused unless `allow_incomplete`; warnings are `MouthpieceWarning`s.
#[pyfunction]
#[pyo3(signature = (path, allow_incomplete=false))]
fn load_audio<'py>(
    py: Python<'py>,
    path: PathBuf,
    allow_incomplete: bool,
) -> PyResult<(Bound<'py, PyArray1<f32>>, u32)> {
    let audio = py
        .detach(|| mouthpiece_io::load_audio(&path))
        .map_err(error)?;
    if audio.incomplete && !allow_incomplete {
        return Err(error(format!(
            "{}; pass allow_incomplete=True to use the part that decodes",
            audio.warnings.join("; ")
        )));
    }
    warn_all(py, &audio.warnings)?;
    Ok((audio.samples.into_pyarray(py), audio.sample_rate))
}

/// Issues the decoder's warnings as `MouthpieceWarning`s.
fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    let category = py.get_type::<MouthpieceWarning>();
    for warning in warnings {
        let message = std::ffi::CString::new(warning.replace('\0', " "))?;
        PyErr::warn(py, &category, &message, 1)?;
    }
    Ok(())
}

/// The name of a 12-set viseme (a name such as `"Ah"` or an id 0–11) in chart `viseme_set`:
/// `shape("M", "rhubarb") == "A"`, Rhubarb Lip Sync's mapping.
#[pyfunction]
#[pyo3(signature = (viseme, viseme_set="rhubarb"))]
fn shape(viseme: &Bound<'_, PyAny>, viseme_set: &str) -> PyResult<&'static str> {
    Ok(self::viseme_set(viseme_set)?.shape(parse_viseme(viseme)?))
}

/// A 12-set viseme from its name or id.
pub(crate) fn parse_viseme(viseme: &Bound<'_, PyAny>) -> PyResult<Viseme> {
    if let Ok(id) = viseme.extract::<usize>() {
        return Viseme::from_index(id)
            .ok_or_else(|| PyValueError::new_err(format!("viseme id {id} is not in 0–11")));
    }
    let name: String = viseme.extract()?;
    Viseme::ALL
        .into_iter()
        .find(|v| v.name() == name)
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "{name:?} is not one of the 12 visemes ({})",
                Viseme::ALL.map(Viseme::name).join(", ")
            ))
        })
}

/// The shapes of chart `viseme_set`, in the order the tools list them.
#[pyfunction]
fn shapes(viseme_set: &str) -> PyResult<Vec<&'static str>> {
    Ok(self::viseme_set(viseme_set)?.shapes().to_vec())
}

/// The mouth class (`rest`, `closed`, `teeth`, `open`, `round` or `lipteeth`) of a 12-set
/// viseme, the common ground on which charts are compared.
#[pyfunction]
fn mouth_class(viseme: &Bound<'_, PyAny>) -> PyResult<&'static str> {
    Ok(parse_viseme(viseme)?.mouth_class().name())
}

#[pymodule]
fn mouthpiece(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MouthpieceError", py.get_type::<MouthpieceError>())?;
    m.add("MouthpieceWarning", py.get_type::<MouthpieceWarning>())?;
    m.add("VISEMES", Viseme::ALL.map(Viseme::name).to_vec())?;
    m.add("VISEME_SETS", VisemeSet::ALL.map(VisemeSet::id).to_vec())?;
    m.add(
        "SUPPORTED_FPS",
        mouthpiece_core::fps::SUPPORTED_FPS
            .map(Fps::as_f64)
            .to_vec(),
    )?;
    m.add_class::<PyModel>()?;
    m.add_class::<cues::PyCue>()?;
    m.add_class::<stream::PyEvent>()?;
    m.add_class::<stream::PyLipSync>()?;
    m.add_function(wrap_pyfunction!(sync, m)?)?;
    m.add_function(wrap_pyfunction!(load_audio, m)?)?;
    m.add_function(wrap_pyfunction!(shape, m)?)?;
    m.add_function(wrap_pyfunction!(shapes, m)?)?;
    m.add_function(wrap_pyfunction!(mouth_class, m)?)?;
    cues::register(m)?;
    Ok(())
}
