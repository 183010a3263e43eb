//! Audio files to 16 kHz mono `f32`: the only input the engine takes.
//!
//! Decoding goes through symphonia (WAV, FLAC, MP3, Ogg Vorbis; integer PCM of 8 to 32 bits and
//! float PCM of 32 and 64 bits), channels are averaged, and the result is resampled with the core's
//! FFT resampler. Problems that make a file unusable are [`AudioError`]s; problems that only make
//! the animation suspicious (a truncated tail, silence, clipping, a DC offset) are
//! [`Audio::warnings`].
//!
//! [`stream_audio`] does the same block by block, in constant memory, for files of any length;
//! [`load_audio`] is it collected into one buffer.

mod checks;
mod decode;
mod error;
mod source;

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use symphonia::core::io::{MediaSource, MediaSourceStream, ReadOnlySource};

pub use checks::MAX_SAMPLE;
pub use error::AudioError;
/// The rate decoded audio has: the engine's [`SAMPLE_RATE`](mouthpiece_core::SAMPLE_RATE).
pub use mouthpiece_core::SAMPLE_RATE as TARGET_RATE;

use mouthpiece_core::resample::BlockResampler;

/// Decoded audio, mono at [`TARGET_RATE`].
#[derive(Clone, Debug, PartialEq)]
pub struct Audio {
    /// Mono samples at `sample_rate`, nominally in [-1, 1].
    pub samples: Vec<f32>,
    /// Always [`TARGET_RATE`] (16 kHz).
    pub sample_rate: u32,
    /// The file's own sample rate.
    pub source_rate: u32,
    /// The file's channel count before the downmix.
    pub source_channels: usize,
    /// `samples.len() / sample_rate`, in seconds.
    pub duration_s: f64,
    /// Non-fatal problems, each a full sentence naming the file: a truncated or partly corrupt
    /// stream, near-silence, heavy clipping, a DC offset.
    pub warnings: Vec<String>,
    /// The stream is truncated or damaged and only the audio before the damage was decoded
    /// (the warnings say how); lip sync for it would end early or have gaps.
    pub incomplete: bool,
}

/// What a streamed decode ([`stream_audio`]) found: everything of [`Audio`] but the samples.
#[derive(Clone, Debug, PartialEq)]
pub struct AudioInfo {
    /// How many mono samples at `sample_rate` were delivered.
    pub samples: u64,
    /// Always [`TARGET_RATE`] (16 kHz).
    pub sample_rate: u32,
    /// The file's own sample rate.
    pub source_rate: u32,
    /// The file's channel count before the downmix.
    pub source_channels: usize,
    /// `samples / sample_rate`, in seconds.
    pub duration_s: f64,
    /// As [`Audio::warnings`].
    pub warnings: Vec<String>,
    /// As [`Audio::incomplete`].
    pub incomplete: bool,
    /// The whole file peaks under −60 dBFS (the warnings say so): there is nothing to animate,
    /// and a caller should show the rest shape throughout rather than whatever a model makes
    /// of the noise floor.
    pub silent: bool,
}

impl AudioInfo {
    fn with_samples(self, samples: Vec<f32>) -> Audio {
        Audio {
            samples,
            sample_rate: self.sample_rate,
            source_rate: self.source_rate,
            source_channels: self.source_channels,
            duration_s: self.duration_s,
            warnings: self.warnings,
            incomplete: self.incomplete,
        }
    }
}

/// Decodes the audio file at `path` to 16 kHz mono.
///
/// The file extension is passed to the format probe as a hint only; the content decides.
pub fn load_audio(path: &Path) -> Result<Audio, AudioError> {
    let mut samples = Vec::new();
    let info = stream_audio(path, |block| samples.extend_from_slice(block))?;
    Ok(info.with_samples(samples))
}

/// Decodes the audio file at `path` to 16 kHz mono block by block, handing each block to
/// `on_block` as soon as it is ready: memory stays the same however long the file is.
///
/// The samples, checks and warnings are exactly those of [`load_audio`]. Problems found part-way
/// (a NaN sample an hour in) are errors returned at the end, after the blocks before them were
/// delivered: on an error, discard what the blocks produced.
pub fn stream_audio(
    path: &Path,
    mut on_block: impl FnMut(&[f32]),
) -> Result<AudioInfo, AudioError> {
    let name = path.display().to_string();
    let mut file = std::fs::File::open(path).map_err(|e| AudioError::open(&name, e))?;
    let unreadable = |e: std::io::Error| AudioError::Unreadable {
        name: name.clone(),
        detail: e.to_string(),
    };
    let meta = file.metadata().map_err(unreadable)?;
    if meta.is_dir() {
        return Err(AudioError::Unreadable {
            name,
            detail: "is a directory".into(),
        });
    }
    if meta.len() == 0 {
        return Err(empty_file(&name));
    }
    let mut head = Vec::new();
    (&mut file)
        .take(source::HEAD_LEN as u64)
        .read_to_end(&mut head)
        .map_err(unreadable)?;
    let mut end_granule = None;
    if source::container_of(&head) == Some("Ogg") {
        let tail_len = meta.len().min(source::HEAD_LEN as u64);
        let mut tail = Vec::new();
        file.seek(SeekFrom::End(-(tail_len as i64)))
            .and_then(|_| file.read_to_end(&mut tail))
            .map_err(unreadable)?;
        end_granule = source::ogg_end_granule(&tail);
    }
    file.seek(SeekFrom::Start(0)).map_err(unreadable)?;
    let ext = path.extension().and_then(|e| e.to_str());
    let input = Input {
        head: &head,
        end_granule,
        total_len: Some(meta.len()),
        ext_hint: ext,
        name: &name,
    };
    stream_source(Box::new(file), &input, &mut on_block)
}

