//! What the `mouthpiece` and `rhubarb` executables share: the choice of model, Rhubarb Lip
//! Sync's command line (run by `rhubarb` and by `mouthpiece rhubarb`) and transcript mode.

pub mod model_source;
pub mod rhubarb;
pub mod transcript;
