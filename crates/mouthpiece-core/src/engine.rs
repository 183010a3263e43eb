//! The streaming engine: samples in, timestamped viseme events out.
//!
//! [`LipSync`] chains the feature extractor, the normalisation, the LSTM with its temporal shift,
//! the per-step [decision](crate::decision) and the [`VisemeFilter`]. Push chunks of any size; each completed output frame is reported
//! once, in order, through a callback that borrows the engine's buffers (so pushing never
//! allocates). [`LipSync::finish`] ends the stream as if the microphone went silent, so the last
//! frames come out; the offline path ([`sync_samples`]) is exactly push-then-finish, which is why
//! streaming and offline results are identical however the input is chunked.

use crate::decision::decide;
use crate::features::{FeatureConfigError, FeatureExtractor};
use crate::filter::{VisemeFilter, NOISE_FILTER_LOOKAHEAD};
use crate::fps::{supported_fps_list, Fps, SUPPORTED_FPS};
use crate::model::lstm::softmax;
use crate::model::{Lstm, LstmState, Model, ModelOutputs};
use crate::resample::{BlockResampler, ResampleError};
use crate::viseme::{Viseme, NUM_VISEMES};

/// How the engine is run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EngineConfig {
    /// Output frame rate (24 by default; one of [`SUPPORTED_FPS`]; `Fps::from(30)`).
    pub fps: Fps,
    /// Sample rate of the pushed audio; anything other than the model's rate is resampled.
    pub input_rate: u32,
}

impl Default for EngineConfig {
    fn default() -> Self {
        EngineConfig {
            fps: Fps::whole(24),
            input_rate: crate::SAMPLE_RATE,
        }
    }
}

/// Why an engine cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The frame rate is not one of [`SUPPORTED_FPS`].
    #[error("unsupported output frame rate {0} fps (supported: {list})", list = supported_fps_list())]
    Fps(Fps),
    /// The model's feature configuration cannot be run.
    #[error(transparent)]
    Features(#[from] FeatureConfigError),
    /// The input rate cannot be resampled to the model's.
    #[error(transparent)]
    Resampler(#[from] ResampleError),
    /// The model outputs phones (the transcript aligner's), not visemes.
    #[error("this is a phone model (the transcript aligner's), not a viseme model: it cannot drive the engine")]
    PhoneModel,
}

/// One output frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VisemeEvent<'a> {
    /// Output frame index at the output rate, from the start of the stream.
    pub frame: u64,
    /// Start of the frame in seconds of stream time (`frame / fps`).
    pub time: f64,
    /// The viseme to show from this frame on.
    pub viseme: Viseme,
    /// The model's class probabilities for the 10 ms step sampled for this frame (before the
    /// filter), in viseme index order.
    pub probabilities: &'a [f32],
}

impl VisemeEvent<'_> {
    /// A copy that owns its probabilities.
    pub fn to_owned(&self) -> OwnedVisemeEvent {
        let mut probabilities = [0.0; NUM_VISEMES];
        probabilities.copy_from_slice(self.probabilities);
        OwnedVisemeEvent {
            frame: self.frame,
            time: self.time,
            viseme: self.viseme,
            probabilities,
        }
    }
}

/// A [`VisemeEvent`] that owns its probabilities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OwnedVisemeEvent {
    /// Output frame index at the output rate.
    pub frame: u64,
    /// Start of the frame in seconds of stream time.
    pub time: f64,
    /// The viseme to show from this frame on.
    pub viseme: Viseme,
    /// The model's class probabilities for the frame, by viseme index.
    pub probabilities: [f32; NUM_VISEMES],
}

/// A real-time lip-sync stream.
pub struct LipSync {
    /// Passes samples through when the input is at the model's rate.
    resampler: BlockResampler,
    extractor: FeatureExtractor,
    decoder: Decoder,
    input_rate: u32,
    input_samples: u64,
}

/// Everything after feature extraction, split out so the extractor's callback can borrow it.
struct Decoder {
    lstm: Lstm,
    state: LstmState,
    mean: Vec<f32>,
    inv_std: Vec<f32>,
    normalised: Vec<f32>,
    logits: Vec<f32>,
    /// Probabilities of the last `NOISE_FILTER_LOOKAHEAD + 1` steps, by step modulo its length.
    probabilities: Vec<[f32; NUM_VISEMES]>,
    shift: u64,
    filter: VisemeFilter,
    /// Feature frames seen so far.
    frames_in: u64,
    /// Output frames emitted so far.
    frames_out: u64,
    /// Frames at or past this index are not emitted (set while finishing a stream).
    frame_limit: u64,
}

impl LipSync {
    /// An engine running `model` as `config` says, or why it cannot.
    pub fn new(model: &Model, config: EngineConfig) -> Result<Self, EngineError> {
        if !SUPPORTED_FPS.contains(&config.fps) {
            return Err(EngineError::Fps(config.fps));
        }
        if model.outputs() != ModelOutputs::Visemes {
            return Err(EngineError::PhoneModel);
        }
        let features = &model.metadata().features;
        // The block the file path uses too, so a microphone gives the samples a file would.
        let resampler = BlockResampler::new(config.input_rate, features.sample_rate)?;
        let steps_per_second = features.sample_rate / features.hop as u32;
        Ok(LipSync {
            resampler,
            extractor: FeatureExtractor::new(features)?,
            decoder: Decoder::new(model, VisemeFilter::new(config.fps, steps_per_second)),
            input_rate: config.input_rate,
            input_samples: 0,
        })
    }

