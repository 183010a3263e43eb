//! What the `mouthpiece` and `rhubarb` executables share: the choice of model, and Rhubarb
//! Lip Sync's command line (run by `rhubarb` and by `mouthpiece rhubarb`).

pub mod model_source;
pub mod rhubarb;
