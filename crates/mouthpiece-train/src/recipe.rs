//! Named training recipes: every hyper-parameter of a run, recorded in the model's provenance.

use crate::error::TrainError;
use mouthpiece_core::model::{closed_lips_bias_in_range, layers_problem, MAX_CLOSED_LIPS_BIAS};
use mouthpiece_perturb::AugmentSpec;
use serde::{Deserialize, Serialize};

/// Everything that decides how a model is trained, apart from the data and the seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recipe {
    /// `paper` or `default` (or a custom name).
    pub name: String,
    /// LSTM hidden size.
    pub hidden: usize,
    /// Stacked unidirectional LSTM layers, 1 to the engine's `MAX_LAYERS` (1: the paper's; an
    /// offline model has one). Each adds a layer's arithmetic per step and no latency. Recipes
    /// recorded before it existed read as 1.
    #[serde(default = "one_layer")]
    pub layers: usize,
    /// Temporal shift d in 10 ms steps: the output after feature frame t is scored against the
    /// target of step t − d.
    pub shift: usize,
    /// Adam step size in the first epoch.
    pub learning_rate: f64,
    /// The step size is multiplied by this after every epoch (1: constant, the paper).
    #[serde(default = "constant_rate")]
    pub lr_decay: f64,
    /// Dropout probability on the LSTM outputs, before the linear layer.
    pub dropout: f32,
    /// Sequences (or chunks) per batch.
    pub batch_size: usize,
    /// Upper bound on epochs.
    pub max_epochs: usize,
    /// Early stopping: stop after this many epochs without a better validation accuracy.
    pub patience: usize,
    /// Train on pieces of at most this many target steps (the LSTM state starts at zero in each)
    /// instead of whole utterances; `None` is the paper's whole sequences.
    pub chunk_steps: Option<usize>,
    /// Rescale gradients whose global L2 norm exceeds this (`None`: no clipping, the paper).
    pub grad_clip: Option<f32>,
    /// Signal-level augmentation: perturbed copies of every training recording (`None`: the
    /// recordings as they are, the paper).
    #[serde(default)]
    pub augment: Option<AugmentSpec>,
    /// Validate and export an exponential moving average of the weights with this decay per
    /// update ([`crate::average`]) instead of the last weights (`None`: the last weights, the
    /// paper).
    #[serde(default)]
    pub weight_average: Option<f64>,
    /// Export the mean of the judged weights of the run's last N epochs
    /// ([`crate::epoch_mean`]) instead of the best epoch's (`None`: the best epoch's, the paper).
    /// The best epoch still decides early stopping; a shorter run averages all its epochs.
    #[serde(default)]
    pub epoch_average: Option<usize>,
    /// Share ε of each training target spread evenly over all classes (0: one-hot targets, the
    /// paper). Validation loss is always measured against one-hot targets.
    #[serde(default)]
    pub label_smoothing: f32,
    /// Weight of a second cross-entropy on the mouth classes (each the sum of its visemes'
    /// probabilities) added to the training loss (0: the visemes' alone, the paper).
    #[serde(default)]
    pub mouth_class_loss: f32,
    /// A second LSTM reads each sequence backwards (an offline model for `sync`: it needs the
    /// whole recording, so it has no latency to speak of and the engine cannot stream it).
    #[serde(default)]
    pub bidirectional: bool,
    /// After training, offset the output biases so that on the validation recordings each
    /// viseme is decided about as often as the references show it ([`crate::calibrate`]).
    #[serde(default)]
    pub prior_matching: bool,
    /// Weight of an auxiliary cross-entropy on the phone class of each step, from extra outputs
    /// of the output layer that are trained and then dropped (the model file has the visemes'
    /// alone); the phones are the corpus's `phones` tiers (0: no auxiliary loss, the paper).
    #[serde(default)]
    pub phone_loss: f32,
    /// Share of each scored step's training target taken from the teachers' probabilities
    /// when the run has teachers (`mouthpiece train --teacher MODEL`, [`crate::teacher`]); the
    /// rest is the reference's. Unused without a teacher (0: none with one either, the paper).
    #[serde(default)]
    pub distill: f32,
    /// The teachers' probabilities for a perturbed copy are those they give its clean recording,
    /// moved by the copy's speed change as its labels are, rather than those of the copy as they
    /// hear it: the student learns to hear through the room and the noise what the teacher hears
    /// without them (false: each copy as the teachers hear it).
    #[serde(default)]
    pub teach_from_clean: bool,
    /// The closed-lips bias a viseme model is exported with: added to M's log-probability in
    /// the engine's decision ([`mouthpiece_core::decision::Decision`]), not to the weights, so
    /// the probabilities it reports, teaches and is fine-tuned from stay the network's (0: the
    /// plain decision, the paper). Phone models are exported without one.
    #[serde(default)]
    pub closed_lips_bias: f32,
    /// Weight of each training step whose reference is closed lips (M) in the viseme loss,
    /// teacher's share included: more than 1 makes a missed closure cost more than another
    /// miss while the network learns (1: every step alike, the paper; recipes recorded before
    /// it existed read as 1).
    #[serde(default = "unit_weight")]
    pub closed_lips_weight: f32,
}

