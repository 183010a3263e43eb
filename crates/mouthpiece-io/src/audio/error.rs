//! The reasons an audio file cannot be used.

use std::io;

/// Why an audio file could not be turned into samples. Every message names the file.
///
/// In every variant `name` is the file as the caller named it and `detail` the underlying
/// reason in words.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
#[allow(missing_docs)] // the fields are described once, above, rather than per variant
pub enum AudioError {
    /// The file does not exist.
    #[error("{name}: file not found")]
    NotFound { name: String },
    /// The file exists but could not be read (permissions, a directory, an I/O error).
    #[error("{name}: cannot read the file: {detail}")]
    Unreadable { name: String, detail: String },
    /// No supported container format was recognised.
    #[error(
        "{name}: not an audio file, or an unsupported container format: {detail} \
         (supported: WAV, FLAC, MP3, Ogg Vorbis)"
    )]
    NotAudio { name: String, detail: String },
    /// The container holds no audio track.
    #[error("{name}: the file contains no audio track")]
    NoAudioTrack { name: String },
    /// The container is supported but its codec is not.
    #[error(
        "{name}: unsupported audio codec {codec}; supported: PCM, FLAC, MP3, Vorbis \
         (convert the file, e.g. to 16-bit WAV)"
    )]
    UnsupportedCodec { name: String, codec: String },
    /// The container was recognised, but its header is invalid, damaged or cut short.
    #[error("{name}: {format} file with an invalid or damaged header: {detail}")]
    BadHeader {
        name: String,
        /// The container as recognised (`WAV`, `FLAC`, `Ogg`, `MP3`).
        format: String,
        detail: String,
    },
    /// The stream is damaged before any audio could be decoded.
    #[error("{name}: corrupt audio stream, no audio could be decoded: {detail}")]
    Corrupt { name: String, detail: String },
    /// The stream decodes to zero samples.
    #[error("{name}: the file contains no audio samples (0 s)")]
    Empty { name: String },
    /// A sample is NaN or infinite (float files only).
    #[error(
        "{name}: sample {frame} (at {time_s:.4} s, channel {channel}) is {value}; \
         the file's float data is invalid"
    )]
    NonFinite {
        name: String,
        /// Frame index at the source rate.
        frame: usize,
        channel: usize,
        time_s: f64,
        /// `NaN`, `inf` or `-inf`.
        value: String,
    },
    /// A float sample is finite but far beyond full scale (over [`MAX_SAMPLE`](super::MAX_SAMPLE)
    /// in magnitude): broken data, not audio.
    #[error(
        "{name}: sample {frame} (at {time_s:.4} s, channel {channel}) is {value:e}, over {max} \
         times full scale; the file's float data is invalid",
        max = super::MAX_SAMPLE
    )]
    OutOfRange {
        name: String,
        /// Frame index at the source rate.
        frame: usize,
        channel: usize,
        time_s: f64,
        value: f32,
    },
    /// The sample rate is missing or outside the range speech can be analysed at.
    #[error(
        "{name}: unusable sample rate {rate} Hz (supported: {min} to {max} Hz)",
        min = mouthpiece_core::resample::MIN_INPUT_RATE,
        max = mouthpiece_core::resample::MAX_INPUT_RATE
    )]
    BadSampleRate { name: String, rate: u32 },
    /// The resampler refused the input (should not happen for rates that pass the rate check).
    #[error("{name}: resampling failed: {detail}")]
    Resample { name: String, detail: String },
}

impl AudioError {
    /// The error for a failed `open`, separating "not there" from "not readable".
    pub(crate) fn open(name: &str, err: io::Error) -> AudioError {
        if err.kind() == io::ErrorKind::NotFound {
            AudioError::NotFound { name: name.into() }
        } else {
            AudioError::Unreadable {
                name: name.into(),
                detail: err.to_string(),
            }
        }
    }
}
