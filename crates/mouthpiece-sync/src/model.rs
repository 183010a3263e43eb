//! The model a lip sync runs: a model file, or the one built into the library.

use std::path::{Path, PathBuf};

use mouthpiece_core::{Model, ModelError};

// `build.rs` embeds `models/default.safetensors` when the file exists at build time.
#[cfg(builtin_model)]
const BUILTIN: Option<&[u8]> = Some(include_bytes!(env!("MOUTHPIECE_BUILTIN_MODEL")));
#[cfg(not(builtin_model))]
const BUILTIN: Option<&[u8]> = None;

/// Why a model could not be had.
#[derive(Debug, thiserror::Error)]
pub enum ModelSourceError {
    /// The model file could not be read.
    #[error("cannot read model file {}: {detail}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What reading it said.
        detail: std::io::Error,
    },
    /// The file was read but is not a model the engine can run.
    #[error("{} is not a usable model file: {detail}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        detail: ModelError,
    },
    /// The built-in model does not load (a build from a damaged checkout).
    #[error("the built-in model is corrupt: {0}")]
    BuiltinCorrupt(ModelError),
    /// This build has no built-in model.
    #[error(
        "no model is built into this library (models/default.safetensors was absent at build \
         time); pass a model file"
    )]
    NoBuiltin,
}

/// Loads the model file at `path`, or the built-in model when `path` is `None`.
pub fn load_model(path: Option<&Path>) -> Result<Model, ModelSourceError> {
    let Some(path) = path else {
        return builtin_model();
    };
    let bytes = std::fs::read(path).map_err(|detail| ModelSourceError::Read {
        path: path.to_path_buf(),
        detail,
    })?;
    Model::from_bytes(&bytes).map_err(|detail| ModelSourceError::Invalid {
        path: path.to_path_buf(),
        detail,
    })
}

/// The model built into the library (`models/default.safetensors` at build time).
pub fn builtin_model() -> Result<Model, ModelSourceError> {
    let bytes = BUILTIN.ok_or(ModelSourceError::NoBuiltin)?;
    Model::from_bytes(bytes).map_err(ModelSourceError::BuiltinCorrupt)
}
