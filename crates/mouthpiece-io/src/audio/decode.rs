//! Container probing and packet decoding with symphonia, one packet at a time.

use std::panic::{catch_unwind, AssertUnwindSafe};

use symphonia::core::codecs::audio::well_known as codec_ids;
use symphonia::core::codecs::audio::{AudioCodecId, AudioDecoder, AudioDecoderOptions};
use symphonia::core::errors::Error as SymError;
use symphonia::core::formats::probe::Hint;
use symphonia::core::formats::{FormatOptions, FormatReader, TrackType};
use symphonia::core::io::MediaSourceStream;
use symphonia::core::meta::MetadataOptions;

use super::AudioError;

/// Receives the decoded audio packet by packet: interleaved samples at the source rate, with
/// the rate and channel count, always those of the stream's first packet.
pub(crate) type PacketSink<'a> = dyn FnMut(&[f32], u32, usize) -> Result<(), AudioError> + 'a;

/// What decoding found besides the samples.
pub(crate) struct DecodeReport {
    pub warnings: Vec<String>,
    /// The stream is truncated or damaged: the warnings say how.
    pub incomplete: bool,
}

/// How the container was recognised before decoding, and what its header is known to lack.
pub(crate) struct Probe<'a> {
    pub ext_hint: Option<&'a str>,
    /// The container the magic bytes announce (`WAV`, `FLAC`, …), for messages about files that
    /// are recognised but broken.
    pub container: Option<&'static str>,
    /// The header's length field is a placeholder: no length is promised.
    pub unknown_length: bool,
    /// An Ogg file's last granule position (its length in frames), found before decoding.
    pub end_granule: Option<u64>,
}

/// Where the promised length of a stream comes from, for messages.
#[derive(Clone, Copy)]
enum Promise {
    Header,
    LastOggPage,
}

/// Gaps in the timestamps up to this long are filled with silence, so the audio after them
/// keeps its time; a longer jump is more likely a broken timestamp than lost audio.
const MAX_GAP_S: u64 = 60;

/// Decodes every packet of the default audio track into `sink`.
///
/// Symphonia documents that some malformed streams may panic its decoders; a bad file must be
/// an error, not a crash of the caller, so each call into symphonia runs under `catch_unwind`
/// (the sink does not).
pub(crate) fn decode_stream(
    mss: MediaSourceStream<'_>,
    probe_info: &Probe<'_>,
    name: &str,
    sink: &mut PacketSink<'_>,
) -> Result<DecodeReport, AudioError> {
    let guarded = |detail: &str| AudioError::Corrupt {
        name: name.into(),
        detail: detail.into(),
    };
    let mut format = catch_unwind(AssertUnwindSafe(|| probe(mss, probe_info, name)))
        .map_err(|_| guarded("the decoder failed on the malformed header"))??;
    let track = format
        .default_track(TrackType::Audio)
        .ok_or_else(|| AudioError::NoAudioTrack { name: name.into() })?;
    let track_id = track.id;
    // An Ogg file's length is in its last page; symphonia reads it there, except when damage
    // stops it, and then the page found beforehand still says how long the stream was.
    let (promised_frames, promise) = match (track.num_frames, probe_info.end_granule) {
        _ if probe_info.unknown_length => (None, Promise::Header),
        (Some(n), _) => (Some(n), Promise::Header),
        (None, Some(g)) => (Some(g), Promise::LastOggPage),
        (None, None) => (None, Promise::Header),
    };
    let params = track
        .codec_params
        .as_ref()
        .and_then(|p| p.audio())
        .ok_or_else(|| AudioError::NoAudioTrack { name: name.into() })?
        .clone();
    if let Some(rate) = params.sample_rate {
        super::checks::check_rate(rate, name)?;
    }
    // Timestamps count frames when the time base is one over the sample rate.
    let frame_timestamps = matches!(
        (track.time_base, params.sample_rate),
        (Some(tb), Some(rate)) if tb.numer.get() == 1 && tb.denom.get() == rate
    );
    let untagged_mp3 = params.codec == codec_ids::CODEC_ID_MP3 && track.delay.is_none();
    let decoder = catch_unwind(AssertUnwindSafe(|| {
        symphonia::default::get_codecs()
            .make_audio_decoder(&params, &AudioDecoderOptions::default())
    }))
    .map_err(|_| guarded("the decoder failed on the malformed header"))?
    .map_err(|_| AudioError::UnsupportedCodec {
        name: name.into(),
        codec: codec_name(params.codec),
    })?;
    let mut state = Sink::new(params.sample_rate, params.channels.map(|c| c.count()));
    state.promise = promise;
    state.frame_timestamps = frame_timestamps;
    if untagged_mp3 {
        state.trim = Some(MP3_DECODER_DELAY);
    }
    let stop = pump(format.as_mut(), decoder, track_id, &mut state, sink)?;
    let rate = state.rate.unwrap_or(0);
    let mut report = state.into_report(stop, promised_frames, name)?;
    if untagged_mp3 {
        report.warnings.push(mp3_delay_warning(rate, name));
    }
    if probe_info.unknown_length {
        report.warnings.push(format!(
            "{name}: the WAV header does not record the length of its audio (a placeholder, as \
             streaming tools and unfinished recordings write); the audio is read to the end of \
             the file"
        ));
    }
    Ok(report)
}