fn empty_file(name: &str) -> AudioError {
    AudioError::NotAudio {
        name: name.into(),
        detail: "the file is empty (0 bytes)".into(),
    }
}

/// Decodes an in-memory audio file to 16 kHz mono. `ext_hint` is the usual file extension of
/// the format, if known (`"wav"`, `"mp3"`, …); `name` is used in messages.
pub fn decode_audio(bytes: &[u8], ext_hint: Option<&str>, name: &str) -> Result<Audio, AudioError> {
    if bytes.is_empty() {
        return Err(empty_file(name));
    }
    let head = &bytes[..bytes.len().min(source::HEAD_LEN)];
    let tail = &bytes[bytes.len().saturating_sub(source::HEAD_LEN)..];
    let input = Input {
        head,
        end_granule: (source::container_of(head) == Some("Ogg"))
            .then(|| source::ogg_end_granule(tail))
            .flatten(),
        total_len: Some(bytes.len() as u64),
        ext_hint,
        name,
    };
    let mut samples = Vec::new();
    let info = stream_source(
        Box::new(std::io::Cursor::new(bytes)),
        &input,
        &mut |block| samples.extend_from_slice(block),
    )?;
    Ok(info.with_samples(samples))
}

/// Decodes audio from a non-seekable stream (a pipe, standard input) to 16 kHz mono.
///
/// Formats whose reader needs to seek (for example to find trailing metadata) may decode less
/// reliably than from [`load_audio`] or [`decode_audio`].
pub fn decode_reader<R: Read + Send + Sync>(
    reader: R,
    ext_hint: Option<&str>,
    name: &str,
) -> Result<Audio, AudioError> {
    let mut samples = Vec::new();
    let info = stream_reader(reader, ext_hint, name, |block| {
        samples.extend_from_slice(block)
    })?;
    Ok(info.with_samples(samples))
}

/// [`decode_reader`] block by block, as [`stream_audio`] does for files: memory stays the same
/// however long the stream is.
pub fn stream_reader<R: Read + Send + Sync>(
    mut reader: R,
    ext_hint: Option<&str>,
    name: &str,
    mut on_block: impl FnMut(&[f32]),
) -> Result<AudioInfo, AudioError> {
    let mut head = Vec::new();
    (&mut reader)
        .take(source::HEAD_LEN as u64)
        .read_to_end(&mut head)
        .map_err(|e| AudioError::Unreadable {
            name: name.into(),
            detail: e.to_string(),
        })?;
    if head.is_empty() {
        return Err(empty_file(name));
    }
    let input = Input {
        head: &head,
        end_granule: None,
        total_len: None,
        ext_hint,
        name,
    };
    let stream = std::io::Cursor::new(head.clone()).chain(reader);
    stream_source(Box::new(ReadOnlySource::new(stream)), &input, &mut on_block)
}

/// Checks, downmixes and resamples audio already in memory (`interleaved` frames of `channels`
/// samples at `rate`) exactly as a decoded file's samples are: the same errors (NaN, a bad rate,
/// no samples), warnings and 16 kHz blocks, so a host that decodes audio itself (a game engine's
/// buffer, a numpy array) gets the cues the file would give. `name` is used in messages.
pub fn stream_samples(
    interleaved: &[f32],
    rate: u32,
    channels: usize,
    name: &str,
    mut on_block: impl FnMut(&[f32]),
) -> Result<AudioInfo, AudioError> {
    if channels == 0 || interleaved.len() % channels != 0 {
        return Err(AudioError::NotAudio {
            name: name.into(),
            detail: format!(
                "{} samples are not a whole number of frames of {channels} channels",
                interleaved.len()
            ),
        });
    }
    let mut stage = Stage::new(name);
    stage.push(interleaved, rate, channels, &mut on_block)?;
    let report = decode::DecodeReport {
        warnings: Vec::new(),
        incomplete: false,
    };
    stage.finish(report, &mut on_block)
}

