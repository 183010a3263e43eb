//! Lip sync by phone recognition, the default for files: the phone models hear the phones of
//! the whole clip (the free phone loop's best path, any phone after any other:
//! [`mouthpiece_align::recognise`]), and the rule animator that makes the reference tracks
//! from forced-aligned phones animates them. It needs the whole clip, so `live` streams the
//! live lip-sync model instead. On the dev speakers it shows the reference's mouth on more
//! frames than the bidirectional lip-sync model (README, "Files: phone recognition").

use mouthpiece_align::{AlignConfig, Alignment};
use mouthpiece_core::animator::{animate_frames, AnimatorStyle};
use mouthpiece_core::{Fps, Model, Viseme};
use mouthpiece_io::audio::TARGET_RATE;

use crate::pipeline::{Decoded, SyncError, SyncOptions};
use crate::transcript::{with_posteriors, Transcribed};

/// Recognition's closed-lips bias unless told otherwise: B, M and P e-fold as likely as the
/// phone models say, as the lip-sync recipes' bias of 1 raises M. On the dev speakers
/// (train-split models, README) it shows closed lips on 74.0% of the M frames instead of 61.5%
/// for 0.36 points of mouth class; on the LibriVox fixture, a voice none of the models heard,
/// on 49% instead of 28% (39 frames), and mouth class rose 0.5 points.
pub const RECOGNITION_CLOSED_LIPS_BIAS: f32 = 1.0;

/// Phone recognition: the phone models that hear the phones (the mean of their
/// probabilities), and how much closures are favoured.
#[derive(Debug)]
pub struct Recogniser {
    /// One phone model or several ([`crate::load_phone_models`]).
    pub phone_models: Vec<Model>,
    /// Added to the log-probabilities of B, M and P before the search
    /// ([`AlignConfig::closed_lips_bias`]); [`RECOGNITION_CLOSED_LIPS_BIAS`] by default.
    pub closed_lips_bias: f32,
}

impl Recogniser {
    /// Recognition with these phone models and the default closed-lips bias.
    pub fn new(phone_models: Vec<Model>) -> Recogniser {
        Recogniser {
            phone_models,
            closed_lips_bias: RECOGNITION_CLOSED_LIPS_BIAS,
        }
    }

    /// The aligner's settings for the search: the defaults and this bias.
    pub(crate) fn config(&self) -> AlignConfig {
        AlignConfig {
            closed_lips_bias: self.closed_lips_bias,
            ..AlignConfig::default()
        }
    }

    /// The phones heard in 16 kHz samples (named `audio` in errors).
    fn recognise(&self, clip: (&[f32], &str)) -> Result<Alignment, SyncError> {
        let config = self.config();
        with_posteriors(&self.phone_models, clip, |posteriors| {
            mouthpiece_align::recognise(posteriors, &config)
        })
    }
}

/// Lip-syncs `decoded` from the phones the recogniser hears in it: every frame rate, NTSC ones
/// too. The alignment has the phones and no words.
pub fn sync_recognised(
    recogniser: &Recogniser,
    decoded: &Decoded,
    options: &SyncOptions,
) -> Result<Transcribed, SyncError> {
    let alignment = recogniser.recognise(decoded.clip())?;
    let frames = recognised_frames(&alignment, decoded.frame_count(options.fps), options.fps);
    Ok(Transcribed {
        track: decoded.track(options, &frames),
        frames,
        alignment,
    })
}

/// [`sync_recognised`]'s frames of 16 kHz `samples` (named `audio` in errors) at `fps`: one
/// for every frame that starts within them.
pub fn recognise_frames(
    recogniser: &Recogniser,
    samples: &[f32],
    audio: &str,
    fps: Fps,
) -> Result<Vec<Viseme>, SyncError> {
    let heard = recogniser.recognise((samples, audio))?;
    let frame_count = fps.frames_in(samples.len() as u64, TARGET_RATE) as usize;
    Ok(recognised_frames(&heard, frame_count, fps))
}

/// The rule animator's visemes of the recognised phones, `frame_count` frames at `fps`.
pub(crate) fn recognised_frames(heard: &Alignment, frame_count: usize, fps: Fps) -> Vec<Viseme> {
    let intervals = heard.phone_intervals();
    // The recogniser's labels are all phone classes, so the animator knows every one.
    animate_frames(
        &intervals,
        frame_count,
        fps.as_f64(),
        AnimatorStyle::Default,
    )
    .unwrap_or_else(|_| vec![Viseme::REST; frame_count])
}
