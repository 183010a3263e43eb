//! The streaming feature extractor and its whole-buffer wrapper.

use super::conditioner::InputConditioner;
use super::config::{FeatureConfig, FeatureConfigError};
use super::delta::DeltaWindow;
use super::mfcc::{MfccFrontEnd, VocalTractWarp};

/// Streaming features: push samples in chunks of any size, get feature frames as soon as they are
/// complete. Frame t comes out during the push that delivers sample
/// hop·(t + N) + (window + hop)/2 − 1 (599 + 160t by default). Allocates only in
/// [`new`](Self::new).
#[derive(Clone, Debug)]
pub struct FeatureExtractor {
    config: FeatureConfig,
    conditioner: InputConditioner,
    front: MfccFrontEnd,
    /// The sample before the current window, then the window so far (conditioned).
    buf: Vec<f32>,
    fill: usize,
    base: Vec<f64>,
    deltas: DeltaWindow,
    frame: Vec<f32>,
}

impl FeatureExtractor {
    /// Validates `config` and allocates every buffer.
    pub fn new(config: &FeatureConfig) -> Result<Self, FeatureConfigError> {
        Self::with_warp(config, VocalTractWarp::NONE)
    }

    /// An extractor whose filterbank is moved by `warp`: for training-time augmentation only
    /// (models are always run with [`new`](Self::new)).
    pub fn with_warp(
        config: &FeatureConfig,
        warp: VocalTractWarp,
    ) -> Result<Self, FeatureConfigError> {
        config.validate()?;
        let mut extractor = Self {
            config: config.clone(),
            conditioner: InputConditioner::new(&config.conditioner, config.sample_rate)?,
            front: MfccFrontEnd::new(config, &warp)?,
            buf: vec![0.0; config.window + 1],
            fill: 0,
            base: vec![0.0; config.base_dim()],
            deltas: DeltaWindow::new(
                config.delta_width,
                config.base_dim(),
                config.past_only_deltas,
            ),
            frame: vec![0.0; config.dim()],
        };
        extractor.reset();
        Ok(extractor)
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &FeatureConfig {
        &self.config
    }

    /// Values per feature frame.
    pub fn dim(&self) -> usize {
        self.frame.len()
    }

    /// Back to the start of a stream: the next sample pushed is sample 0.
    pub fn reset(&mut self) {
        self.conditioner.reset();
        self.deltas.reset();
        // History zeros, plus one for the pre-emphasis memory x[−1] = 0.
        self.fill = self.config.history() + 1;
        self.buf[..self.fill].fill(0.0);
    }

    /// Feeds `samples` (mono at `sample_rate`, in [−1, 1]); calls `sink(t, frame)` for each
    /// feature frame they complete, in order of t. The result does not depend on how a stream is
    /// split into pushes.
    pub fn push(&mut self, samples: &[f32], mut sink: impl FnMut(u64, &[f32])) {
        let mut rest = samples;
        while !rest.is_empty() {
            let take = rest.len().min(self.buf.len() - self.fill);
            let dst = &mut self.buf[self.fill..self.fill + take];
            dst.copy_from_slice(&rest[..take]);
            self.conditioner.process(dst);
            self.fill += take;
            rest = &rest[take..];
            if self.fill == self.buf.len() {
                self.complete_window(&mut sink);
            }
        }
    }

    fn complete_window(&mut self, sink: &mut impl FnMut(u64, &[f32])) {
        self.front.compute(&self.buf, &mut self.base);
        let hop = self.config.hop;
        self.buf.copy_within(hop.., 0);
        self.fill -= hop;
        if let Some(t) = self.deltas.push(&self.base, &mut self.frame) {
            sink(t, &self.frame);
        }
    }
}

/// Feature frames in row-major order: `data[t * dim..(t + 1) * dim]` is frame t.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureMatrix {
    /// Number of frames.
    pub frames: usize,
    /// Values per frame.
    pub dim: usize,
    /// `frames × dim` values.
    pub data: Vec<f32>,
}

impl FeatureMatrix {
    /// Frame t.
    pub fn row(&self, t: usize) -> &[f32] {
        &self.data[t * self.dim..(t + 1) * self.dim]
    }

    /// All frames in order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f32]> + Clone + '_ {
        self.data.chunks_exact(self.dim.max(1)).take(self.frames)
    }
}

/// Whole-buffer features: one frame per started hop, ceil(len / hop) frames, exactly those the
/// streaming path gives for `samples` followed by as many zeros as the last frames need.
pub fn extract_features(
    config: &FeatureConfig,
    samples: &[f32],
) -> Result<FeatureMatrix, FeatureConfigError> {
    extract_warped_features(config, samples, VocalTractWarp::NONE)
}

