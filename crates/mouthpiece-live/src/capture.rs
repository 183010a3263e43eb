//! Microphone capture with cpal.
//!
//! The device is opened at its own default rate, channel count and sample format; the callback
//! only converts samples to `f32` while copying them into the ring buffer ([`SampleWriter`]).
//! Downmixing and resampling happen on the engine thread. A supervisor thread owns the stream:
//! when the device fails to open or disappears, it says so on the status line and tries again
//! every [`RETRY`], starting a new segment each time it succeeds.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use cpal::traits::{DeviceTrait, HostTrait, StreamTrait};
use cpal::{ErrorKind, FromSample, SampleFormat, SizedSample};

use crate::error::{LiveError, Result};
use crate::ring::{segment, InputStats, SampleWriter, Segment};
use crate::status::Status;

/// How long to wait before trying a failed or lost device again.
pub const RETRY: Duration = Duration::from_secs(2);

/// The model's own rate: opening the device at it spares the engine's resampler and its delay.
const MODEL_RATE: u32 = mouthpiece_core::SAMPLE_RATE;

/// How to open the capture device.
#[derive(Debug, Clone, Default)]
pub struct CaptureOptions {
    /// Device name or id (see [`list_input_devices`]); the default input device if `None`.
    pub device: Option<String>,
    /// Use the device's default rate even when it offers 16 kHz.
    pub native_rate: bool,
    /// Ask for this callback buffer size in frames (smaller: less buffering latency).
    pub buffer_frames: Option<u32>,
}

/// Why no capture device can be used. [`CaptureError::is_usage`] tells a refused `--device`
/// from a machine without a usable input.
#[derive(Debug, thiserror::Error)]
pub enum CaptureError {
    /// `--device NAME` matches none of the input devices.
    #[error("no input device matches {wanted:?}; the input devices are: {}", list_or_none(.available))]
    UnknownDevice {
        /// The name or id asked for.
        wanted: String,
        /// The names of the microphones (as `mouthpiece devices` lists them).
        available: Vec<String>,
    },
    /// `--device NAME` matches several devices.
    #[error("{} input devices match {wanted:?} ({}); give more of the name", .matches.len(), .matches.join(", "))]
    AmbiguousDevice {
        /// The name or id asked for.
        wanted: String,
        /// The devices whose names contain it.
        matches: Vec<String>,
    },
    /// No device to capture from: none at all, or the default one cannot deliver audio.
    #[error(
        "no input device was found ({detail}); see `mouthpiece devices`, or play a file \
         with --input FILE"
    )]
    NoInput {
        /// What is missing.
        detail: String,
    },
    /// The audio system cannot list its devices.
    #[error("cannot list audio input devices: {0}")]
    Host(String),
    /// The device is there but cannot be opened or started now (it may come back).
    #[error("{device}: {detail}")]
    Unavailable {
        /// The device's name.
        device: String,
        /// What failed, and why.
        detail: String,
    },
}

impl CaptureError {
    /// True when the command line named a device that is not there (a usage error), rather
    /// than the machine lacking an input.
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            CaptureError::UnknownDevice { .. } | CaptureError::AmbiguousDevice { .. }
        )
    }
}

fn list_or_none(names: &[String]) -> String {
    match names.is_empty() {
        true => "none".to_string(),
        false => names.join(", "),
    }
}

/// Silences alsa-lib's own error printing on this thread (about a dozen lines of configuration
/// noise on stderr for every enumeration on a machine without a sound card); cpal reports the
/// errors that matter. alsa-lib's thread-local handler takes a `va_list`, so, unlike the global
/// variadic one, it can be written in stable Rust; the `alsa` crate's own wrapper only buffers
/// the messages.
#[cfg(target_os = "linux")]
pub fn quiet_audio_library() {
    unsafe extern "C" fn ignore(
        _file: *const std::ffi::c_char,
        _line: std::ffi::c_int,
        _function: *const std::ffi::c_char,
        _err: std::ffi::c_int,
        _fmt: *const std::ffi::c_char,
        _args: *mut alsa_sys::__va_list_tag,
    ) {
    }
    // SAFETY: installs a handler that reads none of its arguments; the previous handler
    // (alsa-lib's default, which prints) is not needed again.
    unsafe {
        alsa_sys::snd_lib_error_set_local(Some(ignore));
    }
}

