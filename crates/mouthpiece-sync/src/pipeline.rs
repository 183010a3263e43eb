//! Audio through the engine into a cue track, as `mouthpiece sync` does it.
//!
//! With a live model the audio streams from the decoder into the engine block by block, so
//! memory does not grow with the clip's length (only the cue list does, a few bytes per cue).
//! An offline model, and transcript mode, read the whole clip at once: [`Decoded`] keeps its
//! samples (4 bytes per sample, 3.8 MB a minute).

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
}

impl Default for SyncOptions {
    fn default() -> Self {
        SyncOptions {
            fps: Fps::from(24),
            set: VisemeSet::Ch12,
            allow_incomplete: false,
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
    /// Transcript mode's script file could not be read.
    #[error("cannot read the script {}: {detail}", path.display())]
    ScriptRead {
        /// The script file.
        path: std::path::PathBuf,
        /// What reading it said.
        detail: std::io::Error,
    },
    /// Transcript mode's script is not UTF-8 text.
    #[error("{name}: the script is not UTF-8 text (byte {byte} is not); save it as UTF-8")]
    ScriptNotUtf8 {
        /// The script file, or what the caller calls the script.
        name: String,
        /// The offset of the first byte that is not UTF-8.
        byte: usize,
    },
    /// The phone model cannot run on this audio or gives no phone posteriors.
    #[error("{audio}: the phone model cannot be used: {detail}")]
    PhoneModel {
        /// The audio's name.
        audio: String,
        /// What is wrong.
        detail: String,
    },
    /// Transcript mode at a frame rate that is not a whole number of frames per second.
    #[error(
        "transcript mode animates whole frame rates only, not {0} fps: use {whole} fps",
        whole = .0.as_f64().round()
    )]
    TranscriptFps(Fps),
}

/// A lip-synced clip.
#[derive(Clone, Debug, PartialEq)]
pub struct Synced {
    /// What decoding found: duration, warnings (each a sentence naming the file), silence.
    pub audio: AudioInfo,
    /// The cues, covering the whole clip.
    pub track: CueTrack,
}

/// A clip decoded whole (16 kHz mono) and checked, for work that reads all of it at once: an
/// offline model, transcript mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Decoded {
    /// What decoding found.
    pub audio: AudioInfo,
    /// The samples, 4 bytes each (3.8 MB a minute).
    pub samples: Vec<f32>,
    /// The name the cue track gives as its sound file.
    pub sound_file: String,
}

impl Decoded {
    /// Output frames of `fps` that start within the clip: as many as [`sync_frames`] gives.
    pub fn frame_count(&self, fps: Fps) -> usize {
        fps.frames_in(self.samples.len() as u64, TARGET_RATE) as usize
    }

    /// The samples and the name errors give them.
    pub(crate) fn clip(&self) -> (&[f32], &str) {
        (&self.samples, &self.sound_file)
    }

    /// The cue track of `frames` (one viseme per output frame, from the first) in the options'
    /// chart ([`frame_cue_starts`]; silent audio is one rest cue).
    pub fn track(&self, options: &SyncOptions, frames: &[Viseme]) -> CueTrack {
        let starts = frame_cue_starts(frames, options.fps, |v| options.set.shape(v));
        clip_track(self.sound_file.clone(), &self.audio, options.set, starts)
    }
}

