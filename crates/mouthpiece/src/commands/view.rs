//! `mouthpiece view AUDIO CUES...`: compare cue files by eye and ear in a browser.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;
use mouthpiece_core::VisemeSet;
use mouthpiece_live::outputs::server::DEFAULT_ADDR;
use mouthpiece_live::view::{self, ViewOptions};
use mouthpiece_live::Notes;

use crate::address::parse_serve_addr;
use crate::exit::usage;

#[derive(Args)]
#[command(after_help = crate::help!(
    "mouthpiece view talk.wav ours.tsv rhubarb.json    compare two tracks with the audio",
    "mouthpiece view talk.wav a.tsv --serve 7891       on another port"
))]
pub struct ViewArgs {
    /// The audio the cue files were made from.
    audio: PathBuf,
    /// Cue files (any format `sync` writes), one character each.
    #[arg(required = true)]
    cues: Vec<PathBuf>,
    /// Address to serve the page on: PORT, HOST or HOST:PORT (loopback only: the page has no
    /// access token).
    #[arg(long, default_value = DEFAULT_ADDR, value_parser = parse_serve_addr)]
    serve: SocketAddr,
    /// Chart of letter-named cue files: rhubarb (default) or toonboom.
    #[arg(long)]
    set: Option<VisemeSet>,
    /// A folder of your own mouth images to show instead of the drawn character.
    #[arg(long, value_name = "DIR")]
    mouths: Option<PathBuf>,
}

pub fn run(args: ViewArgs) -> Result<ExitCode> {
    // The page serves the user's audio and cue files and, unlike `live --serve`, has no access
    // token: nothing beyond this machine may reach it.
    if !args.serve.ip().is_loopback() {
        return Err(usage(format!(
            "view serves your audio and cue files without an access token, so it listens on \
             loopback addresses only (127.0.0.1, [::1]), not {}",
            args.serve
        )));
    }
    view::run(&ViewOptions {
        audio: args.audio,
        cues: args.cues,
        addr: args.serve,
        set: args.set,
        mouths: args.mouths,
        notes: Notes::new(|note| eprintln!("{note}")),
    })?;
    Ok(ExitCode::SUCCESS)
}
