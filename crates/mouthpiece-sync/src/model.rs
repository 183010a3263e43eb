//! The models a lip sync runs: a model file, or one built into the library. Lip-sync (viseme)
//! models are live (they stream: `live`, the engine) or offline (bidirectional: files only);
//! phone models are the acoustics of phone recognition (the default for files) and of
//! transcript mode. [`FileEngine`] is what lip-syncs a file.

use std::path::{Path, PathBuf};

use mouthpiece_core::{
    check_fps, check_runnable, EngineConfig, EngineError, Model, ModelError, ModelOutputs,
};

// `build.rs` embeds `models/default.safetensors` and the phone models
// `models/phones.safetensors`, `phones-2.safetensors`, … when they exist at build time.
#[cfg(builtin_model)]
const BUILTIN: Option<&[u8]> = Some(include_bytes!(env!("MOUTHPIECE_BUILTIN_MODEL")));
#[cfg(not(builtin_model))]
const BUILTIN: Option<&[u8]> = None;

include!(concat!(env!("OUT_DIR"), "/builtin_phones.rs"));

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
    /// The file was read but is not a model file.
    #[error("{} is not a usable model file: {detail}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        detail: ModelError,
    },
    /// A model of the other kind (a phone model where a lip-sync model is needed, or back).
    #[error(
        "{} is not a {} model: it gives {} classes ({}); {} needs a {} model",
        path.display(), kind(*wanted), got.classes(), kind(*got), use_of(*wanted), kind(*wanted)
    )]
    WrongKind {
        /// The file.
        path: PathBuf,
        /// What it is.
        got: ModelOutputs,
        /// What was needed.
        wanted: ModelOutputs,
    },
    /// The built-in model does not load (a build from a damaged checkout).
    #[error("the built-in {} model is corrupt: {detail}", kind(*outputs))]
    BuiltinCorrupt {
        /// Which built-in model.
        outputs: ModelOutputs,
        /// What is wrong with it.
        detail: ModelError,
    },
    /// This build has no built-in model of that kind.
    #[error(
        "no {} model is built into this library (models/{}.safetensors was absent at build \
         time); pass a model file",
        kind(*.0), builtin_file(*.0)
    )]
    NoBuiltin(ModelOutputs),
}

fn kind(outputs: ModelOutputs) -> &'static str {
    match outputs {
        ModelOutputs::Visemes => "lip-sync",
        ModelOutputs::Phones => "phone",
    }
}

fn use_of(outputs: ModelOutputs) -> &'static str {
    match outputs {
        ModelOutputs::Visemes => "lip sync",
        ModelOutputs::Phones => "transcript mode",
    }
}

fn builtin_file(outputs: ModelOutputs) -> &'static str {
    match outputs {
        ModelOutputs::Visemes => "default",
        ModelOutputs::Phones => "phones",
    }
}

/// Loads the lip-sync model file at `path`, or the built-in one when `path` is `None`.
pub fn load_model(path: Option<&Path>) -> Result<Model, ModelSourceError> {
    load(path, ModelOutputs::Visemes)
}

/// Loads transcript mode's phone models: each file of `paths`, or when there are none the
/// built-in ones (an ensemble: the aligner reads the mean of their probabilities).
pub fn load_phone_models(paths: &[PathBuf]) -> Result<Vec<Model>, ModelSourceError> {
    match paths {
        [] if BUILTIN_PHONES.is_empty() => Err(ModelSourceError::NoBuiltin(ModelOutputs::Phones)),
        [] => BUILTIN_PHONES
            .iter()
            .map(|bytes| builtin_from(bytes, ModelOutputs::Phones))
            .collect(),
        _ => paths
            .iter()
            .map(|path| load(Some(path), ModelOutputs::Phones))
            .collect(),
    }
}

/// The live lip-sync model built into the library (`models/default.safetensors` at build time).
pub fn builtin_model() -> Result<Model, ModelSourceError> {
    load(None, ModelOutputs::Visemes)
}

/// What lip-syncs a file (`sync`, `rhubarb`).
#[derive(Debug)]
pub enum FileEngine {
    /// Phone recognition ([`crate::sync_recognised`]): the phones its models hear, the mean
    /// of their probabilities, rule-animated. The default.
    Recognition(crate::Recogniser),
    /// A lip-sync model: a model file (live or offline), or the built-in live model.
    Visemes(Box<Model>),
}

impl FileEngine {
    /// Whether the engine runs with `config`: a lip-sync model the engine can run
    /// ([`check_runnable`]), or recognition at a supported frame rate (the rule animator
    /// animates any, but the engine's rates are what every command offers).
    pub fn check_runnable(&self, config: EngineConfig) -> Result<(), EngineError> {
        match self {
            FileEngine::Visemes(model) => check_runnable(model, config),
            FileEngine::Recognition(_) => check_fps(config),
        }
    }
}

/// The engine for lip-syncing files: the lip-sync model file `model`; else the built-in live
/// model if `live` asks for it; else phone recognition with the phone model files
/// `phone_models`, or the built-in ones (a build without them runs its live model).
pub fn load_file_engine(
    model: Option<&Path>,
    live: bool,
    phone_models: &[PathBuf],
) -> Result<FileEngine, ModelSourceError> {
    if model.is_some() || live || (phone_models.is_empty() && BUILTIN_PHONES.is_empty()) {
        return load_model(model).map(|model| FileEngine::Visemes(Box::new(model)));
    }
    load_phone_models(phone_models)
        .map(|models| FileEngine::Recognition(crate::Recogniser::new(models)))
}

fn builtin_from(bytes: &[u8], outputs: ModelOutputs) -> Result<Model, ModelSourceError> {
    Model::from_bytes(bytes).map_err(|detail| ModelSourceError::BuiltinCorrupt { outputs, detail })
}

fn load(path: Option<&Path>, wanted: ModelOutputs) -> Result<Model, ModelSourceError> {
    let Some(path) = path else {
        let builtin = match wanted {
            ModelOutputs::Visemes => BUILTIN,
            ModelOutputs::Phones => BUILTIN_PHONES.first().copied(),
        };
        return builtin_from(builtin.ok_or(ModelSourceError::NoBuiltin(wanted))?, wanted);
    };
    let model = read_model_file(path)?;
    match model.outputs() == wanted {
        true => Ok(model),
        false => Err(ModelSourceError::WrongKind {
            path: path.to_path_buf(),
            got: model.outputs(),
            wanted,
        }),
    }
}

/// The model file at `path`, whatever it gives (a lip-sync or a phone model: `info -m`).
pub fn read_model_file(path: &Path) -> Result<Model, ModelSourceError> {
    let bytes = std::fs::read(path).map_err(|detail| ModelSourceError::Read {
        path: path.to_path_buf(),
        detail,
    })?;
    Model::from_bytes(&bytes).map_err(|detail| ModelSourceError::Invalid {
        path: path.to_path_buf(),
        detail,
    })
}
