//! Audio through the engine into a cue track, as `mouthpiece sync` does it.
//!
//! The audio streams from the decoder into the engine block by block, so memory does not grow
//! with the clip's length (only the cue list does, a few bytes per cue). An offline model reads
//! the whole clip at once: its samples are kept (4 bytes per sample, 3.8 MB a minute).

use std::path::Path;

use mouthpiece_core::{
    sync_samples, EngineConfig, EngineError, Fps, LipSync, Model, Viseme, VisemeEvent, VisemeSet,
};
use mouthpiece_io::audio::{stream_audio, stream_samples, AudioError, AudioInfo, TARGET_RATE};
use mouthpiece_io::cues::CueTrack;

/// How a clip is lip-synced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SyncOptions {
    /// Output frame rate: one of [`mouthpiece_core::fps::SUPPORTED_FPS`] (`Fps::from(24)`,
    /// `Fps::ntsc(30)` for 29.97).
    pub fps: Fps,
    /// The mouth chart the cues are named in.
    pub set: VisemeSet,
    /// Lip-sync the decodable part of a truncated or damaged file instead of refusing it.
    pub allow_incomplete: bool,
    /// Keep the decoded 16 kHz samples and each output frame's viseme in [`Synced`], for
    /// transcript mode (`sync --dialog` aligns the script to them afterwards); off, memory does
    /// not grow with the clip.
    pub keep_audio: bool,
}

impl Default for SyncOptions {
    fn default() -> Self {
        SyncOptions {
            fps: Fps::from(24),
            set: VisemeSet::Ch12,
            allow_incomplete: false,
            keep_audio: false,
        }
    }
}

/// Why a clip could not be lip-synced. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum SyncError {
    /// The audio could not be decoded or is unusable.
    #[error(transparent)]
    Audio(#[from] AudioError),
    /// The engine cannot run with these options (an unsupported frame rate).
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// The file is truncated or damaged and [`SyncOptions::allow_incomplete`] is off.
    #[error("{reasons}; its cues would end early or have gaps")]
    Incomplete {
        /// What the decoder found, without what it did about it.
        reasons: String,
    },
}

/// A lip-synced clip.
#[derive(Clone, Debug, PartialEq)]
pub struct Synced {
    /// What decoding found: duration, warnings (each a sentence naming the file), silence.
    pub audio: AudioInfo,
    /// The cues, covering the whole clip.
    pub track: CueTrack,
    /// With [`SyncOptions::keep_audio`]: the decoded samples (16 kHz mono); otherwise empty.
    pub samples: Vec<f32>,
    /// With [`SyncOptions::keep_audio`]: the viseme of every output frame; otherwise empty.
    pub frames: Vec<Viseme>,
}

/// Lip-syncs the audio file at `path` (any format and rate `mouthpiece sync` reads). The track's
/// sound file is the file's name, as `mouthpiece sync` writes it.
pub fn sync_file(model: &Model, path: &Path, options: &SyncOptions) -> Result<Synced, SyncError> {
    let sound_file = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    sync_stream(model, options, sound_file, |on_block| {
        stream_audio(path, on_block)
    })
}

/// Lip-syncs audio already in memory: `interleaved` frames of `channels` samples at `rate`,
/// checked, downmixed and resampled as a file's samples are. `name` is used in messages and as
/// the track's sound file.
pub fn sync_buffer(
    model: &Model,
    options: &SyncOptions,
    interleaved: &[f32],
    rate: u32,
    channels: usize,
    name: &str,
) -> Result<Synced, SyncError> {
    sync_stream(model, options, name.to_string(), |on_block| {
        stream_samples(interleaved, rate, channels, name, on_block)
    })
}

