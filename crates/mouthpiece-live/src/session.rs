//! A live session: one input, the engine thread, and any combination of outputs.

use std::fmt;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mouthpiece_core::fps::SUPPORTED_FPS;
use mouthpiece_core::Model;
use tokio::runtime::Runtime;
use tokio::sync::broadcast;

use crate::capture::{self, CaptureOptions};
use crate::error::{LiveError, Result};
use crate::event::{Hub, HUB_CAPACITY};
use crate::file_source::{self, FileSource, Playback};
use crate::latency::LatencySummary;
use crate::notes::Notes;
use crate::outputs::json::JsonSink;
use crate::outputs::osc::{OscAddresses, OscTarget};
use crate::outputs::server::{self, ServeOptions, Server, StreamInfo};
use crate::outputs::vts::VtsOptions;
use crate::outputs::{json, osc, terminal, vts};
use crate::probe;
use crate::ring::InputStats;
use crate::runner::{self, EngineOptions, EngineSummary};
use crate::status::Status;

/// Where the audio comes from.
#[derive(Debug, Clone)]
pub enum Input {
    /// A capture device.
    Device(CaptureOptions),
    /// A file played through the same path.
    File {
        /// The file.
        path: PathBuf,
        /// How it is played.
        playback: Playback,
    },
}

/// Everything `mouthpiece live` can be asked to do.
pub struct LiveOptions {
    /// Where the audio comes from.
    pub input: Input,
    /// Output frames per second.
    pub fps: u32,
    /// Show the status line on stderr.
    pub status_line: bool,
    /// `--json`: where the JSON lines go.
    pub json: Option<JsonSink>,
    /// `--serve`: the OBS page and WebSocket.
    pub serve: Option<ServeOptions>,
    /// Start the input only once a WebSocket client is connected.
    pub wait_for_client: bool,
    /// `--vts`: drive VTube Studio.
    pub vts: Option<VtsOptions>,
    /// `--osc`: where OSC goes.
    pub osc: Vec<OscTarget>,
    /// OSC address names.
    pub osc_addresses: OscAddresses,
    /// Measure latency at the WebSocket with a built-in client (starting a server if needed).
    pub bench: bool,
    /// Called once everything listens, with the server's address.
    pub on_ready: Option<Box<dyn FnOnce(Option<SocketAddr>) + Send>>,
    /// Set to stop the session (Ctrl-C sets it too when `handle_ctrl_c`).
    pub stop: Arc<AtomicBool>,
    /// Stop on Ctrl-C (a second one exits at once).
    pub handle_ctrl_c: bool,
    /// Where warnings and changes of state go (dropped by default).
    pub notes: Notes,
}

impl LiveOptions {
    /// A session on `input` with no outputs.
    pub fn new(input: Input) -> Self {
        LiveOptions {
            input,
            fps: 24,
            status_line: false,
            json: None,
            serve: None,
            wait_for_client: false,
            vts: None,
            osc: vec![],
            osc_addresses: OscAddresses::default(),
            bench: false,
            on_ready: None,
            stop: Arc::new(AtomicBool::new(false)),
            handle_ctrl_c: false,
            notes: Notes::default(),
        }
    }
}

/// What happened, for the summary printed at the end.
#[derive(Debug, Clone)]
pub struct LiveReport {
    /// What the engine did.
    pub engine: EngineSummary,
    /// Wall-clock duration of the session.
    pub wall: Duration,
    /// Frames dropped because the engine fell behind.
    pub overrun_frames: u64,
    /// The backend's own overruns.
    pub device_xruns: u64,
    /// Latency where events left the WebSocket (with a server and clients).
    pub ws: Option<LatencySummary>,
    /// Latency where the engine published events.
    pub emit: Option<LatencySummary>,
    /// Events the built-in benchmark client received.
    pub probe_events: Option<u64>,
}

impl fmt::Display for LiveReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let e = &self.engine;
        let wall = self.wall.as_secs_f64().max(1e-9);
        writeln!(
            f,
            "events:      {} frames for {:.2} s of audio in {:.2} s ({:.1}x real time; engine \
             busy {:.1}% of the audio's duration)",
            e.events,
            e.input_seconds,
            wall,
            e.input_seconds / wall,
            100.0 * e.processing.as_secs_f64() / e.input_seconds.max(1e-9)
        )?;
        writeln!(
            f,
            "input:       {} frames dropped (overruns), {} device xruns",
            self.overrun_frames, self.device_xruns
        )?;
        writeln!(
            f,
            "algorithmic: {:.1} ms (model lookahead)",
            e.algorithmic_ms
        )?;
        if let Some(ws) = &self.ws {
            writeln!(f, "latency, sample arrival -> out of the WebSocket: {ws}")?;
        }
        if let Some(emit) = &self.emit {
            writeln!(f, "latency, sample arrival -> engine output:        {emit}")?;
        }
        Ok(())
    }
}

