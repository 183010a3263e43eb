//! Models: a model file or the built-in one.

use std::ffi::c_char;
use std::path::Path;

use mouthpiece_core::Model;

use crate::status::{guard, infallible, non_null, utf8, write_out, Failure, MpStatus};

/// A loaded model (opaque). Immutable: one model may serve any number of engines and threads.
pub struct MpModel(pub(crate) Model);

/// Loads the model file at `path` (UTF-8) into `*out`; free it with mp_model_free.
#[no_mangle]
pub extern "C" fn mp_model_load(path: *const c_char, out: *mut *mut MpModel) -> MpStatus {
    guard(|| {
        let path = utf8(path, "path")?;
        let model = mouthpiece_sync::load_model(Some(Path::new(path)))
            .map_err(|e| Failure::new(MpStatus::Model, e))?;
        write_out(out, "out", Box::into_raw(Box::new(MpModel(model))))
    })
}

/// Loads the model built into the library into `*out`; free it with mp_model_free.
#[no_mangle]
pub extern "C" fn mp_model_builtin(out: *mut *mut MpModel) -> MpStatus {
    guard(|| {
        let model = builtin()?;
        write_out(out, "out", Box::into_raw(Box::new(MpModel(model))))
    })
}

/// The built-in model, or a model failure.
pub(crate) fn builtin() -> Result<Model, Failure> {
    mouthpiece_sync::builtin_model().map_err(|e| Failure::new(MpStatus::Model, e))
}

/// The model's algorithmic latency in milliseconds at 16 kHz input (122.5 for the built-in
/// model); 0 for NULL.
#[no_mangle]
pub extern "C" fn mp_model_latency_ms(model: *const MpModel) -> f64 {
    infallible(0.0, || {
        non_null(model, "model").map_or(0.0, |m| m.0.latency_ms())
    })
}

/// Writes to `*out` a copy of `model` that decides with closed lips (M) raised e^`bias`-fold
/// instead of by the model's own bias (`mouthpiece sync --closed-lips BIAS`; within ±5): more
/// closures above it, fewer below it. `model` is unchanged; free both with mp_model_free.
#[no_mangle]
pub extern "C" fn mp_model_with_closed_lips(
    model: *const MpModel,
    bias: f32,
    out: *mut *mut MpModel,
) -> MpStatus {
    guard(|| {
        let mut copy = non_null(model, "model")?.0.clone();
        copy.set_closed_lips_bias(bias)
            .map_err(|e| Failure::new(MpStatus::InvalidArgument, e))?;
        write_out(out, "out", Box::into_raw(Box::new(MpModel(copy))))
    })
}

/// Frees a model from mp_model_load, mp_model_builtin or mp_model_with_closed_lips (NULL is ignored). Engines made from it
/// stay usable.
#[no_mangle]
pub extern "C" fn mp_model_free(model: *mut MpModel) {
    if !model.is_null() {
        // SAFETY: `model` came from Box::into_raw in this module and is freed once.
        infallible((), || drop(unsafe { Box::from_raw(model) }));
    }
}
