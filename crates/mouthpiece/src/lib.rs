//! What the `mouthpiece` and `rhubarb` executables share: the choice of model, Rhubarb Lip
//! Sync's command line (run by `rhubarb` and by `mouthpiece rhubarb`) and transcript mode's
//! outputs beside the cues (the mode itself is `mouthpiece_sync::sync_transcript`).

pub mod model_source;
pub mod rhubarb;
pub mod transcript;