/// Every MP3 decoder outputs 529 samples of filter-bank delay before the first encoded sample.
const MP3_DECODER_DELAY: usize = 529;

/// With a LAME/Xing tag symphonia trims the encoder and decoder delay itself. Without one the
/// decoder delay is still known and is removed (the sink drops the first 529 frames), but the
/// encoder's own delay (576 samples for LAME, other values for other encoders) cannot be known
/// and stays, shifting the audio late by ~36 ms at 16 kHz. The file is usable, so that is a
/// warning.
fn mp3_delay_warning(rate: u32, name: &str) -> String {
    format!(
        "{name}: MP3 without a LAME/Xing gapless header: the encoder's delay (576 samples with \
         LAME, {:.0} ms here) cannot be removed, so the audio starts slightly late; use WAV or \
         FLAC, or an MP3 encoded by LAME, for exact timing",
        576_000.0 / f64::from(rate.max(1))
    )
}

fn probe<'s>(
    mss: MediaSourceStream<'s>,
    info: &Probe<'_>,
    name: &str,
) -> Result<Box<dyn FormatReader + 's>, AudioError> {
    let mut hint = Hint::new();
    if let Some(ext) = info.ext_hint {
        hint.with_extension(ext);
    }
    let bad_header = |format: &str, detail: String| AudioError::BadHeader {
        name: name.into(),
        format: format.into(),
        detail,
    };
    symphonia::default::get_probe()
        .probe(
            &hint,
            mss,
            FormatOptions::default(),
            MetadataOptions::default(),
        )
        .map_err(|e| match (e, info.container) {
            (SymError::IoError(io), _) if io.kind() != std::io::ErrorKind::UnexpectedEof => {
                AudioError::Unreadable {
                    name: name.into(),
                    detail: io.to_string(),
                }
            }
            (SymError::IoError(_), Some(format)) => bad_header(
                format,
                "the file ends before its header and first audio data are complete (it is \
                 truncated)"
                    .into(),
            ),
            (SymError::IoError(_), None) => AudioError::NotAudio {
                name: name.into(),
                detail: "the data ends before its audio header is complete".into(),
            },
            (SymError::Unsupported(msg), _) if msg.starts_with("core (probe)") => {
                AudioError::NotAudio {
                    name: name.into(),
                    detail: "no known audio header found".into(),
                }
            }
            // The container was recognised; its header names an encoding no decoder handles.
            (SymError::Unsupported(msg), _) if is_unsupported_encoding(msg) => {
                AudioError::UnsupportedCodec {
                    name: name.into(),
                    codec: format!("(the header's encoding is not supported: {msg})"),
                }
            }
            (SymError::DecodeError(msg), Some(format)) => bad_header(format, msg.to_string()),
            (other, Some(format)) => bad_header(format, other.to_string()),
            (other, None) => AudioError::NotAudio {
                name: name.into(),
                detail: other.to_string(),
            },
        })
}