/// Elsewhere the audio libraries do not print on their own.
#[cfg(not(target_os = "linux"))]
pub fn quiet_audio_library() {}

/// ALSA's plugins that are not microphones: converters, mixers, sound servers reached another
/// way, outputs and the null device. The devices a user picks are the cards themselves and the
/// `default`, `sysdefault`, `pulse` and `pipewire` routes.
fn is_microphone(id: Option<&str>, has_config: bool) -> bool {
    let Some(id) = id else { return has_config };
    let Some(alsa) = id.strip_prefix("alsa:") else {
        return has_config;
    };
    let name = alsa.split(':').next().unwrap_or(alsa);
    has_config
        && matches!(
            name,
            "default" | "sysdefault" | "pulse" | "pipewire" | "hw" | "plughw" | "dsnoop"
        )
}

/// One input device, for `mouthpiece devices`.
#[derive(Debug, Clone)]
pub struct DeviceInfo {
    /// The device's name, as `--device` takes it.
    pub name: String,
    /// The host's stable identifier (`alsa:hw:0,0`), also accepted by `--device`.
    pub id: Option<String>,
    /// Its default sample rate in Hz.
    pub default_rate: Option<u32>,
    /// Its default channel count.
    pub channels: Option<u16>,
    /// Its default sample format (`f32`, `i16`, …).
    pub sample_format: Option<String>,
    /// It is the host's default input.
    pub is_default: bool,
    /// A capture device a user would pick (see `is_microphone` in this module); the others are
    /// ALSA plugins, outputs and devices that offer no input configuration.
    pub is_microphone: bool,
}

/// The input devices of the default host, microphones or not.
pub fn list_input_devices() -> Result<Vec<DeviceInfo>, CaptureError> {
    quiet_audio_library();
    let host = cpal::default_host();
    let default_name = host.default_input_device().map(|d| d.to_string());
    let devices = host
        .input_devices()
        .map_err(|e| CaptureError::Host(e.to_string()))?;
    Ok(devices
        .map(|d| {
            let config = d.default_input_config().ok();
            let name = d.to_string();
            let id = d.id().ok().map(|id| id.to_string());
            DeviceInfo {
                is_microphone: is_microphone(id.as_deref(), config.is_some()),
                id,
                is_default: default_name.as_deref() == Some(name.as_str()),
                default_rate: config.as_ref().map(|c| c.sample_rate()),
                channels: config.as_ref().map(|c| c.channels()),
                sample_format: config.as_ref().map(|c| c.sample_format().to_string()),
                name,
            }
        })
        .collect())
}

/// Picks the device named `wanted` (its name or id exactly, else the one whose name contains
/// it, ignoring case), or the default input device.
fn find_device(host: &cpal::Host, wanted: Option<&str>) -> Result<cpal::Device, CaptureError> {
    let Some(wanted) = wanted else {
        return host.default_input_device().ok_or(CaptureError::NoInput {
            detail: "the audio system has no default input".into(),
        });
    };
    let devices: Vec<cpal::Device> = host
        .input_devices()
        .map_err(|e| CaptureError::Host(e.to_string()))?
        .collect();
    let exact = |d: &&cpal::Device| {
        let id = d.id().map(|id| id.to_string()).unwrap_or_default();
        d.to_string() == wanted
            || id == wanted
            || id.split_once(':').is_some_and(|(_, i)| i == wanted)
    };
    if let Some(d) = devices.iter().find(exact) {
        return Ok(d.clone());
    }
    let lower = wanted.to_lowercase();
    let matches: Vec<_> = devices
        .iter()
        .filter(|d| d.to_string().to_lowercase().contains(&lower))
        .collect();
    match matches.as_slice() {
        [one] => Ok((*one).clone()),
        [] => Err(CaptureError::UnknownDevice {
            wanted: wanted.into(),
            available: list_input_devices()?
                .into_iter()
                .filter(|d| d.is_microphone)
                .map(|d| d.name)
                .collect(),
        }),
        many => Err(CaptureError::AmbiguousDevice {
            wanted: wanted.into(),
            matches: many.iter().map(|d| d.to_string()).collect(),
        }),
    }
}

