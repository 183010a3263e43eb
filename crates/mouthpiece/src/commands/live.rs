//! `mouthpiece live`: microphone (or a file played in real time) in; status line, JSON, the OBS
//! page and WebSocket, VTube Studio and OSC out. See `docs/live.md`.

use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Args;
use mouthpiece_live::capture::CaptureOptions;
use mouthpiece_live::outputs::access::Origin;
use mouthpiece_live::outputs::osc::{OscAddresses, OscTarget};
use mouthpiece_live::outputs::server::{ServeOptions, DEFAULT_ADDR};
use mouthpiece_live::outputs::vts::{self, VtsOptions};
use mouthpiece_live::{Input, LiveOptions, Notes, Playback};

use mouthpiece_core::Viseme;
use mouthpiece_live::web::IMAGE_TYPES;

use crate::address::parse_serve_addr;
use crate::commands::decision::DecisionArgs;
use crate::model_source::load_model;

#[derive(Args)]
#[command(after_help = crate::help!(
    "mouthpiece live --serve                     default microphone -> http://127.0.0.1:7890/ (OBS)",
    "mouthpiece live --device USB --vts          drive VTube Studio's mouth parameters",
    "mouthpiece live --input talk.wav --json     a file through the same path, JSON on stdout"
))]
pub struct LiveArgs {
    /// Capture device (exact name, or a unique part of it; see `mouthpiece devices`).
    #[arg(long, conflicts_with = "input")]
    device: Option<String>,
    /// Open the device at its default rate even when it offers 16 kHz (the model's rate, which
    /// spares the resampler's delay).
    #[arg(long, conflicts_with = "input")]
    native_rate: bool,
    /// Ask the device for callbacks of this many frames (smaller means less buffering latency).
    #[arg(long, conflicts_with = "input", value_name = "FRAMES")]
    buffer_frames: Option<u32>,
    /// Play an audio file through the live path instead of capturing (paced in real time).
    #[arg(long, short = 'i')]
    input: Option<PathBuf>,
    /// With --input: play as fast as the engine goes instead of in real time.
    #[arg(long, requires = "input")]
    fast: bool,
    /// With --input: the block ("callback buffer") size in milliseconds.
    #[arg(long, default_value_t = 10, requires = "input")]
    block_ms: u64,
    /// Output frame rate: 12, 24, 25, 30, 50 or 60.
    #[arg(long, default_value = "24", value_parser = crate::fps::parse_whole_fps)]
    fps: u32,
    /// Model file (default: the built-in model).
    #[arg(long, short = 'm')]
    model: Option<PathBuf>,
    #[command(flatten)]
    decision: DecisionArgs,
    /// Print one JSON object per viseme event on stdout (schema in docs/live.md).
    #[arg(long)]
    json: bool,
    /// Serve the OBS page and the /ws event stream at PORT, HOST or HOST:PORT (default
    /// 127.0.0.1:7890).
    #[arg(long, num_args = 0..=1, default_missing_value = DEFAULT_ADDR, value_name = "ADDR",
          value_parser = parse_serve_addr)]
    serve: Option<SocketAddr>,
    /// With --serve: the access token clients must give (`?token=TOKEN` in the URL, or the header
    /// `Authorization: Bearer TOKEN`); needed to serve on anything but loopback. Default:
    /// $MOUTHPIECE_TOKEN (which, unlike this option, other users cannot see in `ps`).
    #[arg(long, requires = "serve", value_name = "TOKEN")]
    token: Option<String>,
    /// With --serve: let pages from this origin use the server too (e.g. http://studio.lan:8000);
    /// repeat for several. The server's own pages are always allowed.
    #[arg(long = "allow-origin", requires = "serve", value_name = "URL")]
    allow_origins: Vec<Origin>,
    #[arg(long, requires = "serve", value_name = "DIR", help = mouths_help())]
    mouths: Option<PathBuf>,
    /// With --serve: start the input only when the first WebSocket client connects.
    #[arg(long, requires = "serve")]
    wait_client: bool,
    /// Test mode: pages report what they displayed; reports are written to DIR.
    #[arg(long, hide = true, requires = "serve", value_name = "DIR")]
    debug_reports: Option<PathBuf>,
    /// Drive VTube Studio as a plugin (default URL ws://localhost:8001).
    #[arg(long, num_args = 0..=1, default_missing_value = vts::DEFAULT_URL, value_name = "URL")]
    vts: Option<String>,
    /// Where the VTube Studio token is kept (default: in your config folder).
    #[arg(long, requires = "vts", value_name = "FILE")]
    vts_token_file: Option<PathBuf>,
    /// Tell VTube Studio the face is found while Mouthpiece sends (for setups without a tracker).
    #[arg(long, requires = "vts")]
    vts_face_found: bool,
    /// Send OSC over UDP: [mouthpiece|vmc|vrchat=]HOST:PORT, or just vmc / vrchat for their
    /// usual ports (127.0.0.1:39539, 127.0.0.1:9000). Repeat for several targets.
    #[arg(long, value_name = "TARGET")]
    osc: Vec<OscTarget>,
    /// Address prefix of the mouthpiece OSC messages.
    #[arg(long, default_value = "/mouthpiece")]
    osc_prefix: String,
    /// Prefix of the VRChat avatar parameters (…Viseme, …Open, …Form).
    #[arg(long, default_value = "/avatar/parameters/Mouthpiece")]
    vrchat_prefix: String,
    /// The VMC blend-shape names for the vowels A, I, U, E, O, comma-separated.
    #[arg(long, default_value = "A,I,U,E,O", value_name = "A,I,U,E,O")]
    vmc_shapes: String,
    /// Measure latency end to end (with a built-in WebSocket client) and print the figures.
    #[arg(long)]
    bench: bool,
    /// No status line and no summary.
    #[arg(short, long)]
    quiet: bool,
}

