//! Soak test of the live pipeline (`tools/soak.sh`): a file looped as one endless recording,
//! paced in real time in 10 ms blocks into the capture ring buffer, through the engine thread
//! and the `--serve` WebSocket to a client, for an hour (or `--minutes N`).
//!
//! ```sh
//! cargo run --release -p mouthpiece-live --example soak -- --minutes 60
//! ```
//!
//! Each minute it prints the process's RSS and CPU use and the drift of the frame clock: for
//! every event the client gets, `frame / fps` against the audio clock (samples delivered so
//! far / rate) and against the wall clock (time since the start). Both differences are the
//! pipeline's latency, so they must stay flat; a clock that slipped would show as a trend. At
//! the end the frame count must be exactly ⌊samples · fps / rate⌋ and every frame must have
//! arrived once, in order. The loop is one segment, like a microphone that never stops, so the
//! engine never restarts at the file's end; the reader paces each block against one start
//! instant, as `--input` does, so waking late never accumulates.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use futures_util::StreamExt;
use mouthpiece_core::Model;
use mouthpiece_live::event::HUB_CAPACITY;
use mouthpiece_live::outputs::server::{self, ServeOptions, StreamInfo};
use mouthpiece_live::ring::{segment, InputStats, SampleWriter};
use mouthpiece_live::runner::{self, EngineOptions};
use mouthpiece_live::status::Status;
use serde::Deserialize;
use tokio::sync::broadcast;
use tokio_tungstenite::tungstenite::Message;

#[path = "support/proc_usage.rs"]
mod proc_usage;
use proc_usage::{proc_usage, TICKS_PER_SECOND};

const FPS: u32 = 24;
const BLOCK: Duration = Duration::from_millis(10);

struct Config {
    duration: Duration,
    input: PathBuf,
    model: Option<PathBuf>,
    report_every: Duration,
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match parse(&args).and_then(|c| run(&c)) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("soak: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn parse(args: &[String]) -> Result<Config> {
    let mut c = Config {
        duration: Duration::from_secs(3600),
        input: repo("fixtures/librivox/austen-0870.flac"),
        model: Some(repo("models/default.safetensors")).filter(|p| p.exists()),
        report_every: Duration::from_secs(60),
    };
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let value = it.next().with_context(|| format!("{flag} needs a value"))?;
        let secs = || -> Result<u64> {
            value
                .parse()
                .with_context(|| format!("{flag} {value}: not a whole number"))
        };
        match flag.as_str() {
            "--minutes" => c.duration = Duration::from_secs(secs()? * 60),
            "--seconds" => c.duration = Duration::from_secs(secs()?),
            "--report-every" => c.report_every = Duration::from_secs(secs()?.max(1)),
            "--input" => c.input = value.into(),
            "--model" => c.model = Some(value.into()),
            _ => bail!(
                "unknown option {flag} (--minutes, --seconds, --report-every, --input, --model)"
            ),
        }
    }
    Ok(c)
}

fn load_model(path: Option<&Path>) -> Result<Model> {
    let Some(path) = path else {
        eprintln!("soak: no models/default.safetensors; using a seeded paper-sized model");
        return Ok(Model::seeded(200, 6, 1));
    };
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    Model::from_bytes(&bytes).with_context(|| format!("{} is not a model", path.display()))
}

// ---- the looping reader ------------------------------------------------------------------

/// Plays `samples` over and over into `writer` until `until` has passed; counts what it
/// delivered in `written`.
fn play_loop(
    samples: Vec<f32>,
    rate: u32,
    mut writer: SampleWriter,
    written: Arc<AtomicU64>,
    until: Duration,
) {
    let block = (rate as f64 * BLOCK.as_secs_f64()) as usize;
    let total = (until.as_secs_f64() * rate as f64) as u64;
    let mut chunk = vec![0.0f32; block];
    let mut pos = 0usize;
    let start = Instant::now();
    let mut done = 0u64;
    while done < total && !writer.is_abandoned() {
        let n = block.min((total - done) as usize);
        for s in &mut chunk[..n] {
            *s = samples[pos];
            pos = (pos + 1) % samples.len();
        }
        done += n as u64;
        // Like a callback: the block is delivered once its last sample was "recorded".
        let due = start + Duration::from_secs_f64(done as f64 / rate as f64);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        writer.write(&chunk[..n], Instant::now(), |s| s);
        written.store(done, Ordering::Release);
    }
}

// ---- the client --------------------------------------------------------------------------

#[derive(Deserialize)]
struct Wire {
    #[serde(rename = "type")]
    kind: String,
    frame: Option<u64>,
    skipped: Option<u64>,
    latency_ms: Option<WireLatency>,
}

#[derive(Deserialize)]
struct WireLatency {
    total: f64,
}