/// Checks, before a session starts, that the device exists and offers an input configuration:
/// retrying is for a device that was there and went away, not for one that never was.
/// Returns the device's name.
pub fn check_device(opts: &CaptureOptions) -> Result<String, CaptureError> {
    quiet_audio_library();
    let host = cpal::default_host();
    let device = find_device(&host, opts.device.as_deref())?;
    let name = device.to_string();
    match choose_config(&device, opts) {
        Ok(_) => Ok(name),
        Err(e) if opts.device.is_none() => Err(CaptureError::NoInput {
            detail: format!("the default input, {name}, cannot capture: {e}"),
        }),
        Err(e) => Err(CaptureError::NoInput {
            detail: format!("{name} cannot capture: {e}"),
        }),
    }
}

/// An open input stream and the flag its error callback raises when the device goes away.
struct OpenStream {
    _stream: cpal::Stream,
    lost: Arc<AtomicBool>,
}

/// The device's default configuration, at 16 kHz instead when it supports that (unless
/// `native_rate`), with the requested buffer size when it is within the device's range.
fn choose_config(
    device: &cpal::Device,
    opts: &CaptureOptions,
) -> Result<cpal::SupportedStreamConfig, cpal::Error> {
    let default = device.default_input_config()?;
    let at_model_rate = (!opts.native_rate && default.sample_rate() != MODEL_RATE)
        .then(|| device.supported_input_configs().ok())
        .flatten()
        .and_then(|mut ranges| {
            ranges.find(|r| {
                r.sample_format() == default.sample_format()
                    && r.channels() == default.channels()
                    && (r.min_sample_rate()..=r.max_sample_rate()).contains(&MODEL_RATE)
            })
        })
        .and_then(|r| r.try_with_sample_rate(MODEL_RATE));
    Ok(at_model_rate.unwrap_or(default))
}

fn buffer_size(supported: &cpal::SupportedStreamConfig, frames: Option<u32>) -> cpal::BufferSize {
    match (frames, supported.buffer_size()) {
        (Some(n), cpal::SupportedBufferSize::Range { min, max }) => {
            cpal::BufferSize::Fixed(n.clamp(*min, *max))
        }
        _ => cpal::BufferSize::Default,
    }
}

fn open(opts: &CaptureOptions, segments: &Sender<Segment>, status: &Status) -> Result<OpenStream> {
    let stats = &status.input;
    let host = cpal::default_host();
    let device = find_device(&host, opts.device.as_deref())?;
    let name = device.to_string();
    let unavailable = |detail: String| CaptureError::Unavailable {
        device: name.clone(),
        detail,
    };
    let supported = choose_config(&device, opts)
        .map_err(|e| unavailable(format!("no usable input configuration: {e}")))?;
    let mut config = supported.config();
    config.buffer_size = buffer_size(&supported, opts.buffer_frames);
    let (writer, reader) = segment(
        config.sample_rate,
        config.channels as usize,
        Duration::from_secs(2),
        name.clone(),
        stats.clone(),
    );
    let lost = Arc::new(AtomicBool::new(false));
    let on_error = error_callback(lost.clone(), stats.clone());
    let stream = build(&device, config, supported.sample_format(), writer, on_error)
        .map_err(|e| unavailable(format!("cannot open: {e}")))?;
    stream
        .play()
        .map_err(|e| unavailable(format!("cannot start: {e}")))?;
    segments
        .send(reader)
        .map_err(|_| LiveError::Internal("the engine stopped".into()))?;
    status.notes.status(format!(
        "input: {name} ({} Hz, {} channel{}, {})",
        config.sample_rate,
        config.channels,
        if config.channels == 1 { "" } else { "s" },
        supported.sample_format()
    ));
    Ok(OpenStream {
        _stream: stream,
        lost,
    })
}

fn error_callback(lost: Arc<AtomicBool>, stats: Arc<InputStats>) -> impl FnMut(cpal::Error) + Send {
    move |e: cpal::Error| match e.kind() {
        ErrorKind::Xrun => {
            stats.device_xruns.fetch_add(1, Ordering::Relaxed);
        }
        ErrorKind::DeviceChanged | ErrorKind::RealtimeDenied => {}
        _ => lost.store(true, Ordering::Relaxed),
    }
}