    /// Algorithmic latency in milliseconds: from a sample's arrival to the viseme of the step it
    /// falls in (feature lookahead + temporal shift + noise filter, plus any resampler delay).
    pub fn latency_ms(&self, model: &Model) -> f64 {
        model.latency_ms() + self.resampler.delay_ms()
    }

    /// Output frame rate.
    pub fn fps(&self) -> Fps {
        self.decoder.filter.fps()
    }

    /// Pushes samples at the configured input rate; calls `on_event` for each finished frame.
    pub fn push(&mut self, samples: &[f32], mut on_event: impl FnMut(&VisemeEvent<'_>)) {
        self.input_samples += samples.len() as u64;
        self.feed(samples, &mut on_event);
    }

    /// Runs samples through the pipeline without counting them as stream input.
    fn feed(&mut self, samples: &[f32], on_event: &mut impl FnMut(&VisemeEvent<'_>)) {
        let Self {
            resampler,
            extractor,
            decoder,
            ..
        } = self;
        let mut feed = |chunk: &[f32]| {
            extractor.push(chunk, |_, x| decoder.on_feature(x, on_event));
        };
        resampler.push(samples, &mut feed);
    }

    /// Ends the stream: emits the remaining frames of the audio pushed so far (every frame
    /// that starts before its end, i.e. ⌊duration · fps⌋ frames in all) and resets the engine.
    pub fn finish(&mut self, mut on_event: impl FnMut(&VisemeEvent<'_>)) {
        self.decoder.frame_limit = self.fps().frames_in(self.input_samples, self.input_rate);
        let silence = [0.0f32; 160];
        while self.decoder.frames_out < self.decoder.frame_limit {
            self.feed(&silence, &mut on_event);
        }
        self.reset();
    }

    /// Forgets the stream so far; the next push starts a new stream at time 0.
    pub fn reset(&mut self) {
        self.resampler.reset();
        self.extractor.reset();
        self.decoder.reset();
        self.input_samples = 0;
    }
}

impl Decoder {
    fn new(model: &Model, filter: VisemeFilter) -> Self {
        let lstm = Lstm::new(model.weights());
        let dim = lstm.input_size();
        Decoder {
            state: lstm.new_state(),
            lstm,
            mean: model.norm_mean().to_vec(),
            inv_std: model.norm_std().iter().map(|s| 1.0 / s).collect(),
            normalised: vec![0.0; dim],
            logits: vec![0.0; NUM_VISEMES],
            probabilities: vec![[0.0; NUM_VISEMES]; NOISE_FILTER_LOOKAHEAD + 1],
            shift: model.shift() as u64,
            filter,
            frames_in: 0,
            frames_out: 0,
            frame_limit: u64::MAX,
        }
    }

    fn on_feature(&mut self, x: &[f32], on_event: &mut impl FnMut(&VisemeEvent<'_>)) {
        for (((n, &x), &m), &s) in self
            .normalised
            .iter_mut()
            .zip(x)
            .zip(&self.mean)
            .zip(&self.inv_std)
        {
            *n = (x - m) * s;
        }
        self.lstm
            .step(&mut self.state, &self.normalised, &mut self.logits);
        let t = self.frames_in;
        self.frames_in += 1;
        // The output after frame t is the viseme of step t − d.
        let Some(step) = t.checked_sub(self.shift) else {
            return;
        };
        let slot = (step % self.probabilities.len() as u64) as usize;
        softmax(&self.logits, &mut self.probabilities[slot]);
        let prediction = decide(&self.probabilities[slot]);
        let Some(out) = self.filter.push(step, prediction) else {
            return;
        };
        if out.frame >= self.frame_limit {
            return;
        }
        self.frames_out += 1;
        let slot = (out.step % self.probabilities.len() as u64) as usize;
        on_event(&VisemeEvent {
            frame: out.frame,
            time: self.filter.fps().frame_start(out.frame),
            viseme: out.viseme,
            probabilities: &self.probabilities[slot],
        });
    }

    fn reset(&mut self) {
        self.state.reset();
        self.filter.reset();
        self.frames_in = 0;
        self.frames_out = 0;
        self.frame_limit = u64::MAX;
    }
}

/// Lip-syncs a whole buffer: the events a stream gives for these samples followed by
/// [`LipSync::finish`].
pub fn sync_samples(
    model: &Model,
    config: EngineConfig,
    samples: &[f32],
) -> Result<Vec<OwnedVisemeEvent>, EngineError> {
    let mut engine = LipSync::new(model, config)?;
    let mut events = Vec::new();
    engine.push(samples, |e| events.push(e.to_owned()));
    engine.finish(|e| events.push(e.to_owned()));
    Ok(events)
}