fn constant_rate() -> f64 {
    1.0
}

fn unit_weight() -> f32 {
    1.0
}

fn one_layer() -> usize {
    1
}

/// The recipes `--recipe` accepts.
pub const RECIPE_NAMES: [&str; 3] = ["paper", "default", "offline"];

impl Recipe {
    /// The paper's recipe ("Training"): hidden 200, d = 6, Adam with learning rate 0.001,
    /// dropout 0.5, batches of 20 whole sequences, up to 200 epochs ("until convergence"),
    /// validation each epoch keeping the best; the patience of 20 epochs is ours (the paper
    /// trained to 200).
    pub fn paper() -> Self {
        Recipe {
            name: "paper".into(),
            hidden: 200,
            layers: 1,
            shift: 6,
            learning_rate: 0.001,
            lr_decay: 1.0,
            dropout: 0.5,
            batch_size: 20,
            max_epochs: 200,
            patience: 20,
            chunk_steps: None,
            grad_clip: None,
            augment: None,
            weight_average: None,
            epoch_average: None,
            label_smoothing: 0.0,
            mouth_class_loss: 0.0,
            bidirectional: false,
            prior_matching: false,
            phone_loss: 0.0,
            distill: 0.0,
            teach_from_clean: false,
            closed_lips_bias: 0.0,
            closed_lips_weight: 1.0,
        }
    }

    /// The recipe `mouthpiece train` uses unless told otherwise: the paper's features and
    /// latency (d = 6: 123 ms) with two stacked LSTM layers of 256 units instead of one of 200,
    /// Adam at 0.002 (the paper's 0.001 peaked lower and later on VCC2016), nine epochs (to fit
    /// 15 minutes of a 2-core machine; see the last paragraph), and every signal
    /// perturbation (speed, vocal-tract length, noise, room, telephone band; three copies per
    /// recording): on the dev speakers they cost nothing clean and recover 14–29 points under
    /// noise, reverberation and the telephone band.
    ///
    /// It trains on 200 ms pieces of the recordings (each from a zeroed LSTM state) rather than
    /// whole sentences: 17 times as many Adam updates for the same arithmetic, and the best
    /// validation accuracy in a third of the epochs (experiment 3 of docs/experiments.md). The
    /// weights validated and exported are their moving average over about the last 1000
    /// updates. The wider layer adds about 0.7 points on both scores over 200 units (mean of
    /// three seeds, docs/robustness.md); wider still (320) gained nothing more.
    ///
    /// An auxiliary loss on each step's phone (weight 0.5; the outputs are dropped at export)
    /// added 0.9 points of mouth class, 0.9 of the 12-set and 1.4 of closed-lip recall on the
    /// dev speakers (mean of three seeds, docs/robustness.md). Given a `--teacher` (the
    /// offline model), half of each step's target is the teacher's probabilities: another 0.5
    /// of mouth class and 0.7 of the 12-set (three seeds, docs/robustness.md).
    ///
    /// The exported model raises closed lips' probability e-fold in its decision: on the dev
    /// speakers' unheard voices that showed M on 53.5% of its frames instead of 38.4% for 0.16
    /// points of mouth class (three seeds, docs/robustness.md, "Closed lips in the decision").
    ///
    /// With the LibriSpeech voices one layer was the limit: a second (no latency added) gained
    /// 1.0 of the 12-set, 0.3 of mouth class and 4 points of closed lips, and exporting the mean
    /// of the last ten epochs' weights instead of the best epoch's another 0.5 and 0.4 (three
    /// seeds, docs/robustness.md, "Two stacked layers"), for twice the training arithmetic and
    /// three times the engine's time per hop. Nine epochs with the mean of the last six (no
    /// early stopping) keep the live bar of issue 14 (three seeds: 70.53 / 76.50 against
    /// 70.80 / 76.68 for up to 30 epochs and the mean of the last ten) in 12 minutes instead of
    /// 30–50, for 2.8 points fewer closed lips (docs/robustness.md, "Nine epochs").
    pub fn default_recipe() -> Self {
        Recipe {
            name: "default".into(),
            hidden: 256,
            layers: 2,
            epoch_average: Some(6),
            learning_rate: 0.002,
            max_epochs: 9,
            patience: 9,
            chunk_steps: Some(20),
            augment: AugmentSpec::parse("speed,vtlp,noise,reverb,phone").expect("valid list"),
            weight_average: Some(0.999),
            phone_loss: 0.5,
            distill: 0.5,
            closed_lips_bias: 1.0,
            ..Recipe::paper()
        }
    }

