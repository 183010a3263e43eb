//! The output filter: the paper's 100 Hz noise filter, subsampling to the output frame rate, and
//! "no viseme for a single frame" (section Filtering).
//!
//! All three are streaming and causal apart from the noise filter's three-step lookahead, which
//! [`NOISE_FILTER_LOOKAHEAD`] reports so the engine can state its latency.

use crate::fps::Fps;
use crate::viseme::Viseme;

/// Steps of lookahead of the noise filter: a change must hold for the next three predictions.
pub const NOISE_FILTER_LOOKAHEAD: usize = 3;

/// The 100 Hz noise filter. A prediction that differs from the previous filtered viseme is kept
/// only if the next three predictions equal it; otherwise the previous viseme is repeated.
#[derive(Debug, Clone)]
pub struct NoiseFilter {
    /// The last `NOISE_FILTER_LOOKAHEAD + 1` raw predictions, oldest first.
    window: [Viseme; NOISE_FILTER_LOOKAHEAD + 1],
    filled: usize,
    last: Viseme,
}

impl Default for NoiseFilter {
    fn default() -> Self {
        NoiseFilter {
            window: [Viseme::REST; NOISE_FILTER_LOOKAHEAD + 1],
            filled: 0,
            last: Viseme::REST,
        }
    }
}

impl NoiseFilter {
    /// Takes the raw prediction of step s; returns the filtered viseme of step s − 3 once known.
    pub fn push(&mut self, prediction: Viseme) -> Option<Viseme> {
        if self.filled <= NOISE_FILTER_LOOKAHEAD {
            self.window[self.filled] = prediction;
            self.filled += 1;
        } else {
            self.window.rotate_left(1);
            self.window[NOISE_FILTER_LOOKAHEAD] = prediction;
        }
        if self.filled <= NOISE_FILTER_LOOKAHEAD {
            return None;
        }
        let candidate = self.window[0];
        if candidate != self.last && self.window[1..].iter().all(|&v| v == candidate) {
            self.last = candidate;
        }
        Some(self.last)
    }

    /// Forgets the predictions so far.
    pub fn reset(&mut self) {
        *self = NoiseFilter::default();
    }
}

/// Picks, for each output frame, the 100 Hz step that contains the frame's centre.
#[derive(Debug, Clone)]
pub struct FrameRateConverter {
    fps: Fps,
    steps_per_second: u32,
    next_frame: u64,
}

impl FrameRateConverter {
    /// `fps` must not exceed `steps_per_second` (each step yields at most one frame).
    pub fn new(fps: Fps, steps_per_second: u32) -> Self {
        assert!(
            fps.num() > 0
                && u64::from(fps.num()) <= u64::from(steps_per_second) * u64::from(fps.den()),
            "fps out of range"
        );
        FrameRateConverter {
            fps,
            steps_per_second,
            next_frame: 0,
        }
    }

    /// The step whose interval contains the centre of frame `k`: ⌊rate·(k + ½)/fps⌋, exact
    /// for NTSC rates too (fps = num/den).
    pub fn step_of_frame(&self, k: u64) -> u64 {
        (2 * k + 1) * u64::from(self.steps_per_second) * u64::from(self.fps.den())
            / (2 * u64::from(self.fps.num()))
    }

    /// Takes step `step` (called for consecutive steps); returns the frame index it completes.
    pub fn push(&mut self, step: u64) -> Option<u64> {
        if self.step_of_frame(self.next_frame) != step {
            return None;
        }
        self.next_frame += 1;
        Some(self.next_frame - 1)
    }

    /// Output frame rate.
    pub fn fps(&self) -> Fps {
        self.fps
    }

    /// Starts again at frame 0.
    pub fn reset(&mut self) {
        self.next_frame = 0;
    }
}

/// Animators never show a viseme for a single frame: after a change the new viseme is held for
/// at least one more frame. Causal, so it adds no latency.
#[derive(Debug, Clone)]
pub struct MinimumDuration {
    current: Viseme,
    shown: u32,
}

impl Default for MinimumDuration {
    fn default() -> Self {
        // The clip starts at rest, and may leave it on the first frame.
        MinimumDuration {
            current: Viseme::REST,
            shown: 2,
        }
    }
}

impl MinimumDuration {
    /// Takes the next frame's candidate viseme; returns the viseme shown on it.
    pub fn push(&mut self, candidate: Viseme) -> Viseme {
        if candidate != self.current && self.shown >= 2 {
            self.current = candidate;
            self.shown = 1;
        } else {
            self.shown = self.shown.saturating_add(1);
        }
        self.current
    }

    /// Starts again at rest.
    pub fn reset(&mut self) {
        *self = MinimumDuration::default();
    }
}

/// The whole output filter: raw 100 Hz predictions in, output-rate frames out.
#[derive(Debug, Clone)]
pub struct VisemeFilter {
    noise: NoiseFilter,
    rate: FrameRateConverter,
    hold: MinimumDuration,
}

/// One output frame decided by the filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FilteredFrame {
    /// Output frame index at the output rate.
    pub frame: u64,
    /// The 100 Hz step sampled for this frame.
    pub step: u64,
    /// The viseme shown on the frame.
    pub viseme: Viseme,
}

impl VisemeFilter {
    /// A filter from `steps_per_second` predictions to `fps` frames.
    pub fn new(fps: Fps, steps_per_second: u32) -> Self {
        VisemeFilter {
            noise: NoiseFilter::default(),
            rate: FrameRateConverter::new(fps, steps_per_second),
            hold: MinimumDuration::default(),
        }
    }

