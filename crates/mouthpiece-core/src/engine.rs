//! The streaming engine: samples in, timestamped viseme events out.
//!
//! [`LipSync`] chains the feature extractor, the normalisation, the LSTM with its temporal shift,
//! the per-step [decision](crate::decision) and the [`VisemeFilter`]. Push chunks of any size; each completed output frame is reported
//! once, in order, through a callback that borrows the engine's buffers (so pushing never
//! allocates). [`LipSync::finish`] ends the stream as if the microphone went silent, so the last
//! frames come out; the offline path ([`sync_samples`]) is exactly push-then-finish, which is why
//! streaming and offline results are identical however the input is chunked.
//!
//! An offline (bidirectional) model cannot stream: [`sync_samples`] runs it over the whole
//! recording through [`crate::posteriors`] and then the same decision and filter.

use std::sync::Arc;

use crate::decision::Decision;
use crate::features::{FeatureConfigError, FeatureExtractor};
use crate::filter::{VisemeFilter, NOISE_FILTER_LOOKAHEAD};
use crate::fps::{supported_fps_list, Fps, SUPPORTED_FPS};
use crate::model::lstm::softmax;
use crate::model::{Lstm, LstmState, Model, ModelOutputs};
use crate::posteriors::posteriors_with_tail;
use crate::resample::{resample, BlockResampler, ResampleError};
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
    /// The model is bidirectional: it needs the whole recording, so it cannot stream.
    #[error("this is an offline (bidirectional) model: it reads whole files and cannot stream; use a live model")]
    OfflineModel,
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

impl OwnedVisemeEvent {
    /// The event, borrowing its probabilities.
    pub fn as_event(&self) -> VisemeEvent<'_> {
        VisemeEvent {
            frame: self.frame,
            time: self.time,
            viseme: self.viseme,
            probabilities: &self.probabilities,
        }
    }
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
    lstm: Arc<Lstm>,
    state: LstmState,
    mean: Vec<f32>,
    inv_std: Vec<f32>,
    normalised: Vec<f32>,
    logits: Vec<f32>,
    shift: u64,
    /// Feature frames seen so far.
    frames_in: u64,
    animator: Animator,
}

/// Per-step probabilities to output frames: the decision and the filter, shared by the
/// streaming and the offline path.
struct Animator {
    /// Probabilities of the last `NOISE_FILTER_LOOKAHEAD + 1` steps, by step modulo its length.
    probabilities: Vec<[f32; NUM_VISEMES]>,
    decision: Decision,
    filter: VisemeFilter,
    /// Output frames emitted so far.
    frames_out: u64,
    /// Frames at or past this index are not emitted (set while finishing a stream).
    frame_limit: u64,
}