/// Runs a session to its end: the end of the file, or `stop` (Ctrl-C) for a device.
pub fn run(model: Arc<Model>, mut opts: LiveOptions) -> Result<LiveReport> {
    check(&opts)?;
    match &opts.input {
        Input::Device(capture) => {
            capture::check_device(capture)?;
        }
        Input::File { path, .. } => file_source::check(path)?,
    }
    let rt = runtime()?;
    let stats = Arc::new(InputStats::default());
    let status = Arc::new(Status::with_notes(stats.clone(), opts.notes.clone()));
    let (hub, _) = broadcast::channel(HUB_CAPACITY);
    let info = StreamInfo {
        fps: opts.fps,
        algorithmic_ms: model.latency_ms(),
    };
    let server = start_server(&rt, &opts, info, &hub, &status)?;
    let outputs = start_outputs(&rt, &mut opts, &hub, server.as_ref(), &status)?;
    if let Some(ready) = opts.on_ready.take() {
        ready(server.as_ref().map(|s| s.addr));
    }
    if opts.handle_ctrl_c {
        rt.spawn(stop_on_ctrl_c(opts.stop.clone(), opts.notes.clone()));
    }
    let clients = opts.bench as usize + opts.wait_for_client as usize;
    if let (Some(s), true) = (&server, clients > 0) {
        if !opts.bench {
            opts.notes.status(format!(
                "waiting for a WebSocket client at ws://{}/ws …",
                s.addr
            ));
        }
        rt.block_on(wait_for_clients(s, clients, &opts.stop));
    }
    let term_stop = Arc::new(AtomicBool::new(false));
    let terminal = opts
        .status_line
        .then(|| terminal::spawn(status.clone(), term_stop.clone()))
        .transpose()?;
    let started = Instant::now();
    let engine = run_engine(model, &opts, hub, &status)?;
    let wall = started.elapsed();
    let probe_events = finish_outputs(&rt, server, outputs, &opts.notes);
    term_stop.store(true, Ordering::Relaxed);
    if let Some(t) = terminal {
        let _ = t.join();
    }
    Ok(LiveReport {
        engine,
        wall,
        overrun_frames: stats.overrun_frames.load(Ordering::Relaxed),
        device_xruns: stats.device_xruns.load(Ordering::Relaxed),
        ws: status.ws_latency.summary(),
        emit: status.emit_latency.summary(),
        probe_events,
    })
}

fn check(opts: &LiveOptions) -> Result<()> {
    let usage = |message: String| Err(LiveError::Usage(message));
    if !SUPPORTED_FPS.contains(&opts.fps.into()) {
        return usage(format!(
            "unsupported frame rate {} fps (supported: {})",
            opts.fps,
            mouthpiece_core::fps::supported_fps_list()
        ));
    }
    let fast = matches!(&opts.input, Input::File { playback, .. } if !playback.realtime);
    if opts.bench && fast {
        return usage("--bench measures latency in real time; drop --fast".into());
    }
    if opts.wait_for_client && opts.serve.is_none() {
        return usage("--wait-client needs --serve".into());
    }
    Ok(())
}

fn runtime() -> Result<Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("mouthpiece-io")
        .enable_all()
        .build()
        .map_err(LiveError::io("cannot start the async runtime"))
}

fn start_server(
    rt: &Runtime,
    opts: &LiveOptions,
    info: StreamInfo,
    hub: &Hub,
    status: &Arc<Status>,
) -> Result<Option<Server>> {
    let serve = opts.serve.clone().or_else(|| {
        opts.bench
            .then(|| ServeOptions::new(SocketAddr::from(([127, 0, 0, 1], 0))))
    });
    let Some(serve) = serve else {
        return Ok(None);
    };
    let server = rt.block_on(server::start(&serve, info, hub.downgrade(), status.clone()))?;
    if opts.serve.is_some() {
        opts.notes.status(format!(
            "serving the OBS page at http://{0}/ and events at ws://{0}/ws",
            server.addr
        ));
    }
    Ok(Some(server))
}

/// Handles of the running outputs.
struct Outputs {
    json: Option<std::thread::JoinHandle<u64>>,
    tasks: Vec<tokio::task::JoinHandle<Result<()>>>,
    probe: Option<tokio::task::JoinHandle<Result<u64>>>,
}