    /// Takes the raw prediction of step `step` (steps must be consecutive from 0).
    pub fn push(&mut self, step: u64, prediction: Viseme) -> Option<FilteredFrame> {
        let filtered = self.noise.push(prediction)?;
        let filtered_step = step - NOISE_FILTER_LOOKAHEAD as u64;
        let frame = self.rate.push(filtered_step)?;
        Some(FilteredFrame {
            frame,
            step: filtered_step,
            viseme: self.hold.push(filtered),
        })
    }

    /// Output frame rate.
    pub fn fps(&self) -> Fps {
        self.rate.fps()
    }

    /// The step whose interval contains the centre of output frame `k`.
    pub fn step_of_frame(&self, k: u64) -> u64 {
        self.rate.step_of_frame(k)
    }

    /// Forgets the stream so far.
    pub fn reset(&mut self) {
        self.noise.reset();
        self.rate.reset();
        self.hold.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Viseme::*;

    fn noise_filtered(raw: &[Viseme]) -> Vec<Viseme> {
        let mut f = NoiseFilter::default();
        raw.iter().filter_map(|&v| f.push(v)).collect()
    }

    #[test]
    fn change_that_holds_four_predictions_is_kept() {
        let out = noise_filtered(&[Ah, Ah, Ah, Ah, Ah, M, M, M, M]);
        // Outputs lag the input by three steps: steps 0..=5 are decided.
        assert_eq!(out, [Ah, Ah, Ah, Ah, Ah, M]);
    }

    #[test]
    fn short_blip_is_replaced_by_previous() {
        // A three-step M inside Ah does not hold for three more predictions.
        let out = noise_filtered(&[Ah, Ah, Ah, Ah, M, M, M, Ah, Ah, Ah, Ah]);
        assert_eq!(out, [Ah; 8]);
    }

    #[test]
    fn change_is_measured_against_filtered_not_raw_previous() {
        // D blips are rejected, so the following Ah (equal to the filtered previous) passes even
        // though it differs from the raw previous prediction.
        let out = noise_filtered(&[Ah, Ah, Ah, Ah, D, Ah, D, Ah, Ah, Ah, Ah]);
        assert_eq!(out, [Ah; 8]);
    }

    #[test]
    fn stream_starts_at_rest() {
        // A change away from rest needs the same confirmation as any other.
        assert_eq!(noise_filtered(&[M, Ah, Ah, Ah, Ah, Ah]), [Neutral, Ah, Ah]);
    }

    #[test]
    fn frame_rate_converter_samples_step_at_frame_centre() {
        let mut c = FrameRateConverter::new(Fps::from(24), 100);
        let steps: Vec<u64> = (0..30).filter(|&s| c.push(s).is_some()).collect();
        // Centres at 20.8, 62.5, 104.2, 145.8, 187.5, 229.2, 270.8 ms …
        assert_eq!(steps, [2, 6, 10, 14, 18, 22, 27]);
        let mut c60 = FrameRateConverter::new(Fps::from(60), 100);
        let n = (0..100).filter(|&s| c60.push(s).is_some()).count();
        assert_eq!(n, 60);
    }

    /// At 29.97 fps frame k's centre is at (k + ½) · 1001/30000 s: frame 1001's at 33.4167 s,
    /// in step 3341 (at 30 fps it would be step 3338).
    #[test]
    fn ntsc_frames_sample_the_step_at_their_exact_centre() {
        let c = FrameRateConverter::new(Fps::ntsc(30), 100);
        assert_eq!(c.step_of_frame(1001), 3341);
        assert_eq!(
            FrameRateConverter::new(Fps::from(30), 100).step_of_frame(1001),
            3338
        );
        let mut c = FrameRateConverter::new(Fps::ntsc(30), 100);
        // 1001 s of steps hold exactly 30 000 frames.
        let n = (0..100_100).filter(|&s| c.push(s).is_some()).count();
        assert_eq!(n, 30_000);
    }

    #[test]
    fn single_frame_visemes_are_held_one_more_frame() {
        let mut hold = MinimumDuration::default();
        let out: Vec<_> = [Ah, M, Ah, Ah, S, D, D, Neutral]
            .iter()
            .map(|&v| hold.push(v))
            .collect();
        assert_eq!(out, [Ah, Ah, Ah, Ah, S, S, D, D]);
    }

    #[test]
    fn output_never_has_single_frame_runs() {
        let mut filter = VisemeFilter::new(Fps::from(24), 100);
        // Runs of 1–8 steps of pseudo-random visemes: many pass the noise filter.
        let mut seed = 12345u64;
        let mut raw = Vec::new();
        while raw.len() < 4000 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let len = 1 + (seed >> 60) as usize % 8;
            raw.extend(std::iter::repeat_n(
                Viseme::ALL[(seed >> 33) as usize % 12],
                len,
            ));
        }
        let frames: Vec<_> = raw
            .iter()
            .enumerate()
            .filter_map(|(s, &v)| filter.push(s as u64, v))
            .map(|f| f.viseme)
            .collect();
        let runs = crate::animator::run_lengths(&frames);
        assert!(runs.len() > 50, "the filter should pass many changes");
        assert!(runs[..runs.len() - 1].iter().all(|&(_, len)| len >= 2));
    }
}