/// Lip-syncs what `decode` delivers: it hands 16 kHz mono blocks to the callback it is given
/// and returns what it found ([`stream_audio`] or [`mouthpiece_io::audio::stream_reader`] do).
/// A live model lip-syncs the blocks as they come; an offline model needs the whole clip, so
/// its samples are gathered first.
pub fn sync_stream(
    model: &Model,
    options: &SyncOptions,
    sound_file: String,
    decode: impl FnOnce(&mut dyn FnMut(&[f32])) -> Result<AudioInfo, AudioError>,
) -> Result<Synced, SyncError> {
    let config = EngineConfig {
        fps: options.fps,
        input_rate: TARGET_RATE,
    };
    let mut lipsync = match model.is_offline() {
        true => None,
        false => Some(LipSync::new(model, config)?),
    };
    let mut cues = CueStarts::new(options.set);
    let (mut samples, mut frames) = (Vec::new(), Vec::new());
    let keep = options.keep_audio || lipsync.is_none();
    let mut on_event = |event: &VisemeEvent<'_>| {
        cues.push(event);
        if options.keep_audio {
            frames.push(event.viseme);
        }
    };
    let audio = decode(&mut |block| {
        if keep {
            samples.extend_from_slice(block);
        }
        if let Some(lipsync) = &mut lipsync {
            lipsync.push(block, &mut on_event)
        }
    })?;
    if audio.incomplete && !options.allow_incomplete {
        return Err(SyncError::Incomplete {
            reasons: incomplete_reasons(&audio),
        });
    }
    match &mut lipsync {
        Some(lipsync) => lipsync.finish(&mut on_event),
        None => {
            for event in sync_samples(model, config, &samples)? {
                on_event(&event.as_event());
            }
        }
    }
    if !options.keep_audio {
        samples = Vec::new();
    }
    // The silence warning promises a mouth at rest; a model may make shapes of a noise floor.
    let starts = if audio.silent {
        vec![(0.0, options.set.shape(Viseme::REST))]
    } else {
        cues.into_starts()
    };
    let track = CueTrack::from_starts(sound_file, audio.duration_s, starts);
    Ok(Synced {
        audio,
        track,
        samples,
        frames,
    })
}

/// The decoder's warnings about a damaged stream without what it does about them ("using what
/// is there"), which is only true when the partial audio is used.
fn incomplete_reasons(audio: &AudioInfo) -> String {
    let without_action = |w: &str| {
        w.rsplit_once("; using ")
            .map_or(w, |(what, _)| what)
            .to_string()
    };
    let reasons: Vec<String> = audio.warnings.iter().map(|w| without_action(w)).collect();
    reasons.join("; ")
}

/// Cue starts from frame events, gathered as the events come: a cue wherever the shape, in the
/// output chart, changes. The first cue is at 0 (a clip shorter than one frame is one rest cue).
#[derive(Clone, Debug)]
pub struct CueStarts {
    set: VisemeSet,
    starts: Vec<(f64, &'static str)>,
}

impl CueStarts {
    /// No cues yet, in chart `set`.
    pub fn new(set: VisemeSet) -> CueStarts {
        CueStarts {
            set,
            starts: Vec::new(),
        }
    }

    /// Takes one output frame.
    pub fn push(&mut self, event: &VisemeEvent<'_>) {
        let shape = self.set.shape(event.viseme);
        if self.starts.last().is_none_or(|&(_, prev)| prev != shape) {
            self.starts.push((event.time, shape));
        }
    }

    /// The cue starts (time, shape), at least one.
    pub fn into_starts(mut self) -> Vec<(f64, &'static str)> {
        if self.starts.is_empty() {
            self.starts.push((0.0, self.set.shape(Viseme::REST)));
        }
        self.starts
    }
}

/// The first sample that is not audio (NaN, infinite, or beyond ±1000, as decoded files are
/// checked), with its index: a host pushing buffers of its own checks them with this.
pub fn first_bad_sample(samples: &[f32]) -> Option<(usize, f32)> {
    samples
        .iter()
        .position(|x| !x.is_finite() || x.abs() > mouthpiece_io::audio::MAX_SAMPLE)
        .map(|i| (i, samples[i]))
}
