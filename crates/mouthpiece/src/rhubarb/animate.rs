//! One file through the engine into a cue file, reporting progress as it goes.

use std::path::Path;
use std::time::{Duration, Instant};

use mouthpiece_align::Script;
use mouthpiece_core::fps::supported_fps_list;
use mouthpiece_core::{
    check_runnable, sync_samples, EngineConfig, EngineError, Fps, LipSync, Model, Viseme,
    VisemeEvent,
};
use mouthpiece_io::audio::stream_audio;
use mouthpiece_io::cues::{write_cues, CueFormat, CueTrack, WriteOptions};

use super::cli::{Settings, Target};
use super::log::Logger;

/// Clients poll the machine-readable progress about ten times a second and expect to see it
/// move (the Blender add-on counts more than two updates, and its cancel test expects the
/// process still running after four): a clip the engine finishes in milliseconds spreads its
/// progress entries over this long. Rhubarb itself takes longer than this on a short clip.
const MIN_REPORTED_SPAN: Duration = Duration::from_millis(1500);

/// The engine at the DAT frame rate when writing DAT (as `mouthpiece sync --fps` does), if it
/// runs at that rate; otherwise at 24 fps, which is what the other formats get.
fn engine_config(
    settings: &Settings,
    dat_fps: Fps,
    model: &Model,
    log: &mut Logger,
) -> Result<EngineConfig, String> {
    let config = |fps| EngineConfig {
        fps,
        input_rate: mouthpiece_io::audio::TARGET_RATE,
    };
    if settings.format == CueFormat::Dat && dat_fps != Fps::from(24) {
        match check_runnable(model, config(dat_fps)) {
            Err(EngineError::Fps(fps)) => log.warn(format!(
                "the engine animates at {} fps; the {fps} fps DAT frames are taken from a 24 \
                 fps animation",
                supported_fps_list()
            )),
            checked => return checked.map(|()| config(dat_fps)).map_err(|e| e.to_string()),
        }
    }
    let config = config(Fps::from(24));
    check_runnable(model, config).map_err(|e| e.to_string())?;
    Ok(config)
}

/// The viseme of every output frame, with progress: a live model streams the audio in
/// hundredths so that each whole percent is reported as it is reached; an offline model reads
/// it whole, then reports.
fn animate_frames(
    model: &Model,
    config: EngineConfig,
    samples: &[f32],
    log: &mut Logger,
    pace: Option<Instant>,
) -> Result<Vec<Viseme>, String> {
    if model.is_offline() {
        let events = sync_samples(model, config, samples).map_err(|e| e.to_string())?;
        (1..100).for_each(|percent| report(log, percent, pace));
        return Ok(events.iter().map(|e| e.viseme).collect());
    }
    let mut engine = LipSync::new(model, config).map_err(|e| e.to_string())?;
    let mut frames = Vec::new();
    let mut on_event = |event: &VisemeEvent<'_>| frames.push(event.viseme);
    let total = samples.len();
    for percent in 1..=100usize {
        let from = total * (percent - 1) / 100;
        let to = total * percent / 100;
        engine.push(&samples[from..to], &mut on_event);
        if percent < 100 {
            report(log, percent as u32, pace);
        }
    }
    engine.finish(&mut on_event);
    Ok(frames)
}

/// The phone model and the script of transcript mode (`--dialogFile`).
pub type Dialog<'a> = (&'a Model, &'a Script);

/// Lip-syncs `settings.input` and returns the cue file's bytes. `Err` is the reason, in a
/// sentence that names the file.
pub fn animate(
    settings: &Settings,
    target: Target,
    model: &Model,
    dialog: Option<Dialog<'_>>,
    log: &mut Logger,
) -> Result<Vec<u8>, String> {
    let started = Instant::now();
    let pace = settings.machine_readable.then_some(started);
    // Decoded whole first: progress is a share of the samples, so their number must be known.
    let mut samples = Vec::new();
    let audio = stream_audio(&settings.input, |block| samples.extend_from_slice(block))
        .map_err(|e| e.to_string())?;
    if audio.incomplete {
        return Err(format!(
            "{}; the file is truncated or damaged and would give an animation that ends early",
            audio.warnings.join("; ")
        ));
    }
    for warning in &audio.warnings {
        log.warn(warning.clone());
    }
    report(log, 0, pace);
    let config = engine_config(settings, target.dat_fps, model, log)?;
    let shapes = target.shapes;
    let fps = config.fps;
    let mut frames = animate_frames(model, config, &samples, log, pace)?;
    let dialog = match (dialog, fps.as_whole()) {
        (Some(_), None) => {
            log.warn(format!(
                "transcript mode animates whole frame rates only: the {fps} fps animation is \
                 made from the audio alone"
            ));
            None
        }
        (dialog, whole) => dialog.zip(whole),
    };
    if let Some(((phone_model, script), whole)) = dialog {
        let alignment =
            crate::transcript::align_samples(phone_model, script, &samples).map_err(|e| {
                format!(
                    "{}: transcript mode failed: {e:#}",
                    settings.input.display()
                )
            })?;
        let dialog_file = settings.dialog_file.as_deref().unwrap_or(Path::new(""));
        let input = settings.input.display().to_string();
        for warning in crate::transcript::warnings(&alignment, dialog_file, &input) {
            log.warn(warning);
        }
        frames = alignment.visemes(&frames, whole);
    }
    report(log, 100, pace);
    let starts = if audio.silent {
        vec![(0.0, shapes.rest())]
    } else {
        mouthpiece_sync::frame_cue_starts(&frames, fps, |v| shapes.shape(v))
    };
    let track = CueTrack::from_starts(sound_file(&settings.input), audio.duration_s, starts);
    write(&track, settings, target)
}

/// Reports `percent`, first waiting for its share of [`MIN_REPORTED_SPAN`] when paced.
fn report(log: &mut Logger, percent: u32, pace: Option<Instant>) {
    if let Some(started) = pace {
        let due = started + MIN_REPORTED_SPAN * percent / 100;
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    log.progress(percent);
}

/// Rhubarb writes the input's absolute path into JSON and XML metadata.
fn sound_file(input: &Path) -> String {
    std::path::absolute(input)
        .unwrap_or_else(|_| input.to_path_buf())
        .display()
        .to_string()
}

fn write(track: &CueTrack, settings: &Settings, target: Target) -> Result<Vec<u8>, String> {
    let options = WriteOptions {
        dat_fps: target.dat_fps,
        dat_preston_blair: settings.dat_preston_blair,
        rest_shape: target.shapes.rest(),
    };
    let mut bytes = Vec::new();
    write_cues(track, settings.format, &options, &mut bytes).map_err(|e| e.to_string())?;
    Ok(bytes)
}