/// How the packet loop ended, when it did not reach a clean end of stream.
enum Stop {
    End,
    /// The demuxer failed: the rest of the file is missing or unreadable.
    Demux(SymError),
    /// Symphonia panicked on malformed data; nothing after it can be trusted.
    Panic,
}

/// Feeds every packet of `track_id` to the decoder and the decoded audio to `sink`. Packets that
/// fail to decode are skipped and counted, as players do: one damaged MP3 frame should not lose
/// the whole file. An error of the sink (bad samples) ends decoding with that error.
fn pump(
    format: &mut dyn FormatReader,
    mut decoder: Box<dyn AudioDecoder>,
    track_id: u32,
    state: &mut Sink,
    sink: &mut PacketSink<'_>,
) -> Result<Stop, AudioError> {
    loop {
        let packet = match catch_unwind(AssertUnwindSafe(|| format.next_packet())) {
            Ok(Ok(Some(packet))) => packet,
            Ok(Ok(None)) => return Ok(Stop::End),
            Ok(Err(e)) => return Ok(Stop::Demux(e)),
            Err(_) => return Ok(Stop::Panic),
        };
        if packet.track_id != track_id {
            continue;
        }
        state.follow_timestamps(packet.pts.get(), packet.dur.get(), sink)?;
        let scratch = &mut state.scratch;
        let decoded = catch_unwind(AssertUnwindSafe(|| {
            decoder.decode(&packet).map(|buf| {
                let spec = buf.spec();
                let (rate, channels) = (spec.rate(), spec.channels().count());
                buf.copy_to_vec_interleaved(scratch);
                (rate, channels)
            })
        }));
        match decoded {
            Ok(Ok((rate, channels))) => state.push(rate, channels, sink)?,
            // The MP3 decoder refuses frames whose rate or channels differ from the first.
            Ok(Err(SymError::DecodeError(msg))) if msg.contains("signal spec") => {
                state.format_change = true;
            }
            Ok(Err(SymError::DecodeError(msg))) => state.skip(msg),
            Ok(Err(SymError::IoError(e))) => state.skip(&e.to_string()),
            Ok(Err(e)) => return Ok(Stop::Demux(e)),
            Err(_) => return Ok(Stop::Panic),
        }
    }
}

/// Follows the decoded packets and the problems met on the way.
struct Sink {
    scratch: Vec<f32>,
    rate: Option<u32>,
    channels: Option<usize>,
    /// Frames decoded (before any MP3 delay trim).
    frames: u64,
    /// Frames still to drop from the start (the MP3 decoder delay).
    trim: Option<usize>,
    skipped: usize,
    first_skip: Option<String>,
    format_change: bool,
    promise: Promise,
    /// Packet timestamps count frames, so a jump in them is audio that is missing.
    frame_timestamps: bool,
    /// Where the next packet should start, from the previous one's timestamp and duration.
    next_pts: Option<i64>,
    /// Gaps filled with silence: how many, how many frames, and where the first was.
    gaps: usize,
    gap_frames: u64,
    first_gap_at: u64,
}

impl Sink {
    fn new(rate: Option<u32>, channels: Option<usize>) -> Sink {
        Sink {
            scratch: Vec::new(),
            rate,
            channels,
            frames: 0,
            trim: None,
            skipped: 0,
            first_skip: None,
            format_change: false,
            promise: Promise::Header,
            frame_timestamps: false,
            next_pts: None,
            gaps: 0,
            gap_frames: 0,
            first_gap_at: 0,
        }
    }