/// [`extract_features`] through a warped filterbank (training-time augmentation).
pub fn extract_warped_features(
    config: &FeatureConfig,
    samples: &[f32],
    warp: VocalTractWarp,
) -> Result<FeatureMatrix, FeatureConfigError> {
    let mut extractor = FeatureExtractor::with_warp(config, warp)?;
    let frames = samples.len().div_ceil(config.hop);
    let dim = extractor.dim();
    let mut data = Vec::with_capacity(frames * dim);
    let zeros = vec![0.0; config.hop];
    let mut chunk = samples;
    loop {
        extractor.push(chunk, |t, frame| {
            if (t as usize) < frames {
                data.extend_from_slice(frame);
            }
        });
        if data.len() == frames * dim {
            return Ok(FeatureMatrix { frames, dim, data });
        }
        chunk = &zeros;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::synth::speech_like;
    use proptest::prelude::*;

    fn no_conditioner() -> FeatureConfig {
        let mut c = FeatureConfig::default();
        c.conditioner.enabled = false;
        c
    }

    fn stream(config: &FeatureConfig, samples: &[f32], cuts: &[usize]) -> Vec<(u64, Vec<f32>)> {
        let mut fx = FeatureExtractor::new(config).unwrap();
        let mut out = Vec::new();
        let mut start = 0;
        for &end in cuts.iter().chain([&samples.len()]) {
            fx.push(&samples[start..end], |t, f| out.push((t, f.to_vec())));
            start = end;
        }
        out
    }

    #[test]
    fn frame_count_and_emission_time() {
        let c = FeatureConfig::default();
        for len in [0, 1, 159, 160, 161, 600, 1234] {
            let m = extract_features(&c, &vec![0.01; len]).unwrap();
            assert_eq!(m.frames, len.div_ceil(160));
            assert_eq!(m.data.len(), m.frames * 28);
        }
        let x = speech_like(16_000, 0.1, 1);
        assert!(stream(&c, &x[..599], &[]).is_empty());
        let first = stream(&c, &x[..600], &[]);
        assert_eq!(first.len(), 1);
        assert_eq!(first[0].0, 0);
    }

    #[test]
    fn silence_gives_log_floor_and_zero_deltas() {
        let m = extract_features(&FeatureConfig::default(), &[0.0; 1600]).unwrap();
        let floor = 1e-10f64.ln();
        for row in m.rows() {
            assert!((f64::from(row[0]) - floor * 26f64.sqrt()).abs() < 1e-4);
            assert!(row[1..13].iter().all(|v| v.abs() < 1e-4));
            assert!((f64::from(row[13]) - floor).abs() < 1e-5);
            assert!(row[14..].iter().all(|&v| v == 0.0));
        }
    }

    #[test]
    fn window_is_centred_on_the_step() {
        // Window t spans [160t − 120, 160t + 280): a click at the centre of step 5 (sample 880)
        // lies in windows 4..=6, one at the first sample of window 5 (680) in 3..=5.
        for (click, want) in [
            (880, vec![4, 5, 6]),
            (680, vec![3, 4, 5]),
            (679, vec![3, 4]),
        ] {
            let mut x = vec![0.0; 3200];
            x[click] = 0.5;
            let m = extract_features(&no_conditioner(), &x).unwrap();
            let hit: Vec<usize> = (0..m.frames).filter(|&t| m.row(t)[13] > -20.0).collect();
            assert_eq!(hit, want, "click at {click}");
        }
    }

    #[test]
    fn reset_restarts_the_stream() {
        let c = FeatureConfig::default();
        let x = speech_like(16_000, 0.3, 4);
        let mut fx = FeatureExtractor::new(&c).unwrap();
        fx.push(&x, |_, _| {});
        fx.reset();
        let mut again = Vec::new();
        fx.push(&x, |t, f| again.push((t, f.to_vec())));
        assert_eq!(again, stream(&c, &x, &[]));
    }

    #[test]
    fn whole_buffer_matches_stream_prefix() {
        let c = FeatureConfig::default();
        let x = speech_like(16_000, 0.5, 8);
        let m = extract_features(&c, &x).unwrap();
        let s = stream(&c, &x, &[]);
        // 8000 samples: frames 0..=46 are complete without padding, 50 with it.
        assert_eq!((s.len(), m.frames), (47, 50));
        for (t, f) in &s {
            assert_eq!(m.row(*t as usize), &f[..]);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn chunking_gives_bit_identical_frames(
            cuts in prop::collection::vec(0usize..8000, 0..20),
            seed in 0u64..4,
        ) {
            let c = FeatureConfig::default();
            let x = speech_like(16_000, 0.5, seed);
            let mut cuts = cuts;
            cuts.sort_unstable();
            let whole = stream(&c, &x, &[]);
            prop_assert_eq!(whole.len(), 47);
            prop_assert!(whole.iter().enumerate().all(|(i, (t, _))| *t == i as u64));
            prop_assert_eq!(stream(&c, &x, &cuts), whole);
        }
    }
}