/// Builds the stream for the device's sample format; the callback converts to `f32`.
fn build(
    device: &cpal::Device,
    config: cpal::StreamConfig,
    format: SampleFormat,
    writer: SampleWriter,
    on_error: impl FnMut(cpal::Error) + Send + 'static,
) -> Result<cpal::Stream, cpal::Error> {
    match format {
        SampleFormat::F32 => typed::<f32>(device, config, writer, on_error),
        SampleFormat::F64 => typed::<f64>(device, config, writer, on_error),
        SampleFormat::I8 => typed::<i8>(device, config, writer, on_error),
        SampleFormat::I16 => typed::<i16>(device, config, writer, on_error),
        SampleFormat::I32 => typed::<i32>(device, config, writer, on_error),
        SampleFormat::U8 => typed::<u8>(device, config, writer, on_error),
        SampleFormat::U16 => typed::<u16>(device, config, writer, on_error),
        SampleFormat::U32 => typed::<u32>(device, config, writer, on_error),
        other => Err(cpal::Error::with_message(
            ErrorKind::UnsupportedConfig,
            format!("sample format {other} is not supported"),
        )),
    }
}

fn typed<T>(
    device: &cpal::Device,
    config: cpal::StreamConfig,
    mut writer: SampleWriter,
    on_error: impl FnMut(cpal::Error) + Send + 'static,
) -> Result<cpal::Stream, cpal::Error>
where
    T: SizedSample + Send + 'static,
    f32: FromSample<T>,
{
    device.build_input_stream::<T, _, _>(
        config,
        // The real-time callback: stamp, convert, copy. Nothing else.
        move |data: &[T], _| {
            writer.write(data, Instant::now(), |s| s.to_sample::<f32>());
        },
        on_error,
        Some(Duration::from_secs(5)),
    )
}

/// Keeps the device open until `stop` is set, reopening it whenever it fails.
pub fn supervise(
    opts: CaptureOptions,
    segments: Sender<Segment>,
    status: Arc<Status>,
    stop: Arc<AtomicBool>,
) -> Result<JoinHandle<()>> {
    std::thread::Builder::new()
        .name("mouthpiece-capture".into())
        .spawn(move || {
            quiet_audio_library();
            while !stop.load(Ordering::Relaxed) {
                match open(&opts, &segments, &status) {
                    Ok(stream) => {
                        status.set_note(None);
                        hold(&stream, &stop, &status.input);
                        if stream.lost.load(Ordering::Relaxed) {
                            report(
                                &status,
                                "the input device was lost or stopped delivering audio".into(),
                            );
                        }
                    }
                    Err(e) => report(&status, e.to_string()),
                }
                wait(&stop, RETRY);
            }
        })
        .map_err(LiveError::io("cannot start the capture thread"))
}

fn report(status: &Status, problem: String) {
    let note = format!("{problem}; retrying every {} s", RETRY.as_secs());
    status.notes.warn(format!("input: {note}"));
    status.set_note(Some(note));
}

/// A device that delivers nothing for this long is treated as lost: some backends stop calling
/// back on unplugging without reporting an error.
const STALL: Duration = Duration::from_secs(3);

fn hold(stream: &OpenStream, stop: &AtomicBool, stats: &InputStats) {
    // Frames delivered, kept or dropped: a full ring is the engine's problem, not the device's.
    let delivered =
        || stats.frames.load(Ordering::Relaxed) + stats.overrun_frames.load(Ordering::Relaxed);
    let mut frames = delivered();
    let mut last_progress = Instant::now();
    while !stop.load(Ordering::Relaxed) && !stream.lost.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
        let now = delivered();
        if now != frames {
            frames = now;
            last_progress = Instant::now();
        } else if last_progress.elapsed() > STALL {
            stream.lost.store(true, Ordering::Relaxed);
        }
    }
}

fn wait(stop: &AtomicBool, total: Duration) {
    let until = Instant::now() + total;
    while !stop.load(Ordering::Relaxed) && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(50));
    }
}
