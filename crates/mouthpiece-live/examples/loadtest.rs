//! Load test of the `--serve` WebSocket (`tools/loadtest.sh`): a server process publishing a
//! synthetic event stream at 24 fps, and this process connecting 200 viewers that read every
//! event plus a few that never read.
//!
//! ```sh
//! cargo run --release -p mouthpiece-live --example loadtest -- --minutes 10
//! cargo run --release -p mouthpiece-live --example loadtest -- --seconds 30 --viewers 50
//! ```
//!
//! The server runs in a child process so that its memory and CPU are its own: they are read
//! from `/proc` every few seconds. Viewers check that `frame` (the stream's sequence number)
//! goes up by one each event, and measure the delivery delay: receive time minus the time the
//! event was scheduled to be published (both on the wall clock, shared by the two processes).
//! It exits with 1 when a healthy viewer missed, repeated or reordered an event.

use std::io::{BufRead, BufReader, Write};
use std::net::SocketAddr;
use std::process::{Child, ChildStdout, Command, ExitCode, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{bail, Context, Result};
use futures_util::StreamExt;
use mouthpiece_core::Viseme;
use mouthpiece_live::event::HUB_CAPACITY;
use mouthpiece_live::latency::Timing;
use mouthpiece_live::outputs::server::{self, ServeOptions, StreamInfo};
use mouthpiece_live::ring::InputStats;
use mouthpiece_live::status::Status;
use mouthpiece_live::LiveEvent;
use serde::Deserialize;
use tokio::sync::broadcast;
use tokio_tungstenite::tungstenite::Message;

#[path = "support/proc_usage.rs"]
mod proc_usage;
use proc_usage::{proc_usage, TICKS_PER_SECOND};

/// How often the server's memory and CPU are sampled.
const SAMPLE_EVERY: Duration = Duration::from_secs(5);
/// Samples before this are warm-up, not counted in "flat memory".
const WARM_UP: Duration = Duration::from_secs(20);

struct Config {
    duration: Duration,
    viewers: usize,
    slow: usize,
    fps: u32,
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("--server") => serve(&args[1..]).map(|()| ExitCode::SUCCESS),
        _ => parse(&args).and_then(|c| drive(&c)),
    };
    result.unwrap_or_else(|e| {
        eprintln!("loadtest: {e:#}");
        ExitCode::from(2)
    })
}

fn parse(args: &[String]) -> Result<Config> {
    let mut c = Config {
        duration: Duration::from_secs(600),
        viewers: 200,
        slow: 4,
        fps: 24,
    };
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let value = it.next().with_context(|| format!("{flag} needs a value"))?;
        let n: u64 = value
            .parse()
            .with_context(|| format!("{flag} {value}: not a whole number"))?;
        match flag.as_str() {
            "--minutes" => c.duration = Duration::from_secs(n * 60),
            "--seconds" => c.duration = Duration::from_secs(n),
            "--viewers" => c.viewers = n as usize,
            "--slow" => c.slow = n as usize,
            "--fps" => c.fps = n as u32,
            _ => bail!("unknown option {flag} (--minutes, --seconds, --viewers, --slow, --fps)"),
        }
    }
    Ok(c)
}

fn micros_now() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64)
}

// ---- the server process ------------------------------------------------------------------