fn start_outputs(
    rt: &Runtime,
    opts: &mut LiveOptions,
    hub: &Hub,
    server: Option<&Server>,
    status: &Status,
) -> Result<Outputs> {
    let json = opts
        .json
        .take()
        .map(|sink| {
            json::spawn(
                hub.subscribe(),
                status.watch_note(),
                sink,
                opts.notes.clone(),
            )
        })
        .transpose()?;
    let mut tasks = vec![];
    if let Some(v) = opts.vts.clone() {
        tasks.push(rt.spawn(vts::run(v, hub.subscribe(), opts.notes.clone())));
    }
    if !opts.osc.is_empty() {
        let (targets, names) = (opts.osc.clone(), opts.osc_addresses.clone());
        tasks.push(rt.spawn(osc::run(
            targets,
            names,
            hub.subscribe(),
            opts.notes.clone(),
        )));
    }
    let probe = match (opts.bench, server) {
        (true, Some(s)) => Some(rt.spawn(probe::run(s.addr, s.token().map(str::to_owned)))),
        _ => None,
    };
    Ok(Outputs { json, tasks, probe })
}

/// The first Ctrl-C ends the session cleanly (clients get the end of the stream); a second one,
/// should that hang, exits at once.
async fn stop_on_ctrl_c(stop: Arc<AtomicBool>, notes: Notes) {
    while tokio::signal::ctrl_c().await.is_ok() {
        if stop.swap(true, Ordering::Relaxed) {
            notes.status("interrupted");
            std::process::exit(130);
        }
    }
}

async fn wait_for_clients(server: &Server, n: usize, stop: &AtomicBool) {
    let stopped = async {
        while !stop.load(Ordering::Relaxed) {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    };
    tokio::select! {
        _ = server.wait_for_clients(n) => {}
        _ = stopped => {}
    }
}

/// Starts the input and the engine and waits for the engine to finish.
fn run_engine(
    model: Arc<Model>,
    opts: &LiveOptions,
    hub: Hub,
    status: &Arc<Status>,
) -> Result<EngineSummary> {
    let (segments, incoming) = std::sync::mpsc::channel();
    let lossless = matches!(&opts.input, Input::File { playback, .. } if !playback.realtime);
    let engine_opts = EngineOptions {
        model,
        fps: opts.fps,
        lossless,
    };
    let engine = runner::spawn(engine_opts, incoming, hub, status.clone())?;
    let stop = opts.stop.clone();
    let source = match &opts.input {
        Input::File { path, playback } => file_source::spawn(FileSource {
            path: path.clone(),
            playback: *playback,
            segments,
            stats: status.input.clone(),
            stop,
            notes: opts.notes.clone(),
        })?,
        Input::Device(c) => capture::supervise(c.clone(), segments, status.clone(), stop)?,
    };
    let summary = engine
        .join()
        .map_err(|_| LiveError::Internal("the engine thread panicked".into()))?;
    // A file stopped early may still be decoding (without playing) to its end: let it.
    if !opts.stop.swap(true, Ordering::Relaxed) || matches!(opts.input, Input::Device(_)) {
        let _ = source.join();
    }
    summary
}

/// How long the end of a session waits for `--json`'s reader to take the last lines.
const JSON_DRAIN: Duration = Duration::from_secs(5);

/// Waits for the JSON writer to write the end of the stream, but not for a reader that stopped
/// reading: the writer is then left blocked on its pipe, and the session ends anyway.
fn join_json(writer: std::thread::JoinHandle<u64>, notes: &Notes) {
    let until = Instant::now() + JSON_DRAIN;
    while !writer.is_finished() && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(10));
    }
    match writer.is_finished() {
        true => drop(writer.join()),
        false => notes.warn(format!(
            "--json: its reader stopped reading; the last events were not written (waited {} s)",
            JSON_DRAIN.as_secs()
        )),
    }
}

/// Lets every output see the end of the stream, then stops them. Returns the probe's count.
fn finish_outputs(
    rt: &Runtime,
    server: Option<Server>,
    outputs: Outputs,
    notes: &Notes,
) -> Option<u64> {
    if let Some(s) = server {
        rt.block_on(s.finish(Duration::from_secs(30)));
    }
    if let Some(j) = outputs.json {
        join_json(j, notes);
    }
    rt.block_on(async {
        for task in outputs.tasks {
            match tokio::time::timeout(Duration::from_secs(5), task).await {
                Ok(Ok(Err(e))) => notes.warn(format!("an output failed: {e}")),
                Ok(_) => {}
                Err(_) => {}
            }
        }
        match outputs.probe {
            Some(p) => match tokio::time::timeout(Duration::from_secs(5), p).await {
                Ok(Ok(Ok(n))) => Some(n),
                _ => None,
            },
            None => None,
        }
    })
}