/// Running figures for the current report period, and the whole run.
#[derive(Default)]
struct Tally {
    events: u64,
    out_of_sequence: u64,
    next_frame: u64,
    skipped: Option<u64>,
    period: Period,
}

/// Drift and latency over one report period (seconds).
#[derive(Clone, Copy)]
struct Period {
    n: u64,
    audio_sum: f64,
    audio_min: f64,
    audio_max: f64,
    wall_sum: f64,
    latency_sum: f64,
}

impl Default for Period {
    fn default() -> Self {
        Period {
            n: 0,
            audio_sum: 0.0,
            audio_min: f64::MAX,
            audio_max: f64::MIN,
            wall_sum: 0.0,
            latency_sum: 0.0,
        }
    }
}

struct Clocks {
    start: Instant,
    rate: u32,
    written: Arc<AtomicU64>,
    /// Samples the reader will deliver in all: once they are, the audio clock stops while the
    /// engine flushes its last frames, which would look like drift.
    total: u64,
}

async fn client(addr: SocketAddr, clocks: Clocks, tally: Arc<Mutex<Tally>>) -> Result<()> {
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await?;
    while let Some(msg) = ws.next().await {
        let Message::Text(text) = msg? else { continue };
        let wall = clocks.start.elapsed().as_secs_f64();
        let written = clocks.written.load(Ordering::Acquire);
        let audio = (written < clocks.total).then_some(written as f64 / clocks.rate as f64);
        let wire: Wire = serde_json::from_str(text.as_str())?;
        let mut t = tally
            .lock()
            .map_err(|_| anyhow::anyhow!("tally poisoned"))?;
        match (wire.kind.as_str(), wire.frame) {
            ("viseme", Some(frame)) => {
                let latency = wire.latency_ms.map_or(0.0, |l| l.total);
                t.record(frame, audio, wall, latency);
            }
            ("end", _) => {
                t.skipped = Some(wire.skipped.unwrap_or(0));
                break;
            }
            _ => {}
        }
    }
    Ok(())
}

impl Tally {
    fn record(&mut self, frame: u64, audio: Option<f64>, wall: f64, latency_ms: f64) {
        self.out_of_sequence += (frame != self.next_frame) as u64;
        self.next_frame = frame + 1;
        self.events += 1;
        let Some(audio) = audio else { return };
        let at = frame as f64 / FPS as f64;
        let p = &mut self.period;
        p.n += 1;
        p.audio_sum += audio - at;
        p.audio_min = p.audio_min.min(audio - at);
        p.audio_max = p.audio_max.max(audio - at);
        p.wall_sum += wall - at;
        p.latency_sum += latency_ms;
    }
}

// ---- the run -----------------------------------------------------------------------------