/// What is known of an input before decoding.
struct Input<'a> {
    /// Its first bytes (up to [`source::HEAD_LEN`]).
    head: &'a [u8],
    /// Its length in bytes, when known.
    total_len: Option<u64>,
    /// An Ogg file's last granule position, when known.
    end_granule: Option<u64>,
    ext_hint: Option<&'a str>,
    name: &'a str,
}

fn stream_source<'s>(
    source: Box<dyn MediaSource + 's>,
    input: &Input<'_>,
    on_block: &mut dyn FnMut(&[f32]),
) -> Result<AudioInfo, AudioError> {
    let name = input.name;
    if let Some(detail) = source::wav_fmt_problem(input.head) {
        return Err(AudioError::BadHeader {
            name: name.into(),
            format: "WAV".into(),
            detail,
        });
    }
    let repair = source::repair_wav(input.head, input.total_len);
    let source: Box<dyn MediaSource + 's> = match &repair {
        Some(repair) => Box::new(source::Patched::new(source, repair)),
        None => source,
    };
    let probe = decode::Probe {
        ext_hint: input.ext_hint,
        container: source::container_of(input.head),
        unknown_length: repair.is_some_and(|r| r.unknown_length),
        end_granule: input.end_granule,
    };
    let mss = MediaSourceStream::new(source, Default::default());
    let mut stage = Stage::new(name);
    let report = decode::decode_stream(mss, &probe, name, &mut |pcm, rate, channels| {
        stage.push(pcm, rate, channels, on_block)
    })?;
    stage.finish(report, on_block)
}

/// Checks, downmixes and resamples the decoder's packets as they come.
struct Stage<'n> {
    name: &'n str,
    /// Set by the first packet, with the source rate and channel count.
    resampler: Option<BlockResampler>,
    rate: u32,
    channels: usize,
    /// Frames seen at the source rate.
    frames: u64,
    levels: checks::LevelStats,
    mono: Vec<f32>,
}

impl<'n> Stage<'n> {
    fn new(name: &'n str) -> Stage<'n> {
        Stage {
            name,
            resampler: None,
            rate: 0,
            channels: 1,
            frames: 0,
            levels: checks::LevelStats::default(),
            mono: Vec::new(),
        }
    }

    fn push(
        &mut self,
        interleaved: &[f32],
        rate: u32,
        channels: usize,
        on_block: &mut dyn FnMut(&[f32]),
    ) -> Result<(), AudioError> {
        let name = self.name;
        let resampler = match &mut self.resampler {
            Some(r) => r,
            None => {
                checks::check_rate(rate, name)?;
                self.rate = rate;
                self.channels = channels.max(1);
                let resampler =
                    BlockResampler::new(rate, TARGET_RATE).map_err(|e| AudioError::Resample {
                        name: name.into(),
                        detail: e.to_string(),
                    })?;
                self.resampler.insert(resampler)
            }
        };
        checks::check_finite(interleaved, self.channels, self.frames, rate, name)?;
        self.levels.add(interleaved);
        self.frames += (interleaved.len() / self.channels) as u64;
        downmix(interleaved, self.channels, &mut self.mono);
        resampler.push(&self.mono, on_block);
        Ok(())
    }

    fn finish(
        mut self,
        report: decode::DecodeReport,
        on_block: &mut dyn FnMut(&[f32]),
    ) -> Result<AudioInfo, AudioError> {
        let name = self.name;
        let resampler = match &mut self.resampler {
            Some(r) if self.frames > 0 => r,
            _ => return Err(AudioError::Empty { name: name.into() }),
        };
        let samples = resampler.finish(on_block);
        let mut warnings = report.warnings;
        warnings.extend(self.levels.warnings(name));
        Ok(AudioInfo {
            samples,
            sample_rate: TARGET_RATE,
            source_rate: self.rate,
            source_channels: self.channels,
            duration_s: samples as f64 / f64::from(TARGET_RATE),
            warnings,
            incomplete: report.incomplete,
            silent: self.levels.is_silent(),
        })
    }
}

/// Averages the channels into `mono`: summing would clip loud stereo, taking one channel would
/// lose a voice panned to the other.
fn downmix(interleaved: &[f32], channels: usize, mono: &mut Vec<f32>) {
    mono.clear();
    if channels <= 1 {
        mono.extend_from_slice(interleaved);
        return;
    }
    let scale = 1.0 / channels as f32;
    mono.extend(
        interleaved
            .chunks_exact(channels)
            .map(|frame| frame.iter().sum::<f32>() * scale),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downmix_averages_channels() {
        let mut mono = vec![9.0];
        downmix(&[1.0, 0.0, 0.5, 0.5], 2, &mut mono);
        assert_eq!(mono, vec![0.5, 0.5]);
        downmix(&[0.25, -0.25], 1, &mut mono);
        assert_eq!(mono, vec![0.25, -0.25]);
    }
}
