//! `mouthpiece`: real-time lip sync for live 2D animation. The commands are thin layers over
//! `mouthpiece-core` (the engine) and `mouthpiece-io` (files).

mod address;
mod commands;
mod exit;
mod fps;
mod progress;
mod train_progress;

use mouthpiece::model_source;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Real-time lip sync for live 2D animation.
#[derive(Parser)]
#[command(name = "mouthpiece", version, about, long_about = None, after_help = exit::HELP)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Lip-sync audio files into cue files (Rhubarb Lip Sync formats).
    Sync(commands::sync::SyncArgs),
    /// Show a model's metadata, viseme set and latency.
    Info(commands::info::InfoArgs),
    /// Score a model (and other systems' cue files) against a labelled corpus.
    Eval(commands::eval::EvalArgs),
    /// Live lip sync: microphone (or a file) in; status line, JSON, OBS page, VTube Studio, OSC out.
    Live(commands::live::LiveArgs),
    /// List the audio input devices `live --device` can use.
    Devices(commands::devices::DevicesArgs),
    /// Compare cue files side by side in a browser, with the audio.
    View(commands::view::ViewArgs),
    /// Train a model from labelled audio (forced-aligned phones or viseme tracks).
    Train(commands::train::TrainArgs),
    /// Carry reference viseme tracks onto other recordings of the same sentence (DTW).
    Augment(commands::augment::AugmentArgs),
    /// Label unlabelled recordings with the phones a phone model reads in them (for training).
    Label(commands::label::LabelArgs),
    /// Draw a line or bar chart (PNG) from a TSV of series, x, y and optional error bars.
    Plot(commands::plot::PlotArgs),
    /// Answer Rhubarb Lip Sync 1.14's command line, as the `rhubarb` executable does.
    Rhubarb(commands::rhubarb::RhubarbArgs),
}

/// The exit codes are those of [`exit`].
fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Sync(args) => commands::sync::run(args),
        Command::Info(args) => commands::info::run(args),
        Command::Eval(args) => commands::eval::run(args),
        Command::Live(args) => commands::live::run(args),
        Command::Devices(args) => commands::devices::run(args),
        Command::View(args) => commands::view::run(args),
        Command::Train(args) => commands::train::run(args),
        Command::Augment(args) => commands::augment::run(args),
        Command::Label(args) => commands::label::run(args),
        Command::Plot(args) => commands::plot::run(args),
        Command::Rhubarb(args) => commands::rhubarb::run(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {}", exit::message(&err));
            exit::code_of(&err)
        }
    }
}