fn run(c: &Config) -> Result<bool> {
    let model = Arc::new(load_model(c.model.as_deref())?);
    // A short clip, looped: loaded whole.
    let audio = mouthpiece_io::load_audio(&c.input)?;
    audio
        .warnings
        .iter()
        .for_each(|w| eprintln!("warning: {w}"));
    if audio.samples.is_empty() {
        bail!("{} has no samples", c.input.display());
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let stats = Arc::new(InputStats::default());
    let status = Arc::new(Status::new(stats.clone()));
    let (hub, _) = broadcast::channel(HUB_CAPACITY);
    let info = StreamInfo {
        fps: FPS,
        algorithmic_ms: model.latency_ms(),
    };
    let opts = ServeOptions::new(SocketAddr::from(([127, 0, 0, 1], 0)));
    let srv = rt.block_on(server::start(&opts, info, hub.downgrade(), status.clone()))?;
    let (segments, incoming) = mpsc::channel();
    let engine_opts = EngineOptions {
        model: model.clone(),
        fps: FPS,
        lossless: false,
    };
    let engine = runner::spawn(engine_opts, incoming, hub, status.clone())?;
    let rate = audio.sample_rate;
    let name = c.input.display().to_string();
    let (writer, reader) = segment(rate, 1, Duration::from_secs(2), name, stats.clone());
    segments.send(reader).ok().context("the engine stopped")?;
    drop(segments);

    let written = Arc::new(AtomicU64::new(0));
    let tally = Arc::new(Mutex::new(Tally::default()));
    let start = Instant::now();
    let clocks = Clocks {
        start,
        rate,
        written: written.clone(),
        total: (c.duration.as_secs_f64() * rate as f64) as u64,
    };
    let client = rt.spawn(client(srv.addr, clocks, tally.clone()));
    rt.block_on(srv.wait_for_clients(1));
    eprintln!(
        "soak: {} looped ({:.1} s) for {} min, model latency {:.1} ms",
        c.input.display(),
        audio.samples.len() as f64 / rate as f64,
        c.duration.as_secs() / 60,
        model.latency_ms()
    );
    let player = {
        let (samples, written, until) = (audio.samples.clone(), written.clone(), c.duration);
        std::thread::spawn(move || play_loop(samples, rate, writer, written, until))
    };
    let lines = report_periodically(c, start, &tally, &stats, || player.is_finished());
    let _ = player.join();
    let summary = engine
        .join()
        .map_err(|_| anyhow::anyhow!("the engine thread panicked"))??;
    rt.block_on(srv.finish(Duration::from_secs(30)));
    let _ = rt.block_on(client);
    let samples = written.load(Ordering::Acquire);
    let t = tally
        .lock()
        .map_err(|_| anyhow::anyhow!("tally poisoned"))?;
    Ok(verdict(samples, rate, summary.events, &t, &lines, &stats))
}

/// One line of the periodic report.
struct Line {
    at: Duration,
    rss_kb: u64,
    cpu_ticks: u64,
    drift_audio: f64,
    drift_wall: f64,
}

fn report_periodically(
    c: &Config,
    start: Instant,
    tally: &Mutex<Tally>,
    stats: &InputStats,
    finished: impl Fn() -> bool,
) -> Vec<Line> {
    println!("minute  RSS MB  CPU %  events  frame drift vs audio clock: mean [min, max] ms  vs wall ms  latency ms  overruns");
    let mut lines: Vec<Line> = vec![];
    let mut next = start + c.report_every;
    while !finished() {
        std::thread::sleep(Duration::from_millis(200));
        if Instant::now() < next {
            continue;
        }
        next += c.report_every;
        let Some(line) = report_line(start, tally, stats, lines.last()) else {
            continue;
        };
        lines.push(line);
    }
    lines
}

fn report_line(
    start: Instant,
    tally: &Mutex<Tally>,
    stats: &InputStats,
    prev: Option<&Line>,
) -> Option<Line> {
    let (rss_kb, cpu_ticks) = proc_usage("/proc/self")?;
    let (events, p) = {
        let mut t = tally.lock().ok()?;
        (t.events, std::mem::take(&mut t.period))
    };
    let at = start.elapsed();
    let n = p.n.max(1) as f64;
    let (prev_at, prev_ticks) = prev.map_or((Duration::ZERO, 0), |l| (l.at, l.cpu_ticks));
    let cpu = 100.0 * (cpu_ticks - prev_ticks) as f64
        / TICKS_PER_SECOND
        / (at - prev_at).as_secs_f64().max(1e-9);
    let line = Line {
        at,
        rss_kb,
        cpu_ticks,
        drift_audio: p.audio_sum / n * 1000.0,
        drift_wall: p.wall_sum / n * 1000.0,
    };
    println!(
        "{:>6.1}  {:>6.1}  {:>5.1}  {:>6}  {:>8.1} [{:.1}, {:.1}]  {:>10.1}  {:>10.1}  {}",
        at.as_secs_f64() / 60.0,
        rss_kb as f64 / 1024.0,
        cpu,
        events,
        line.drift_audio,
        p.audio_min * 1000.0,
        p.audio_max * 1000.0,
        line.drift_wall,
        p.latency_sum / n,
        stats.overruns()
    );
    Some(line)
}

fn verdict(
    samples: u64,
    rate: u32,
    engine_events: u64,
    t: &Tally,
    lines: &[Line],
    stats: &InputStats,
) -> bool {
    let expected = samples * FPS as u64 / rate as u64;
    println!(
        "audio: {samples} samples ({:.1} min); frames: expected ⌊samples·fps/rate⌋ = {expected}, \
         engine emitted {engine_events}, client received {} ({} out of sequence, {} skipped)",
        samples as f64 / rate as f64 / 60.0,
        t.events,
        t.out_of_sequence,
        t.skipped.map_or("no end message".into(), |s| s.to_string())
    );
    println!("input overruns: {} frames", stats.overruns());
    let (Some(first), Some(last)) = (lines.first(), lines.last()) else {
        println!("too short for a drift figure: run at least two report periods");
        return engine_events == expected && t.events == expected;
    };
    let max_rss = lines.iter().map(|l| l.rss_kb).max().unwrap_or(0);
    println!(
        "drift of the frame clock, first period to last: vs audio clock {:+.2} ms, vs wall clock \
         {:+.2} ms; RSS {:.1} MB -> {:.1} MB (max {:.1} MB)",
        last.drift_audio - first.drift_audio,
        last.drift_wall - first.drift_wall,
        first.rss_kb as f64 / 1024.0,
        last.rss_kb as f64 / 1024.0,
        max_rss as f64 / 1024.0
    );
    engine_events == expected
        && t.events == expected
        && t.out_of_sequence == 0
        && t.skipped == Some(0)
}
