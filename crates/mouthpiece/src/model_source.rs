//! Which model a command runs: `--model FILE` (`--phone-model FILE`), or the one built into the
//! binary.

use std::path::Path;

use anyhow::{bail, Context, Result};
use mouthpiece_core::{Model, ModelOutputs};

#[cfg(builtin_model)]
const BUILTIN: Option<&[u8]> = Some(include_bytes!(env!("MOUTHPIECE_BUILTIN_MODEL")));
#[cfg(not(builtin_model))]
const BUILTIN: Option<&[u8]> = None;

#[cfg(builtin_phone_model)]
const BUILTIN_PHONES: Option<&[u8]> = Some(include_bytes!(env!("MOUTHPIECE_BUILTIN_PHONE_MODEL")));
#[cfg(not(builtin_phone_model))]
const BUILTIN_PHONES: Option<&[u8]> = None;

/// Loads the lip-sync model `path`, or the built-in one when `path` is `None`.
pub fn load_model(path: Option<&Path>) -> Result<Model> {
    load(path, ModelOutputs::Visemes)
}

/// Loads the phone model `path` (transcript mode), or the built-in one when `path` is `None`.
pub fn load_phone_model(path: Option<&Path>) -> Result<Model> {
    load(path, ModelOutputs::Phones)
}

fn load(path: Option<&Path>, outputs: ModelOutputs) -> Result<Model> {
    let (builtin, file, option) = match outputs {
        ModelOutputs::Visemes => (BUILTIN, "default", "--model"),
        ModelOutputs::Phones => (BUILTIN_PHONES, "phones", "--phone-model"),
    };
    let model = match path {
        Some(path) => {
            let bytes = std::fs::read(path)
                .with_context(|| format!("cannot read model file {}", path.display()))?;
            Model::from_bytes(&bytes)
                .with_context(|| format!("{} is not a usable model file", path.display()))?
        }
        None => match builtin {
            Some(bytes) => Model::from_bytes(bytes).context("the built-in model is corrupt")?,
            None => bail!(
                "no {} model is built into this binary (models/{file}.safetensors was absent at \
                 build time); pass one with {option} FILE",
                kind(outputs)
            ),
        },
    };
    if model.outputs() != outputs {
        let name = path.map_or("the model".into(), |p| p.display().to_string());
        bail!(
            "{name} is a {} model where a {} model is needed ({option} takes {} models)",
            kind(model.outputs()),
            kind(outputs),
            kind(outputs)
        );
    }
    Ok(model)
}

fn kind(outputs: ModelOutputs) -> &'static str {
    match outputs {
        ModelOutputs::Visemes => "lip-sync (viseme)",
        ModelOutputs::Phones => "phone",
    }
}

/// How the model was chosen, for `info`.
pub fn describe_source(path: Option<&Path>) -> String {
    match path {
        Some(p) => p.display().to_string(),
        None => "built-in".to_string(),
    }
}
