//! Lip sync by phone recognition, the default for files: the phone models hear the phones of
//! the whole clip (the free phone loop's best path, any phone after any other:
//! [`mouthpiece_align::recognise`]), and the rule animator that makes the reference tracks
//! from forced-aligned phones animates them. It needs the whole clip, so `live` streams the
//! live lip-sync model instead. On the dev speakers it shows the reference's mouth on more
//! frames than the bidirectional lip-sync model (README, "The offline model").

use mouthpiece_align::Alignment;
use mouthpiece_core::animator::{animate_frames, AnimatorStyle};
use mouthpiece_core::{Fps, Model, Viseme};

use crate::pipeline::{Decoded, SyncError, SyncOptions};
use crate::transcript::{recognise_samples, Transcribed};
use mouthpiece_io::audio::TARGET_RATE;

/// Lip-syncs `decoded` from the phones `phone_models` hear in it (the mean of their
/// probabilities): every frame rate, NTSC ones too. The alignment has the phones and no
/// words.
pub fn sync_recognised(
    phone_models: &[Model],
    decoded: &Decoded,
    options: &SyncOptions,
) -> Result<Transcribed, SyncError> {
    let alignment = recognise_samples(phone_models, decoded.clip())?;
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
    phone_models: &[Model],
    samples: &[f32],
    audio: &str,
    fps: Fps,
) -> Result<Vec<Viseme>, SyncError> {
    let heard = recognise_samples(phone_models, (samples, audio))?;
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
