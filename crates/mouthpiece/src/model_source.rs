//! Which model a command runs: `--model FILE` (`--phone-model FILE`), or the one built into the
//! binary ([`mouthpiece_sync::model`], which the bindings use too).

use std::path::{Path, PathBuf};

use anyhow::Result;
use mouthpiece_core::Model;
use mouthpiece_sync::FileEngine;

/// Loads the lip-sync model `path`, or the built-in one when `path` is `None`.
pub fn load_model(path: Option<&Path>) -> Result<Model> {
    Ok(mouthpiece_sync::load_model(path)?)
}

/// Reads the model file `path`, a lip-sync or a phone model.
pub fn read_model_file(path: &Path) -> Result<Model> {
    Ok(mouthpiece_sync::read_model_file(path)?)
}

/// Loads the engine for files (`sync`, `rhubarb`): the lip-sync model `path`, the built-in
/// live model if `live`, else phone recognition ([`mouthpiece_sync::load_file_engine`]).
pub fn load_file_engine(path: Option<&Path>, live: bool, phones: &[PathBuf]) -> Result<FileEngine> {
    Ok(mouthpiece_sync::load_file_engine(path, live, phones)?)
}

/// Loads transcript mode's phone models: each of `paths`, or the built-in one when there are
/// none.
pub fn load_phone_models(paths: &[PathBuf]) -> Result<Vec<Model>> {
    Ok(mouthpiece_sync::load_phone_models(paths)?)
}

/// How the model was chosen, for `info`.
pub fn describe_source(path: Option<&Path>) -> String {
    match path {
        Some(p) => p.display().to_string(),
        None => "built-in".to_string(),
    }
}