    /// Checks a packet's timestamp against the end of the previous packet; lost packets (a
    /// damaged FLAC frame, say) show as a jump, which is filled with silence so that the audio
    /// after it stays in time. Longer jumps than [`MAX_GAP_S`] are filled up to that length.
    fn follow_timestamps(
        &mut self,
        pts: i64,
        dur: u64,
        sink: &mut PacketSink<'_>,
    ) -> Result<(), AudioError> {
        let expected = self.next_pts;
        // A packet without duration (a codec's priming packet) says nothing about the next.
        if dur > 0 || expected.is_none() {
            self.next_pts = pts.checked_add_unsigned(dur);
        }
        let (Some(expected), true, Some(rate), Some(channels)) =
            (expected, self.frame_timestamps, self.rate, self.channels)
        else {
            return Ok(());
        };
        let Some(gap) = pts.checked_sub(expected).filter(|&g| g > 0) else {
            return Ok(());
        };
        if self.frames == 0 {
            return Ok(());
        }
        let gap = (gap as u64).min(MAX_GAP_S * u64::from(rate));
        if self.gaps == 0 {
            self.first_gap_at = self.frames;
        }
        self.gaps += 1;
        self.gap_frames += gap;
        let channels = channels.max(1);
        let zeros = vec![0.0f32; 4096 * channels];
        let mut left = gap;
        while left > 0 {
            let n = left.min(4096);
            sink(&zeros[..n as usize * channels], rate, channels)?;
            left -= n;
        }
        self.frames += gap;
        Ok(())
    }

    /// Passes the scratch buffer on. A packet whose rate or channel count differs from the first
    /// (chained streams) cannot be concatenated meaningfully, so it is dropped and reported.
    fn push(
        &mut self,
        rate: u32,
        channels: usize,
        sink: &mut PacketSink<'_>,
    ) -> Result<(), AudioError> {
        if self.frames == 0 {
            self.rate = Some(rate);
            self.channels = Some(channels);
        }
        if self.rate != Some(rate) || self.channels != Some(channels) {
            self.format_change = true;
            return Ok(());
        }
        let channels = channels.max(1);
        self.frames += (self.scratch.len() / channels) as u64;
        let mut data = &self.scratch[..];
        if let Some(trim) = &mut self.trim {
            let n = (*trim * channels).min(data.len());
            data = &data[n..];
            *trim -= n / channels;
        }
        if data.is_empty() {
            return Ok(());
        }
        sink(data, rate, channels)
    }

    fn skip(&mut self, msg: &str) {
        self.skipped += 1;
        self.first_skip.get_or_insert_with(|| msg.to_string());
    }

    fn seconds(&self, frames: u64) -> f64 {
        frames as f64 / f64::from(self.rate.unwrap_or(1).max(1))
    }

    fn into_report(
        self,
        stop: Stop,
        promised: Option<u64>,
        name: &str,
    ) -> Result<DecodeReport, AudioError> {
        if self.frames == 0 {
            return Err(self.nothing_decoded(stop, promised, name));
        }
        let warnings = self.warnings(&stop, promised, name);
        Ok(DecodeReport {
            // Every warning of the decoder itself is about missing or damaged audio.
            incomplete: !warnings.is_empty(),
            warnings,
        })
    }

    /// No audio at all is `Empty` only when nothing was promised and nothing failed; otherwise
    /// the file is broken, and saying so is more useful than "0 s".
    fn nothing_decoded(&self, stop: Stop, promised: Option<u64>, name: &str) -> AudioError {
        let detail = match (stop, &self.first_skip, promised) {
            (Stop::Panic, _, _) => "the decoder failed on malformed data".into(),
            (_, Some(msg), _) => {
                format!("{} packet(s) failed to decode, first: {msg}", self.skipped)
            }
            (Stop::Demux(e), None, _) if !is_eof(&e) => e.to_string(),
            (_, None, Some(p)) if p > 0 => format!(
                "the header promises {:.3} s of audio but none could be decoded",
                self.seconds(p)
            ),
            _ => return AudioError::Empty { name: name.into() },
        };
        AudioError::Corrupt {
            name: name.into(),
            detail,
        }
    }

