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

use anyhow::{anyhow, bail, Context, Result};
use cpal::traits::{DeviceTrait, HostTrait, StreamTrait};
use cpal::{ErrorKind, FromSample, SampleFormat, SizedSample};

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

/// One input device, for `mouthpiece devices`.
#[derive(Debug, Clone)]
pub struct DeviceInfo {
    pub name: String,
    /// The host's stable identifier (`alsa:hw:0,0`), also accepted by `--device`.
    pub id: Option<String>,
    pub default_rate: Option<u32>,
    pub channels: Option<u16>,
    pub sample_format: Option<String>,
    pub is_default: bool,
}

/// The input devices of the default host.
pub fn list_input_devices() -> Result<Vec<DeviceInfo>> {
    let host = cpal::default_host();
    let default_name = host.default_input_device().map(|d| d.to_string());
    let devices = host
        .input_devices()
        .map_err(|e| anyhow!("cannot list audio input devices: {e}"))?;
    Ok(devices
        .map(|d| {
            let config = d.default_input_config().ok();
            let name = d.to_string();
            DeviceInfo {
                id: d.id().ok().map(|id| id.to_string()),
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
fn find_device(host: &cpal::Host, wanted: Option<&str>) -> Result<cpal::Device> {
    let Some(wanted) = wanted else {
        return host
            .default_input_device()
            .ok_or_else(|| anyhow!("there is no default audio input device"));
    };
    let devices: Vec<cpal::Device> = host
        .input_devices()
        .map_err(|e| anyhow!("cannot list audio input devices: {e}"))?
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
        [] => {
            let names: Vec<String> = devices.iter().map(|d| d.to_string()).collect();
            bail!(
                "no input device matches {wanted:?} (available: {})",
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            )
        }
        many => bail!(
            "{} input devices match {wanted:?}; give more of the name",
            many.len()
        ),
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

fn open(
    opts: &CaptureOptions,
    segments: &Sender<Segment>,
    stats: &Arc<InputStats>,
) -> Result<OpenStream> {
    let host = cpal::default_host();
    let device = find_device(&host, opts.device.as_deref())?;
    let name = device.to_string();
    let supported = choose_config(&device, opts)
        .map_err(|e| anyhow!("{name}: no usable input configuration: {e}"))?;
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
        .map_err(|e| anyhow!("cannot open {name}: {e}"))?;
    stream
        .play()
        .map_err(|e| anyhow!("cannot start {name}: {e}"))?;
    segments.send(reader).ok().context("the engine stopped")?;
    eprintln!(
        "input: {name} ({} Hz, {} channel{}, {})",
        config.sample_rate,
        config.channels,
        if config.channels == 1 { "" } else { "s" },
        supported.sample_format()
    );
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
            while !stop.load(Ordering::Relaxed) {
                match open(&opts, &segments, &status.input) {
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
                    Err(e) => report(&status, format!("{e:#}")),
                }
                wait(&stop, RETRY);
            }
        })
        .context("cannot start the capture thread")
}

fn report(status: &Status, problem: String) {
    let note = format!("{problem}; retrying every {} s", RETRY.as_secs());
    eprintln!("\ninput: {note}");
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
