//! Rhubarb Lip Sync's command line, answered by Mouthpiece: the `rhubarb` executable and
//! `mouthpiece rhubarb`.
//!
//! Integrations (Blender, After Effects, Godot, Spine, OpenToonz, Moho users' scripts) run
//! Rhubarb Lip Sync 1.14's executable with its options, read the cue file it writes and,
//! with `--machineReadable`, parse the JSON lines it writes to stderr. This module accepts
//! the same options, writes the same files (through the same writers as `mouthpiece sync`)
//! and the same stderr protocol, and exits as Rhubarb does: 0 on success (and for `--help`
//! and `--version`), 1 otherwise.

mod animate;
mod cli;
mod log;
mod shapes;

use std::ffi::OsString;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use cli::{Refusal, Request, Settings};
use log::{Entry, Logger, Style};

use crate::model_source::{describe_source, load_file_engine, load_phone_models};
use mouthpiece_sync::{read_script, Dialog, FileEngine};

/// The Rhubarb release whose command line this answers.
pub const RHUBARB_VERSION: &str = "1.14.0";

/// Names a lip-sync model file for the `rhubarb` executable to run instead of recognising
/// phones, where its command line has no place for one (integrations pass only Rhubarb's
/// options).
pub const MODEL_VARIABLE: &str = "MOUTHPIECE_MODEL";

/// The environment variable naming the phone model that recognises the phones and that
/// `--dialogFile` aligns with (default: the built-in ones).
pub const PHONE_MODEL_VARIABLE: &str = "MOUTHPIECE_PHONE_MODEL";

/// Who is answering, where Rhubarb names itself.
fn app() -> String {
    format!(
        "Mouthpiece {} (Rhubarb Lip Sync {RHUBARB_VERSION} command line)",
        env!("CARGO_PKG_VERSION")
    )
}

/// Runs Rhubarb's command line `args` (without the program name) to the end.
pub fn main(args: Vec<OsString>) -> ExitCode {
    let request = match cli::parse(args) {
        Ok(request) => request,
        Err(refusal) => return refuse(refusal),
    };
    match request {
        Request::Help => print_stdout(&cli::help_text(&app())),
        // Integrations look for `version X.Y.Z` (the Blender add-on: `version\s+\d+\.\d+\.\d+`);
        // Rhubarb's own line, then who is really answering.
        Request::Version => print_stdout(&format!(
            "\nRhubarb Lip Sync version {RHUBARB_VERSION} (Mouthpiece {})\n\n",
            env!("CARGO_PKG_VERSION")
        )),
        Request::LipSync(settings) => lip_sync(&settings),
    }
}

/// A command line Rhubarb refuses before it starts logging: plain text on stderr, even with
/// `--machineReadable`, as Rhubarb does.
fn refuse(refusal: Refusal) -> ExitCode {
    let (preamble, reason) = match refusal {
        Refusal::Syntax(detail) => (
            cli::syntax_error_text(&detail),
            "Invalid command line.".to_string(),
        ),
        Refusal::Value(reason) => (String::new(), reason),
    };
    eprintln!("{preamble}[Fatal] {}", Entry::failure(&reason).message);
    ExitCode::FAILURE
}

fn print_stdout(text: &str) -> ExitCode {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(_) => ExitCode::FAILURE,
    }
}

fn lip_sync(settings: &Settings) -> ExitCode {
    let style = if settings.quiet {
        Style::Quiet
    } else if settings.machine_readable {
        Style::MachineReadable
    } else {
        Style::Human
    };
    let mut log = Logger::new(style, settings.console_level, app());
    let input = settings.input.display().to_string();
    match run(settings, &input, &mut log) {
        Ok(()) => {
            log.log(Entry::success());
            ExitCode::SUCCESS
        }
        Err(reason) => {
            log.log(Entry::failure(&reason));
            ExitCode::FAILURE
        }
    }
}

/// Everything between the start entry and the success entry; `Err` is the failure's reason.
fn run(settings: &Settings, input: &str, log: &mut Logger) -> Result<(), String> {
    if let Some(path) = &settings.log_file {
        let file = std::fs::File::create(path)
            .map_err(|e| format!("Cannot create log file {}: {e}.", path.display()))?;
        log.add_file(file, settings.log_level);
    }
    if settings.threads.is_some_and(|n| n < 1) {
        return Err("Thread count must be 1 or higher.".into());
    }
    let target = settings.target()?;
    log.log(Entry::start(input));
    log.debug(format!("Running as {}.", app()));
    let processing = |detail: String| format!("Error processing file {input}.\n{detail}");
    let model_path = std::env::var_os(MODEL_VARIABLE).map(PathBuf::from);
    let phone_model_paths: Vec<PathBuf> = std::env::var_os(PHONE_MODEL_VARIABLE)
        .map(PathBuf::from)
        .into_iter()
        .collect();
    let engine = load_file_engine(model_path.as_deref(), false, &phone_model_paths)
        .map_err(|e| processing(format!("{e:#}")))?;
    log.info(match &engine {
        FileEngine::Recognition(_) => format!(
            "Recognizer {}: Mouthpiece recognises the phones with its {} phone model and \
             animates them by its rules.",
            settings.recognizer,
            describe_source(phone_model_paths.first().map(PathBuf::as_path))
        ),
        FileEngine::Visemes(_) => format!(
            "Recognizer {}: the mouths come from the {} lip-sync model, which reads them from \
             the audio.",
            settings.recognizer,
            describe_source(model_path.as_deref())
        ),
    });
    let script = match &settings.dialog_file {
        Some(path) => Some(read_script(path).map_err(|e| processing(format!("{e:#}")))?),
        None => None,
    };
    let script_phones = match (&script, &engine) {
        (Some(_), FileEngine::Visemes(_)) => match load_phone_models(&phone_model_paths) {
            Ok(models) => Some(models),
            // A client that passes a script must still get its mouths.
            Err(e) => {
                log.warn(format!(
                    "The dialog file is not used: {e:#}; the mouths come from the audio alone."
                ));
                None
            }
        },
        _ => None,
    };
    let phone_models = match &engine {
        FileEngine::Recognition(recogniser) => Some(recogniser.phone_models.as_slice()),
        FileEngine::Visemes(_) => script_phones.as_deref(),
    };
    let dialog = phone_models
        .zip(script.as_ref())
        .map(|(phone_models, script)| Dialog {
            script,
            phone_models,
        });
    log.info("Starting animation.");
    let bytes = animate::animate(settings, target, &engine, dialog, log).map_err(&processing)?;
    log.info("Done animating.");
    match &settings.output {
        Some(path) => std::fs::write(path, &bytes)
            .map_err(|e| processing(format!("Cannot write {}: {e}.", path.display())))?,
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(&bytes)
                .and_then(|()| out.flush())
                .map_err(|e| processing(format!("Cannot write to standard output: {e}.")))?;
        }
    }
    log.info("Done exporting.");
    Ok(())
}
