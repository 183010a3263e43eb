//! Cues and the cue-file writers (Rhubarb Lip Sync 1.14's formats, byte for byte).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use mouthpiece_core::viseme::detect_set;
use mouthpiece_core::{Fps, Viseme, VisemeSet};
use mouthpiece_io::cues::{cues_to_string, Cue, CueFormat, CueTrack, WriteOptions};

use crate::{error, frame_rate, viseme_set};

/// One mouth shape held from `start` to `end` seconds.
#[pyclass(module = "mouthpiece", name = "Cue", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct PyCue {
    /// Start in seconds.
    #[pyo3(get)]
    start: f64,
    /// End in seconds (the next cue's start; the last cue ends with the clip).
    #[pyo3(get)]
    end: f64,
    /// The shape's name in the chart the cues were made in (`"Ah"`, `"X"`, …).
    #[pyo3(get)]
    shape: String,
}

#[pymethods]
impl PyCue {
    #[new]
    fn new(start: f64, end: f64, shape: String) -> PyCue {
        PyCue { start, end, shape }
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let shape = self.shape.as_str().into_pyobject(py)?.repr()?;
        Ok(format!(
            "Cue(start={:?}, end={:?}, shape={shape})",
            self.start, self.end
        ))
    }
}

/// The cues of a track.
pub(crate) fn from_track(track: &CueTrack) -> Vec<PyCue> {
    track
        .cues
        .iter()
        .map(|c| PyCue {
            start: c.start,
            end: c.end,
            shape: c.shape.clone(),
        })
        .collect()
}

/// Writes `cues` (as `sync` returns them; the clip ends with the last cue) in `format`. The
/// chart, whose rest shape ends TSV and DAT files, is `viseme_set` or else told from the names.
fn write(
    cues: Vec<PyCue>,
    format: CueFormat,
    sound_file: &str,
    set: Option<&str>,
    dat_fps: Fps,
    preston_blair: bool,
) -> PyResult<String> {
    let Some(duration) = cues.last().map(|c| c.end) else {
        return Err(PyValueError::new_err(
            "no cues to write: a track has at least one",
        ));
    };
    let set = match set {
        Some(name) => viseme_set(name)?,
        None => {
            let names: Vec<&str> = cues.iter().map(|c| c.shape.as_str()).collect();
            detect_set(&names).ok_or_else(|| {
                PyValueError::new_err(
                    "the cues' shapes are not all of one chart (ch12, rhubarb or toonboom); \
                     pass viseme_set",
                )
            })?
        }
    };
    let track = CueTrack {
        sound_file: sound_file.to_string(),
        duration,
        cues: cues
            .into_iter()
            .map(|c| Cue {
                start: c.start,
                end: c.end,
                shape: c.shape,
            })
            .collect(),
    };
    track.validate("cues").map_err(error)?;
    let options = WriteOptions {
        dat_fps,
        dat_preston_blair: preston_blair,
        rest_shape: rest_shape(set),
    };
    cues_to_string(&track, format, &options).map_err(error)
}

fn rest_shape(set: VisemeSet) -> &'static str {
    set.shape(Viseme::REST)
}

/// Rhubarb's TSV: `start<TAB>shape` lines, then the end time with the rest shape.
#[pyfunction]
#[pyo3(signature = (cues, viseme_set=None))]
fn to_tsv(cues: Vec<PyCue>, viseme_set: Option<&str>) -> PyResult<String> {
    write(cues, CueFormat::Tsv, "", viseme_set, Fps::from(24), false)
}

/// Rhubarb's JSON; `sound_file` goes into its metadata (`mouthpiece sync` writes the file name).
#[pyfunction]
#[pyo3(signature = (cues, sound_file="", viseme_set=None))]
fn to_json(cues: Vec<PyCue>, sound_file: &str, viseme_set: Option<&str>) -> PyResult<String> {
    write(
        cues,
        CueFormat::Json,
        sound_file,
        viseme_set,
        Fps::from(24),
        false,
    )
}

/// Rhubarb's XML; `sound_file` goes into its metadata.
#[pyfunction]
#[pyo3(signature = (cues, sound_file="", viseme_set=None))]
fn to_xml(cues: Vec<PyCue>, sound_file: &str, viseme_set: Option<&str>) -> PyResult<String> {
    write(
        cues,
        CueFormat::Xml,
        sound_file,
        viseme_set,
        Fps::from(24),
        false,
    )
}

/// A Moho / OpenToonz switch file at `fps`; `preston_blair` names Rhubarb's letters as Preston
/// Blair's (`MBP`, `etc`, …).
#[pyfunction]
#[pyo3(signature = (cues, fps=None, viseme_set=None, preston_blair=false))]
fn to_dat(
    cues: Vec<PyCue>,
    fps: Option<&Bound<'_, PyAny>>,
    viseme_set: Option<&str>,
    preston_blair: bool,
) -> PyResult<String> {
    let fps = fps.map(frame_rate).transpose()?.unwrap_or(Fps::from(24));
    write(cues, CueFormat::Dat, "", viseme_set, fps, preston_blair)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(to_tsv, m)?)?;
    m.add_function(wrap_pyfunction!(to_json, m)?)?;
    m.add_function(wrap_pyfunction!(to_xml, m)?)?;
    m.add_function(wrap_pyfunction!(to_dat, m)?)?;
    Ok(())
}