impl LipSync {
    /// An engine running `model` as `config` says, or why it cannot.
    pub fn new(model: &Model, config: EngineConfig) -> Result<Self, EngineError> {
        check_runnable(model, config)?;
        if model.is_offline() {
            return Err(EngineError::OfflineModel);
        }
        let features = &model.metadata().features;
        // The block the file path uses too, so a microphone gives the samples a file would.
        let resampler = BlockResampler::new(config.input_rate, features.sample_rate)?;
        let steps_per_second = features.sample_rate / features.hop as u32;
        Ok(LipSync {
            resampler,
            extractor: FeatureExtractor::new(features)?,
            decoder: Decoder::new(model, Animator::new(model, config.fps, steps_per_second)),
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
        self.decoder.animator.filter.fps()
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
        self.decoder.animator.frame_limit =
            self.fps().frames_in(self.input_samples, self.input_rate);
        let silence = [0.0f32; 160];
        while !self.decoder.animator.is_done() {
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

/// Why nothing animates at `config.fps`: it is not one of [`SUPPORTED_FPS`].
pub fn check_fps(config: EngineConfig) -> Result<(), EngineError> {
    match SUPPORTED_FPS.contains(&config.fps) {
        true => Ok(()),
        false => Err(EngineError::Fps(config.fps)),
    }
}

/// Why `model` cannot be run as `config` says by [`sync_samples`] (a live or offline model);
/// [`LipSync::new`] also refuses offline models.
pub fn check_runnable(model: &Model, config: EngineConfig) -> Result<(), EngineError> {
    check_fps(config)?;
    if model.outputs() != ModelOutputs::Visemes {
        return Err(EngineError::PhoneModel);
    }
    Ok(())
}

impl Decoder {
    fn new(model: &Model, animator: Animator) -> Self {
        let lstm = Arc::clone(model.lstm());
        let dim = lstm.input_size();
        Decoder {
            state: lstm.new_state(),
            lstm,
            mean: model.norm_mean().to_vec(),
            inv_std: model.norm_std().iter().map(|s| 1.0 / s).collect(),
            normalised: vec![0.0; dim],
            logits: vec![0.0; NUM_VISEMES],
            shift: model.shift() as u64,
            frames_in: 0,
            animator,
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
        if let Some(step) = t.checked_sub(self.shift) {
            let logits = &self.logits;
            self.animator
                .push(step, |probs| softmax(logits, probs), on_event);
        }
    }

    fn reset(&mut self) {
        self.state.reset();
        self.frames_in = 0;
        self.animator.reset();
    }
}

impl Animator {
    fn new(model: &Model, fps: Fps, steps_per_second: u32) -> Self {
        Animator {
            probabilities: vec![[0.0; NUM_VISEMES]; NOISE_FILTER_LOOKAHEAD + 1],
            decision: Decision::new(model.metadata().closed_lips_bias),
            filter: VisemeFilter::new(fps, steps_per_second),
            frames_out: 0,
            frame_limit: u64::MAX,
        }
    }

    /// Takes step `step`, whose probabilities `fill` writes, and reports the frame it completes.
    fn push(
        &mut self,
        step: u64,
        fill: impl FnOnce(&mut [f32; NUM_VISEMES]),
        on_event: &mut impl FnMut(&VisemeEvent<'_>),
    ) {
        let slot = (step % self.probabilities.len() as u64) as usize;
        fill(&mut self.probabilities[slot]);
        let prediction = self.decision.decide(&self.probabilities[slot]);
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

    /// Whether every frame up to the limit has been emitted.
    fn is_done(&self) -> bool {
        self.frames_out >= self.frame_limit
    }

    fn reset(&mut self) {
        self.filter.reset();
        self.frames_out = 0;
        self.frame_limit = u64::MAX;
    }
}

/// Lip-syncs a whole buffer. For a live model: the events a stream gives for these samples
/// followed by [`LipSync::finish`]. For an offline model: its probabilities over the whole
/// recording, then the same decision and filter, for the same ⌊duration · fps⌋ frames.
pub fn sync_samples(
    model: &Model,
    config: EngineConfig,
    samples: &[f32],
) -> Result<Vec<OwnedVisemeEvent>, EngineError> {
    let mut events = Vec::new();
    if model.is_offline() {
        sync_offline(model, config, samples, |e| events.push(e.to_owned()))?;
        return Ok(events);
    }
    let mut engine = LipSync::new(model, config)?;
    engine.push(samples, |e| events.push(e.to_owned()));
    engine.finish(|e| events.push(e.to_owned()));
    Ok(events)
}

/// The offline path of [`sync_samples`].
fn sync_offline(
    model: &Model,
    config: EngineConfig,
    samples: &[f32],
    mut on_event: impl FnMut(&VisemeEvent<'_>),
) -> Result<(), EngineError> {
    check_runnable(model, config)?;
    let features = &model.metadata().features;
    let samples = resample(samples, config.input_rate, features.sample_rate)?;
    let steps_per_second = features.sample_rate / features.hop as u32;
    let mut animator = Animator::new(model, config.fps, steps_per_second);
    animator.frame_limit = config
        .fps
        .frames_in(samples.len() as u64, features.sample_rate);
    // The filter decides a frame a few steps after the one it shows, and the last frame's
    // step may be the audio's last: those steps are silence, as at the end of a stream.
    let tail = NOISE_FILTER_LOOKAHEAD + 2;
    let probs = posteriors_with_tail(model, &samples, tail)?;
    for step in 0..probs.frames {
        let row = probs.row(step);
        animator.push(step as u64, |p| p.copy_from_slice(row), &mut on_event);
        if animator.is_done() {
            break;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn speechlike(n: usize) -> Vec<f32> {
        (0..n)
            .map(|i| {
                let t = i as f32 / 16_000.0;
                let envelope = (t * 3.0).sin().max(0.0);
                envelope
                    * ((t * 220.0 * std::f32::consts::TAU).sin()
                        + 0.5 * (t * 1250.0 * std::f32::consts::TAU).sin())
            })
            .collect()
    }

    /// The offline path's decision, filter and frame count are the engine's: for a live model
    /// the two give the same events.
    #[test]
    fn offline_path_equals_the_stream_for_a_live_model() {
        let model = Model::seeded(16, 6, 5);
        for (fps, n) in [(24, 37_123), (30, 16_000), (60, 801)] {
            let config = EngineConfig {
                fps: Fps::from(fps),
                ..EngineConfig::default()
            };
            let samples = speechlike(n);
            let streamed = sync_samples(&model, config, &samples).unwrap();
            let mut offline = Vec::new();
            sync_offline(&model, config, &samples, |e| offline.push(e.to_owned())).unwrap();
            assert_eq!(offline, streamed, "{fps} fps, {n} samples");
            assert_eq!(
                streamed.len() as u64,
                config.fps.frames_in(n as u64, 16_000)
            );
        }
    }

    /// Both paths decide with the model's closed-lips bias, and report the network's own
    /// probabilities.
    #[test]
    fn the_closed_lips_bias_shows_more_closures_on_both_paths() {
        let samples = speechlike(32_000);
        let closures = |model: &Model| {
            let events = sync_samples(model, EngineConfig::default(), &samples).unwrap();
            let n = events.iter().filter(|e| e.viseme == Viseme::M).count();
            (n, events)
        };
        for plain in [Model::seeded(16, 6, 5), Model::seeded_offline(16, 5)] {
            let mut biased = plain.clone();
            biased.metadata_mut().closed_lips_bias = 3.0;
            let (before, plain_events) = closures(&plain);
            let (after, biased_events) = closures(&biased);
            assert!(after > before, "{before} -> {after} M frames");
            for (a, b) in plain_events.iter().zip(&biased_events) {
                assert_eq!(a.probabilities, b.probabilities);
            }
        }
    }

    #[test]
    fn an_offline_model_syncs_whole_buffers_and_refuses_to_stream() {
        let model = Model::seeded_offline(16, 5);
        let err = LipSync::new(&model, EngineConfig::default()).err().unwrap();
        assert!(matches!(err, EngineError::OfflineModel), "{err}");
        let samples = speechlike(40_000);
        let events = sync_samples(&model, EngineConfig::default(), &samples).unwrap();
        assert_eq!(events.len(), 60);
        assert!(events.iter().enumerate().all(|(k, e)| e.frame == k as u64));
        // At 48 kHz the audio is resampled first: the same number of frames.
        let config = EngineConfig {
            input_rate: 48_000,
            ..EngineConfig::default()
        };
        let upsampled = resample(&samples, 16_000, 48_000).unwrap();
        assert_eq!(sync_samples(&model, config, &upsampled).unwrap().len(), 60);
    }
}
