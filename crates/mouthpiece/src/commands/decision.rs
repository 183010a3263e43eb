//! The decision option of the commands that run a lip-sync model (`sync`, `live`, `eval`).

use anyhow::Result;
use mouthpiece_core::model::{closed_lips_bias_in_range, MAX_CLOSED_LIPS_BIAS};
use mouthpiece_core::Model;
use mouthpiece_sync::Recogniser;

use crate::exit::usage;

/// The decision option of the commands that run a lip-sync model.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct DecisionArgs {
    /// Raise closed lips' (M's) probability e^BIAS-fold in the decision instead of by the
    /// model's own bias (`info` shows it); phone recognition raises B, M and P's (by 1 unless
    /// given). 0 is the network's plain decision, more shows more closures, less fewer (within
    /// ±5).
    #[arg(long, value_name = "BIAS", allow_hyphen_values = true, value_parser = parse_bias)]
    pub closed_lips: Option<f32>,
}

impl DecisionArgs {
    /// `model` with the asked-for bias, or a usage error naming the option.
    pub fn apply(&self, mut model: Model) -> Result<Model> {
        if let Some(bias) = self.closed_lips {
            model
                .set_closed_lips_bias(bias)
                .map_err(|e| usage(format!("--closed-lips {bias}: {e}")))?;
        }
        Ok(model)
    }

    /// `recogniser` with the asked-for bias.
    pub fn apply_to_recogniser(&self, mut recogniser: Recogniser) -> Recogniser {
        if let Some(bias) = self.closed_lips {
            recogniser.closed_lips_bias = bias;
        }
        recogniser
    }
}

fn parse_bias(text: &str) -> Result<f32, String> {
    let bias: f32 = text.parse().map_err(|_| "not a number".to_string())?;
    match closed_lips_bias_in_range(bias) {
        true => Ok(bias),
        false => Err(format!("not within ±{MAX_CLOSED_LIPS_BIAS}")),
    }
}