/// `--server SECONDS FPS`: prints `port N`, reads `go T0` (µs since the epoch), publishes frame
/// k at T0 + k/fps, printing `clients N` now and then, and ends the stream.
fn serve(args: &[String]) -> Result<()> {
    let (secs, fps): (u64, u32) = match args {
        [s, f] => (s.parse()?, f.parse()?),
        _ => bail!("--server SECONDS FPS"),
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let status = Arc::new(Status::new(Arc::new(InputStats::default())));
    let (hub, _) = broadcast::channel(HUB_CAPACITY);
    let info = StreamInfo {
        fps,
        algorithmic_ms: 0.0,
    };
    let opts = ServeOptions::new(SocketAddr::from(([127, 0, 0, 1], 0)));
    let srv = rt.block_on(server::start(&opts, info, hub.downgrade(), status.clone()))?;
    println!("port {}", srv.addr.port());
    let t0 = read_go()?;
    publish(&hub, &status, t0, secs * fps as u64, fps);
    drop(hub);
    rt.block_on(srv.finish(Duration::from_secs(30)));
    println!("done");
    Ok(())
}

fn read_go() -> Result<u64> {
    let mut line = String::new();
    std::io::stdin().read_line(&mut line)?;
    line.strip_prefix("go ")
        .and_then(|t| t.trim().parse().ok())
        .context("expected `go T0`")
}

fn publish(hub: &broadcast::Sender<Arc<LiveEvent>>, status: &Status, t0: u64, n: u64, fps: u32) {
    let start = Instant::now() + Duration::from_micros(t0.saturating_sub(micros_now()));
    for frame in 0..n {
        let due = start + Duration::from_secs_f64(frame as f64 / fps as f64);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let _ = hub.send(event(frame, fps));
        if frame % (fps as u64 * 5) == 0 {
            println!("clients {}", status.client_count());
        }
    }
}

fn event(frame: u64, fps: u32) -> Arc<LiveEvent> {
    let now = Instant::now();
    let mut probabilities = [0.01; 12];
    probabilities[(frame % 12) as usize] = 0.89;
    Arc::new(LiveEvent {
        flushed: false,
        frame,
        time: frame as f64 / fps as f64,
        viseme: Viseme::ALL[(frame % 12) as usize],
        probabilities,
        timing: Timing {
            arrival: now,
            dequeued: now,
            algorithmic_ms: 0.0,
        },
    })
}

// ---- the viewers -------------------------------------------------------------------------

/// What a healthy viewer saw.
#[derive(Default)]
struct Seen {
    events: u64,
    /// Events whose frame was not the previous one + 1 (missed, repeated or reordered).
    out_of_sequence: u64,
    skipped: u64,
    ended: bool,
    /// Receive time of each frame, µs since the epoch, by arrival.
    received: Vec<(u64, u64)>,
}

#[derive(Deserialize)]
struct Head {
    #[serde(rename = "type")]
    kind: String,
    frame: Option<u64>,
    skipped: Option<u64>,
}

async fn viewer(addr: SocketAddr) -> Result<Seen> {
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await?;
    let mut seen = Seen::default();
    let mut next = 0u64;
    while let Some(msg) = ws.next().await {
        let Message::Text(text) = msg? else { continue };
        let at = micros_now();
        let head: Head = serde_json::from_str(text.as_str())?;
        match (head.kind.as_str(), head.frame) {
            ("viseme", Some(frame)) => {
                seen.out_of_sequence += (frame != next) as u64;
                next = frame + 1;
                seen.events += 1;
                seen.received.push((frame, at));
            }
            ("end", _) => {
                seen.skipped = head.skipped.unwrap_or(0);
                seen.ended = true;
                break;
            }
            _ => {}
        }
    }
    Ok(seen)
}

/// A viewer that never reads, with a small receive buffer so that it backs up quickly.
async fn stalled(addr: SocketAddr) -> Result<Stalled> {
    let socket = tokio::net::TcpSocket::new_v4()?;
    socket.set_recv_buffer_size(4096)?;
    let stream = socket.connect(addr).await?;
    let (ws, _) = tokio_tungstenite::client_async(format!("ws://{addr}/ws"), stream).await?;
    Ok(ws)
}

type Stalled = tokio_tungstenite::WebSocketStream<tokio::net::TcpStream>;

/// After the run, what a never-reading viewer finally gets: (events, the `end`'s skipped count
/// if the server still sent it, rather than cutting the viewer off).
async fn drain(mut ws: Stalled) -> (u64, Option<u64>) {
    let mut events = 0;
    let read = async {
        while let Some(Ok(Message::Text(text))) = ws.next().await {
            match serde_json::from_str::<Head>(text.as_str()) {
                Ok(h) if h.kind == "viseme" => events += 1,
                Ok(h) if h.kind == "end" => return h.skipped,
                _ => {}
            }
        }
        None
    };
    let end = tokio::time::timeout(Duration::from_secs(20), read)
        .await
        .ok()
        .flatten();
    (events, end)
}

// ---- the driver --------------------------------------------------------------------------

/// One sample of the server process.
struct Sample {
    at: Duration,
    rss_kb: u64,
    cpu_ticks: u64,
    own_ticks: u64,
    clients: Option<usize>,
}

fn drive(c: &Config) -> Result<ExitCode> {
    let mut child = Command::new(std::env::current_exe()?)
        .args([
            "--server",
            &c.duration.as_secs().to_string(),
            &c.fps.to_string(),
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .context("cannot start the server process")?;
    let result = drive_with(c, &mut child);
    let _ = child.kill();
    let _ = child.wait();
    result
}

fn drive_with(c: &Config, child: &mut Child) -> Result<ExitCode> {
    let mut lines = BufReader::new(child.stdout.take().context("no server stdout")?);
    let port = read_port(&mut lines)?;
    let addr = SocketAddr::from(([127, 0, 0, 1], port));
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let viewers: Vec<_> = (0..c.viewers).map(|_| rt.spawn(viewer(addr))).collect();
    let stalled = rt.block_on(async {
        let mut v = vec![];
        for _ in 0..c.slow {
            v.push(stalled(addr).await?);
        }
        anyhow::Ok(v)
    })?;
    let clients = Arc::new(Mutex::new(None));
    let watcher = watch_clients(lines, clients.clone());
    // The server counts a viewer once its upgrade is done; the count it prints at frame 0
    // shows whether all of them were in.
    std::thread::sleep(Duration::from_secs(2));
    let t0 = micros_now() + 1_000_000;
    let mut stdin = child.stdin.take().context("no server stdin")?;
    writeln!(stdin, "go {t0}")?;
    eprintln!(
        "loadtest: {} viewers + {} that never read, {} fps, {} s",
        c.viewers,
        c.slow,
        c.fps,
        c.duration.as_secs()
    );
    let samples = sample_until_done(child.id(), &clients, &watcher, c.duration)?;
    let seen: Vec<Seen> = rt.block_on(async {
        let mut all = vec![];
        for v in viewers {
            all.push(v.await??);
        }
        anyhow::Ok(all)
    })?;
    let drained: Vec<_> = stalled
        .into_iter()
        .map(|ws| rt.block_on(drain(ws)))
        .collect();
    print_stalled(&drained);
    Ok(report(c, t0, &seen, &samples))
}

fn read_port(lines: &mut BufReader<ChildStdout>) -> Result<u16> {
    let mut line = String::new();
    lines.read_line(&mut line)?;
    line.strip_prefix("port ")
        .and_then(|p| p.trim().parse().ok())
        .with_context(|| format!("the server process said {line:?}, not its port"))
}

/// Follows the server's `clients N` lines; the thread ends with its output.
fn watch_clients(
    lines: BufReader<ChildStdout>,
    clients: Arc<Mutex<Option<usize>>>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        for line in lines.lines().map_while(Result::ok) {
            if let Some(n) = line.strip_prefix("clients ").and_then(|n| n.parse().ok()) {
                if let Ok(mut c) = clients.lock() {
                    *c = Some(n);
                }
            }
        }
    })
}

fn sample_until_done(
    pid: u32,
    clients: &Mutex<Option<usize>>,
    watcher: &std::thread::JoinHandle<()>,
    duration: Duration,
) -> Result<Vec<Sample>> {
    let start = Instant::now();
    let mut samples = vec![];
    let mut last_print = Duration::ZERO;
    while !watcher.is_finished() {
        std::thread::sleep(SAMPLE_EVERY.min(Duration::from_millis(500)));
        let at = start.elapsed();
        if samples
            .last()
            .is_some_and(|s: &Sample| at - s.at < SAMPLE_EVERY)
        {
            continue;
        }
        let Some((rss_kb, cpu_ticks)) = proc_usage(&format!("/proc/{pid}")) else {
            break;
        };
        let own_ticks = proc_usage("/proc/self").map_or(0, |u| u.1);
        let clients = clients.lock().ok().and_then(|c| *c);
        samples.push(Sample {
            at,
            rss_kb,
            cpu_ticks,
            own_ticks,
            clients,
        });
        if at - last_print >= Duration::from_secs(60) || at > duration + Duration::from_secs(60) {
            last_print = at;
            eprintln!(
                "loadtest: {:>4} s  server RSS {:.1} MB  clients {}",
                at.as_secs(),
                rss_kb as f64 / 1024.0,
                clients.map_or("?".into(), |c| c.to_string())
            );
        }
    }
    Ok(samples)
}

// ---- the report --------------------------------------------------------------------------

fn print_stalled(drained: &[(u64, Option<u64>)]) {
    for (i, (events, end)) in drained.iter().enumerate() {
        match end {
            Some(skipped) => println!(
                "never-reading viewer {i}: read {events} events afterwards, then the end \
                 message: {skipped} skipped"
            ),
            None => println!(
                "never-reading viewer {i}: read {events} events afterwards; it had been cut off"
            ),
        }
    }
}

fn report(c: &Config, t0: u64, seen: &[Seen], samples: &[Sample]) -> ExitCode {
    let expected = c.duration.as_secs() * c.fps as u64;
    let bad: Vec<usize> = (0..seen.len())
        .filter(|&i| {
            let s = &seen[i];
            s.events != expected || s.out_of_sequence > 0 || s.skipped > 0 || !s.ended
        })
        .collect();
    let total: u64 = seen.iter().map(|s| s.events).sum();
    println!(
        "viewers: {} healthy, each expected {expected} events; {} received them all in order \
         ({} did not)",
        seen.len(),
        seen.len() - bad.len(),
        bad.len()
    );
    for &i in bad.iter().take(5) {
        let s = &seen[i];
        println!(
            "  viewer {i}: {} events, {} out of sequence, {} skipped, ended: {}",
            s.events, s.out_of_sequence, s.skipped, s.ended
        );
    }
    println!(
        "events delivered: {total} in {} s = {:.0} events/s",
        c.duration.as_secs(),
        total as f64 / c.duration.as_secs_f64().max(1e-9)
    );
    print_delays(c, t0, seen);
    print_server(c, samples);
    if bad.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

fn print_delays(c: &Config, t0: u64, seen: &[Seen]) {
    let mut delays: Vec<u64> = seen
        .iter()
        .flat_map(|s| s.received.iter())
        .map(|&(frame, at)| {
            let due = t0 + frame * 1_000_000 / c.fps as u64;
            at.saturating_sub(due)
        })
        .collect();
    delays.sort_unstable();
    let pick = |q: f64| {
        let i = ((delays.len() as f64 * q) as usize).min(delays.len().saturating_sub(1));
        delays.get(i).map_or(0.0, |&d| d as f64 / 1000.0)
    };
    println!(
        "delivery delay (scheduled publish -> viewer): p50 {:.2} ms, p99 {:.2} ms, p99.9 {:.2} ms, \
         max {:.2} ms",
        pick(0.5),
        pick(0.99),
        pick(0.999),
        pick(1.0)
    );
}

fn print_server(c: &Config, samples: &[Sample]) {
    let warm: Vec<&Sample> = samples.iter().filter(|s| s.at >= WARM_UP).collect();
    let (Some(first), Some(last)) = (warm.first(), warm.last()) else {
        println!("server: too short a run to sample after the {WARM_UP:?} warm-up");
        return;
    };
    let rss = |s: &Sample| s.rss_kb as f64 / 1024.0;
    let max = warm.iter().map(|s| rss(s)).fold(0.0, f64::max);
    let min = warm.iter().map(|s| rss(s)).fold(f64::MAX, f64::min);
    println!(
        "server RSS after warm-up: {:.1} MB at {} s, {:.1} MB at {} s (min {min:.1}, max {max:.1} MB)",
        rss(first),
        first.at.as_secs(),
        rss(last),
        last.at.as_secs()
    );
    let secs = (last.at - first.at).as_secs_f64().max(1e-9);
    let cpu = |a: u64, b: u64| 100.0 * (b.saturating_sub(a)) as f64 / TICKS_PER_SECOND / secs;
    println!(
        "CPU (% of one core, after warm-up): server {:.1}%, the {} viewers' process {:.1}%",
        cpu(first.cpu_ticks, last.cpu_ticks),
        c.viewers + c.slow,
        cpu(first.own_ticks, last.own_ticks)
    );
    let mut by_minute: Vec<&Sample> = samples.iter().collect();
    by_minute.dedup_by_key(|s| s.at.as_secs() / 60);
    let series: Vec<String> = by_minute
        .iter()
        .map(|s| format!("{}s:{:.1}", s.at.as_secs(), rss(s)))
        .collect();
    println!(
        "server RSS (MB), first sample of each minute: {}",
        series.join(" ")
    );
    let mut changes: Vec<(u64, usize)> = samples
        .iter()
        .filter_map(|s| s.clients.map(|n| (s.at.as_secs(), n)))
        .collect();
    changes.dedup_by_key(|c| c.1);
    let shown: Vec<String> = changes.iter().map(|(t, n)| format!("{t}s:{n}")).collect();
    println!(
        "server's client count, when it changed: {}",
        shown.join(" ")
    );
}
