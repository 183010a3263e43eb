//! Which model a command runs: `--model FILE` (`--phone-model FILE`), or the one built into the
//! binary ([`mouthpiece_sync::model`], which the bindings use too).

use std::path::{Path, PathBuf};

use anyhow::Result;
use mouthpiece_core::Model;

/// Loads the lip-sync model `path`, or the built-in one when `path` is `None`.
pub fn load_model(path: Option<&Path>) -> Result<Model> {
    Ok(mouthpiece_sync::load_model(path)?)
}

/// Loads the model for files (`sync`, `rhubarb`): `path`, or the built-in offline model unless
/// `live` asks for the live one ([`mouthpiece_sync::load_file_model`]).
pub fn load_file_model(path: Option<&Path>, live: bool) -> Result<Model> {
    Ok(mouthpiece_sync::load_file_model(path, live)?)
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