    fn warnings(&self, stop: &Stop, promised: Option<u64>, name: &str) -> Vec<String> {
        let frames = self.frames;
        let got = self.seconds(frames);
        let mut warnings: Vec<String> = Vec::new();
        let short = promised.filter(|&p| p > frames && !self.format_change);
        if let Some(expected) = short {
            // Say it in samples when the difference does not show in milliseconds.
            let (want, have) = (self.seconds(expected), got);
            let amounts = if format!("{want:.3}") == format!("{have:.3}") {
                format!("{want:.3} s ({expected} samples) but only {have:.3} s ({frames} samples)")
            } else {
                format!("{want:.3} s but only {have:.3} s")
            };
            let source = match self.promise {
                Promise::Header => "the header promises",
                Promise::LastOggPage => "the stream's last page promises",
            };
            warnings.push(format!(
                "{name}: incomplete audio: {source} {amounts} could be decoded (the file is \
                 truncated or damaged); using what is there"
            ));
        } else if let Stop::Demux(e) = stop {
            warnings.push(if is_eof(e) {
                format!("{name}: the stream ends abruptly after {got:.3} s (the file is truncated); using what is there")
            } else {
                format!("{name}: the stream is damaged after {got:.3} s ({e}); using the audio before it")
            });
        }
        if let Stop::Panic = stop {
            warnings.push(format!(
                "{name}: the decoder failed on malformed data after {got:.3} s; using the audio \
                 before it"
            ));
        }
        if self.gaps > 0 {
            warnings.push(format!(
                "{name}: {} gap(s) in the stream ({:.3} s of audio missing, the first at {:.3} s) \
                 where it is damaged; filled with silence so the audio after them keeps its time",
                self.gaps,
                self.seconds(self.gap_frames),
                self.seconds(self.first_gap_at)
            ));
        }
        if self.skipped > 0 {
            warnings.push(format!(
                "{name}: {} damaged packet(s) skipped ({}); the audio has gaps",
                self.skipped,
                self.first_skip.as_deref().unwrap_or("decode error")
            ));
        }
        if self.format_change {
            warnings.push(format!(
                "{name}: the sample rate or channel count changes mid-stream; only the audio in \
                 the first format ({got:.3} s) is used"
            ));
        }
        warnings
    }
}

fn is_unsupported_encoding(msg: &str) -> bool {
    [
        "unsupported wave format",
        "unsupported fmt_ext sub-type",
        "compression type not supported",
    ]
    .iter()
    .any(|m| msg.contains(m))
}

fn is_eof(e: &SymError) -> bool {
    matches!(e, SymError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof)
}

/// A readable name for the codecs users are likely to meet that this build cannot decode.
fn codec_name(id: AudioCodecId) -> String {
    let known = [
        (codec_ids::CODEC_ID_AAC, "AAC"),
        (codec_ids::CODEC_ID_OPUS, "Opus"),
        (codec_ids::CODEC_ID_ALAC, "ALAC"),
        (codec_ids::CODEC_ID_AC3, "AC-3"),
        (codec_ids::CODEC_ID_EAC3, "E-AC-3"),
        (codec_ids::CODEC_ID_WMA, "WMA"),
        (codec_ids::CODEC_ID_SPEEX, "Speex"),
        (codec_ids::CODEC_ID_MP1, "MPEG layer I"),
        (codec_ids::CODEC_ID_MP2, "MPEG layer II"),
        (codec_ids::CODEC_ID_ADPCM_MS, "Microsoft ADPCM"),
        (codec_ids::CODEC_ID_ADPCM_IMA_WAV, "IMA ADPCM"),
        (codec_ids::CODEC_ID_ADPCM_G722, "G.722 ADPCM"),
        (codec_ids::CODEC_ID_ADPCM_G726, "G.726 ADPCM"),
        (codec_ids::CODEC_ID_PCM_ALAW, "A-law PCM"),
        (codec_ids::CODEC_ID_PCM_MULAW, "mu-law PCM"),
    ];
    known
        .iter()
        .find(|(k, _)| *k == id)
        .map(|(_, n)| (*n).to_string())
        .unwrap_or_else(|| format!("(codec id {id})"))
}
