//! One file through the engine into a cue file, reporting progress as it goes.

use std::path::Path;
use std::time::{Duration, Instant};

use mouthpiece_core::fps::supported_fps_list;
use mouthpiece_core::{
    sync_samples, EngineConfig, EngineError, Fps, LipSync, Model, Viseme, VisemeEvent,
};
use mouthpiece_io::audio::stream_audio;
use mouthpiece_io::cues::{write_cues, CueFormat, CueTrack, WriteOptions};
use mouthpiece_sync::{
    sync_recognised, sync_transcript_recognised, sync_transcript_with, warnings, Decoded, Dialog,
    FileEngine, Recogniser, SyncError, SyncOptions,
};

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
    engine: &FileEngine,
    log: &mut Logger,
) -> Result<EngineConfig, String> {
    let config = |fps| EngineConfig {
        fps,
        input_rate: mouthpiece_io::audio::TARGET_RATE,
    };
    if settings.format == CueFormat::Dat && dat_fps != Fps::from(24) {
        match engine.check_runnable(config(dat_fps)) {
            Err(EngineError::Fps(fps)) => log.warn(format!(
                "the engine animates at {} fps; the {fps} fps DAT frames are taken from a 24 \
                 fps animation",
                supported_fps_list()
            )),
            checked => return checked.map(|()| config(dat_fps)).map_err(|e| e.to_string()),
        }
    }
    let config = config(Fps::from(24));
    engine.check_runnable(config).map_err(|e| e.to_string())?;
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

/// The frames of phone recognition ([`sync_recognised`]), which reads the whole file, then
/// reports.
fn recognised_frames(
    recogniser: &Recogniser,
    config: EngineConfig,
    decoded: &Decoded,
    log: &mut Logger,
    pace: Option<Instant>,
) -> Result<Vec<Viseme>, String> {
    let options = SyncOptions {
        fps: config.fps,
        ..SyncOptions::default()
    };
    let recognised = sync_recognised(recogniser, decoded, &options).map_err(|e| e.to_string())?;
    (1..100).for_each(|percent| report(log, percent, pace));
    Ok(recognised.frames)
}

/// Transcript mode's frames: with recognition ([`sync_transcript_recognised`]) the phone
/// models' one pass serves the script and the stretches that fall back; with a lip-sync model
/// ([`sync_transcript_with`]) it runs only over those stretches, and progress rises with the
/// alignment and with each of them.
fn transcript_frames(
    settings: &Settings,
    engine: &FileEngine,
    config: EngineConfig,
    dialog: Dialog<'_>,
    decoded: &Decoded,
    log: &mut Logger,
    pace: Option<Instant>,
) -> Result<Vec<Viseme>, String> {
    let input = settings.input.display().to_string();
    let options = SyncOptions {
        fps: config.fps,
        ..SyncOptions::default()
    };
    let mut reported = 0;
    // Each whole percent below 100 once, in order (100 is reported when the file is written).
    let mut progress = |share: f64| {
        let percent = ((share * 99.0) as u32).min(99);
        for p in reported + 1..=percent {
            report(log, p, pace);
        }
        reported = reported.max(percent);
    };
    let transcribed = match engine {
        FileEngine::Recognition(recogniser) => {
            let transcribed =
                sync_transcript_recognised(recogniser, dialog.script, decoded, &options);
            progress(1.0);
            transcribed
        }
        FileEngine::Visemes(model) => {
            let audio_only = |range: std::ops::Range<usize>| -> Result<Vec<Viseme>, SyncError> {
                let events = sync_samples(model, config, &decoded.samples[range])?;
                Ok(events.iter().map(|e| e.viseme).collect())
            };
            sync_transcript_with(dialog, decoded, &options, progress, audio_only)
        }
    }
    .map_err(|e| e.to_string())?;
    let dialog_file = settings.dialog_file.as_deref().unwrap_or(Path::new(""));
    for warning in warnings(
        &transcribed.alignment,
        &dialog_file.display().to_string(),
        &input,
    ) {
        log.warn(warning);
    }
    Ok(transcribed.frames)
}

/// Lip-syncs `settings.input` and returns the cue file's bytes. `Err` is the reason, in a
/// sentence that names the file.
pub fn animate(
    settings: &Settings,
    target: Target,
    engine: &FileEngine,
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
    let config = engine_config(settings, target.dat_fps, engine, log)?;
    let shapes = target.shapes;
    let fps = config.fps;
    let dialog = match (dialog, fps.as_whole()) {
        (Some(_), None) => {
            log.warn(format!(
                "transcript mode animates whole frame rates only: the {fps} fps animation is \
                 made from the audio alone"
            ));
            None
        }
        (dialog, _) => dialog,
    };
    let decoded = Decoded {
        audio,
        samples,
        sound_file: settings.input.display().to_string(),
    };
    let frames = match (dialog, engine) {
        (Some(dialog), _) => {
            transcript_frames(settings, engine, config, dialog, &decoded, log, pace)?
        }
        (None, FileEngine::Recognition(recogniser)) => {
            recognised_frames(recogniser, config, &decoded, log, pace)?
        }
        (None, FileEngine::Visemes(model)) => {
            animate_frames(model, config, &decoded.samples, log, pace)?
        }
    };
    report(log, 100, pace);
    let starts = if decoded.audio.silent {
        vec![(0.0, shapes.rest())]
    } else {
        mouthpiece_sync::frame_cue_starts(&frames, fps, |v| shapes.shape(v))
    };
    let track = CueTrack::from_starts(
        sound_file(&settings.input),
        decoded.audio.duration_s,
        starts,
    );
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