pub fn run(args: LiveArgs) -> Result<ExitCode> {
    let serve = serve_options(&args)?;
    // Refused settings are usage errors: say so before loading anything.
    if let Some(Err(e)) = serve.as_ref().map(ServeOptions::check) {
        eprintln!("error: {e:#}");
        return Ok(ExitCode::from(2));
    }
    let model = Arc::new(args.decision.apply(load_model(args.model.as_deref())?)?);
    let mut opts = options(&args)?;
    opts.serve = serve;
    let report = mouthpiece_live::run(model, opts)?;
    if args.bench {
        print!("{report}");
        std::io::stdout().flush()?;
    } else if !args.quiet {
        eprint!("\n{report}");
    }
    Ok(ExitCode::SUCCESS)
}

fn options(args: &LiveArgs) -> Result<LiveOptions> {
    let input = match &args.input {
        Some(path) => Input::File {
            path: path.clone(),
            playback: Playback {
                realtime: !args.fast,
                block: Duration::from_millis(args.block_ms.max(1)),
            },
        },
        None => Input::Device(CaptureOptions {
            device: args.device.clone(),
            native_rate: args.native_rate,
            buffer_frames: args.buffer_frames,
        }),
    };
    let mut opts = LiveOptions::new(input);
    opts.fps = args.fps;
    opts.status_line = !args.quiet;
    opts.json = args
        .json
        .then(|| Box::new(std::io::stdout()) as Box<dyn Write + Send>);
    opts.wait_for_client = args.wait_client;
    opts.vts = args
        .vts
        .as_ref()
        .map(|url| vts_options(args, url))
        .transpose()?;
    opts.osc = args.osc.clone();
    opts.osc_addresses = osc_addresses(args)?;
    opts.bench = args.bench;
    opts.handle_ctrl_c = true;
    // Each note on a line of its own, off the status line (which returns with `\r`).
    let status_line = opts.status_line;
    opts.notes = Notes::new(move |note| match status_line {
        true => eprintln!("\n{note}"),
        false => eprintln!("{note}"),
    });
    Ok(opts)
}

fn serve_options(args: &LiveArgs) -> Result<Option<ServeOptions>> {
    let Some(addr) = args.serve else {
        return Ok(None);
    };
    let mut serve = ServeOptions::new(addr);
    serve.mouths = args.mouths.clone();
    serve.debug_reports = args.debug_reports.clone();
    serve.token = match &args.token {
        Some(t) => Some(t.clone()),
        None => env_token()?,
    };
    serve.allow_origins = args.allow_origins.clone();
    Ok(Some(serve))
}

/// `MOUTHPIECE_TOKEN`, when set and not empty.
fn env_token() -> Result<Option<String>> {
    match std::env::var("MOUTHPIECE_TOKEN") {
        Ok(t) if !t.is_empty() => Ok(Some(t)),
        Ok(_) | Err(std::env::VarError::NotPresent) => Ok(None),
        Err(std::env::VarError::NotUnicode(_)) => {
            anyhow::bail!("MOUTHPIECE_TOKEN is not valid UTF-8")
        }
    }
}

fn vts_options(args: &LiveArgs, url: &str) -> Result<VtsOptions> {
    let token_file = match &args.vts_token_file {
        Some(p) => p.clone(),
        None => vts::default_token_file()
            .context("no config folder to keep the VTube Studio token in; pass --vts-token-file")?,
    };
    Ok(VtsOptions {
        url: url.to_string(),
        token_file,
        face_found: args.vts_face_found,
    })
}

fn osc_addresses(args: &LiveArgs) -> Result<OscAddresses> {
    let shapes: Vec<String> = args
        .vmc_shapes
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let vmc_shapes: [String; 5] = shapes
        .try_into()
        .map_err(|_| anyhow::anyhow!("--vmc-shapes needs exactly five names (A,I,U,E,O)"))?;
    Ok(OscAddresses {
        mouthpiece: args.osc_prefix.trim_end_matches('/').to_string(),
        vrchat: args.vrchat_prefix.clone(),
        vmc_shapes,
    })
}

/// `--mouths`' help, from the lists the server matches files against: visemes and image types.
fn mouths_help() -> String {
    let visemes: Vec<&str> = Viseme::ALL.iter().map(|v| v.name()).collect();
    let types: Vec<String> = IMAGE_TYPES
        .iter()
        .map(|(ext, _)| format!(".{ext}"))
        .collect();
    format!(
        "With --serve: a folder of your own mouth images, one per viseme ({}), as {} files \
         (`W-Oo.png`, `w_oo.svg`; case, dashes and underscores do not matter)",
        visemes.join(", "),
        types.join(", ")
    )
}