    /// The offline model for files (`sync`, `rhubarb`): the default recipe with one layer, a
    /// second, backward LSTM and no temporal shift (the backward direction sees the future),
    /// trained on 500 ms pieces so that each piece's backward pass has some future to read, the
    /// best epoch exported (as measured), early stopping within 30 epochs. The auxiliary phone
    /// loss is kept: it added 0.5 points of mouth class and 0.4 of the 12-set (seed 1,
    /// docs/robustness.md).
    pub fn offline() -> Self {
        Recipe {
            name: "offline".into(),
            shift: 0,
            layers: 1,
            epoch_average: None,
            max_epochs: 30,
            patience: 8,
            bidirectional: true,
            chunk_steps: Some(50),
            ..Recipe::default_recipe()
        }
    }

    /// The recipe called `name`.
    pub fn named(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(Recipe::paper()),
            "default" => Some(Recipe::default_recipe()),
            "offline" => Some(Recipe::offline()),
            _ => None,
        }
    }

    /// Auxiliary outputs the network trains with: the phone classes for a `phone_loss`.
    pub fn aux_classes(&self) -> usize {
        match self.phone_loss > 0.0 {
            true => mouthpiece_core::phones::PHONE_CLASSES.len(),
            false => 0,
        }
    }

    /// The Adam step size of epoch `epoch` (0-based).
    pub fn learning_rate_at(&self, epoch: usize) -> f64 {
        self.learning_rate * self.lr_decay.powi(epoch as i32)
    }

    /// Checks that the values can train anything.
    pub fn validate(&self) -> Result<(), TrainError> {
        let fail = |what: &str| {
            Err(TrainError::Invalid(format!(
                "recipe {:?}: {what}",
                self.name
            )))
        };
        if self.hidden == 0 || self.batch_size == 0 || self.max_epochs == 0 {
            return fail("hidden, batch_size and max_epochs must be positive");
        }
        if let Some(why) = layers_problem(self.layers, self.bidirectional) {
            return fail(&why);
        }
        if !(self.learning_rate > 0.0 && self.learning_rate.is_finite()) {
            return fail("learning_rate must be positive");
        }
        if self.lr_decay.is_nan() || self.lr_decay <= 0.0 || self.lr_decay > 1.0 {
            return fail("lr_decay must be in (0, 1]");
        }
        if !(0.0..1.0).contains(&self.dropout) {
            return fail("dropout must be in [0, 1)");
        }
        if self.chunk_steps == Some(0) {
            return fail("chunk_steps must be positive");
        }
        if self.grad_clip.is_some_and(|c| c.is_nan() || c <= 0.0) {
            return fail("grad_clip must be positive");
        }
        if self
            .weight_average
            .is_some_and(|d| d.is_nan() || d <= 0.0 || d >= 1.0)
        {
            return fail("weight_average must be in (0, 1)");
        }
        if self
            .epoch_average
            .is_some_and(|n| n == 0 || n > self.max_epochs)
        {
            return fail("epoch_average must be 1 to max_epochs");
        }
        if !(0.0..=1.0).contains(&self.distill) {
            return fail("distill must be in [0, 1]");
        }
        if !(0.0..1.0).contains(&self.label_smoothing) {
            return fail("label_smoothing must be in [0, 1)");
        }
        if !(self.mouth_class_loss >= 0.0 && self.mouth_class_loss.is_finite()) {
            return fail("mouth_class_loss must be 0 or more");
        }
        if !(self.phone_loss >= 0.0 && self.phone_loss.is_finite()) {
            return fail("phone_loss must be 0 or more");
        }
        if !(self.closed_lips_weight > 0.0 && self.closed_lips_weight <= 100.0) {
            return fail("closed_lips_weight must be in (0, 100]");
        }
        if !closed_lips_bias_in_range(self.closed_lips_bias) {
            return fail(&format!(
                "closed_lips_bias must be within ±{MAX_CLOSED_LIPS_BIAS}"
            ));
        }
        if self
            .augment
            .as_ref()
            .is_some_and(|a| a.copies == 0 || a.copies > crate::copies::MAX_COPIES)
        {
            return fail("augment.copies must be 1 to 16");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mouthpiece_core::model::MAX_LAYERS;

    #[test]
    fn paper_recipe_is_the_papers() {
        let p = Recipe::paper();
        assert_eq!(
            (p.hidden, p.shift, p.batch_size, p.max_epochs),
            (200, 6, 20, 200)
        );
        assert_eq!((p.learning_rate, p.dropout), (0.001, 0.5));
        assert_eq!(p.chunk_steps, None);
        assert_eq!((&p.augment, p.weight_average), (&None, None));
        p.validate().unwrap();
    }

    #[test]
    fn default_recipe_keeps_the_papers_latency_with_two_wider_layers() {
        let d = Recipe::default_recipe();
        assert_eq!((d.hidden, d.shift), (256, Recipe::paper().shift));
        assert_eq!((d.layers, d.epoch_average), (2, Some(6)));
        // Nine epochs, none stopped early: the mean of epochs 4–9.
        assert_eq!((d.max_epochs, d.patience), (9, 9));
        let o = Recipe::offline();
        assert_eq!((o.layers, o.epoch_average, o.hidden), (1, None, 256));
        assert_eq!((o.max_epochs, o.patience), (30, 8));
        assert_eq!((d.label_smoothing, d.mouth_class_loss), (0.0, 0.0));
        assert_eq!((d.phone_loss, Recipe::offline().phone_loss), (0.5, 0.5));
        assert_eq!((d.distill, Recipe::paper().distill), (0.5, 0.0));
        assert_eq!((d.closed_lips_weight, o.closed_lips_weight), (1.0, 1.0));
    }

    #[test]
    fn closed_lips_weight_is_positive_and_older_recipes_weigh_every_step_alike() {
        let with = |closed_lips_weight| {
            Recipe {
                closed_lips_weight,
                ..Recipe::default_recipe()
            }
            .validate()
        };
        assert!(with(2.5).is_ok());
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            let err = with(bad).unwrap_err().to_string();
            assert!(
                err.contains("closed_lips_weight must be in (0, 100]"),
                "{err}"
            );
        }
        let mut json = serde_json::to_value(Recipe::default_recipe()).unwrap();
        json.as_object_mut().unwrap().remove("closed_lips_weight");
        let old: Recipe = serde_json::from_value(json).unwrap();
        assert_eq!(old.closed_lips_weight, 1.0);
    }

    #[test]
    fn layers_are_checked_and_older_recipes_have_one() {
        let with = |layers, r: Recipe| Recipe { layers, ..r }.validate();
        assert!(with(2, Recipe::default_recipe()).is_ok());
        for bad in [0, MAX_LAYERS + 1] {
            let err = with(bad, Recipe::default_recipe()).unwrap_err().to_string();
            assert!(
                err.contains(&format!("layers {bad} is not within 1 to")),
                "{err}"
            );
        }
        let err = with(2, Recipe::offline()).unwrap_err().to_string();
        assert!(err.contains("bidirectional"), "{err}");
        let mut json = serde_json::to_value(Recipe::offline()).unwrap();
        json.as_object_mut().unwrap().remove("layers").unwrap();
        let read: Recipe = serde_json::from_value(json).unwrap();
        assert_eq!(read, Recipe::offline());
    }

    #[test]
    fn an_epoch_average_is_over_one_to_max_epochs() {
        let with = |n| {
            let recipe = Recipe {
                epoch_average: Some(n),
                ..Recipe::paper()
            };
            recipe.validate().map_err(|e| e.to_string())
        };
        assert!(with(1).is_ok() && with(200).is_ok());
        for bad in [0, 201] {
            let err = with(bad).unwrap_err();
            assert!(
                err.contains("epoch_average must be 1 to max_epochs"),
                "{err}"
            );
        }
    }

    #[test]
    fn every_named_recipe_exists_and_is_valid() {
        for name in RECIPE_NAMES {
            let r = Recipe::named(name).unwrap();
            assert_eq!(r.name, name);
            r.validate().unwrap();
        }
        assert!(Recipe::named("nope").is_none());
    }
}
