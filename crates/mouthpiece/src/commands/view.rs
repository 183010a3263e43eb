//! `mouthpiece view AUDIO CUES...`: compare cue files by eye and ear in a browser.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::Args;
use mouthpiece_core::VisemeSet;
use mouthpiece_live::view::{self, ViewOptions};

#[derive(Args)]
pub struct ViewArgs {
    /// The audio the cue files were made from.
    audio: PathBuf,
    /// Cue files (any format `sync` writes), one character each.
    #[arg(required = true)]
    cues: Vec<PathBuf>,
    /// Address to serve the page on (loopback only: the page has no access token).
    #[arg(long, default_value = "127.0.0.1:7890")]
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
        bail!(
            "view serves your audio and cue files without an access token, so it listens on \
             loopback addresses only (127.0.0.1, [::1]), not {}",
            args.serve
        );
    }
    view::run(&ViewOptions {
        audio: args.audio,
        cues: args.cues,
        addr: args.serve,
        set: args.set,
        mouths: args.mouths,
    })?;
    Ok(ExitCode::SUCCESS)
}