/// Cue starts from one viseme per output frame (frame k starts at `fps.frame_start(k)`): a cue
/// wherever the shape changes; no frames is one rest cue.
pub fn frame_cue_starts(
    frames: &[Viseme],
    fps: Fps,
    shape: impl Fn(Viseme) -> &'static str,
) -> Vec<(f64, &'static str)> {
    let mut starts: Vec<(f64, &'static str)> = Vec::new();
    for (k, &v) in frames.iter().enumerate() {
        let s = shape(v);
        if starts.last().is_none_or(|&(_, prev)| prev != s) {
            starts.push((fps.frame_start(k as u64), s));
        }
    }
    if starts.is_empty() {
        starts.push((0.0, shape(Viseme::REST)));
    }
    starts
}

/// The clip's cue track from its cue starts. Silent audio is one rest cue: the silence warning
/// promises a mouth at rest, and a model may make shapes of a noise floor.
fn clip_track(
    sound_file: String,
    audio: &AudioInfo,
    set: VisemeSet,
    starts: Vec<(f64, &'static str)>,
) -> CueTrack {
    let starts = match audio.silent {
        true => vec![(0.0, set.shape(Viseme::REST))],
        false => starts,
    };
    CueTrack::from_starts(sound_file, audio.duration_s, starts)
}

/// Lip-syncs the audio file at `path` (any format and rate `mouthpiece sync` reads). The track's
/// sound file is the file's name, as `mouthpiece sync` writes it.
pub fn sync_file(model: &Model, path: &Path, options: &SyncOptions) -> Result<Synced, SyncError> {
    sync_stream(model, options, file_name(path), |on_block| {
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

/// Decodes the audio file at `path` whole, as [`sync_file`] reads it (transcript mode).
pub fn decode_file(path: &Path, options: &SyncOptions) -> Result<Decoded, SyncError> {
    decode_stream(options, file_name(path), |on_block| {
        stream_audio(path, on_block)
    })
}

/// Decodes audio in memory whole, as [`sync_buffer`] reads it (transcript mode).
pub fn decode_buffer(
    options: &SyncOptions,
    interleaved: &[f32],
    rate: u32,
    channels: usize,
    name: &str,
) -> Result<Decoded, SyncError> {
    decode_stream(options, name.to_string(), |on_block| {
        stream_samples(interleaved, rate, channels, name, on_block)
    })
}

/// The name a file's cue track gives as its sound file: the file's name.
fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Lip-syncs what `decode` delivers: it hands 16 kHz mono blocks to the callback it is given
/// and returns what it found ([`stream_audio`] or [`mouthpiece_io::audio::stream_reader`] do).
/// A live model lip-syncs the blocks as they come, so memory does not grow with the clip; an
/// offline model needs the whole clip, so it is decoded first ([`decode_stream`]).
pub fn sync_stream(
    model: &Model,
    options: &SyncOptions,
    sound_file: String,
    decode: impl FnOnce(&mut dyn FnMut(&[f32])) -> Result<AudioInfo, AudioError>,
) -> Result<Synced, SyncError> {
    if model.is_offline() {
        let decoded = decode_stream(options, sound_file, decode)?;
        let frames = sync_frames(model, options.fps, &decoded.samples)?;
        let track = decoded.track(options, &frames);
        return Ok(Synced {
            audio: decoded.audio,
            track,
        });
    }
    let config = engine_config(options.fps);
    let mut lipsync = LipSync::new(model, config)?;
    let mut cues = CueStarts::new(options.set);
    let mut on_event = |event: &VisemeEvent<'_>| cues.push(event);
    let audio = decode(&mut |block| lipsync.push(block, &mut on_event))?;
    check_complete(&audio, options)?;
    lipsync.finish(&mut on_event);
    let track = clip_track(sound_file, &audio, options.set, cues.into_starts());
    Ok(Synced { audio, track })
}

/// Decodes what `decode` delivers (as [`sync_stream`] takes it) whole, and checks it is
/// complete unless the options allow otherwise.
pub fn decode_stream(
    options: &SyncOptions,
    sound_file: String,
    decode: impl FnOnce(&mut dyn FnMut(&[f32])) -> Result<AudioInfo, AudioError>,
) -> Result<Decoded, SyncError> {
    let mut samples = Vec::new();
    let audio = decode(&mut |block| samples.extend_from_slice(block))?;
    check_complete(&audio, options)?;
    Ok(Decoded {
        audio,
        samples,
        sound_file,
    })
}

/// The viseme of every output frame of 16 kHz `samples`, from a live or an offline model; a
/// live model gives what it gives streaming them.
pub fn sync_frames(model: &Model, fps: Fps, samples: &[f32]) -> Result<Vec<Viseme>, SyncError> {
    let events = sync_samples(model, engine_config(fps), samples)?;
    Ok(events.iter().map(|e| e.viseme).collect())
}

fn engine_config(fps: Fps) -> EngineConfig {
    EngineConfig {
        fps,
        input_rate: TARGET_RATE,
    }
}

/// Refuses a truncated or damaged clip unless [`SyncOptions::allow_incomplete`].
fn check_complete(audio: &AudioInfo, options: &SyncOptions) -> Result<(), SyncError> {
    match audio.incomplete && !options.allow_incomplete {
        true => Err(SyncError::Incomplete {
            reasons: incomplete_reasons(audio),
        }),
        false => Ok(()),
    }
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
