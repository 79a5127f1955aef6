//! A cluster under load (issue 16, item 4): N simulated sites (the demo's, each with its
//! guitar's detector trained) over one and then two `tagsight serve --nats-url` instances on
//! one database, each instance with one frame worker (one core's worth of frames). Every site
//! streams its guitar's readings at 10 Hz and keeps frames in flight (640x480 PNG RGB + 16-bit
//! depth), posted round-robin to the instances, so half of them are forwarded to the site's
//! owner when there are two. Each upload waits for its result (`wait=true`), so the frames in
//! flight keep the workers busy whatever the WebSocket's conflation skips. Reports readings/s
//! and frames/s per instance (from each one's /metrics: what it processed as owner) and per
//! busy core, and the p99 from upload to the frame's event on the WebSocket of an instance
//! other than the one the frame was posted to.
//!
//!     cargo bench --bench cluster                       # 4 sites, 15 s per run
//!     CLUSTER_SITES=6 CLUSTER_SECONDS=20 cargo bench --bench cluster
//!
//! It starts its own nats-server (/usr/sbin/nats-server, max_payload raised to 8 MiB for the
//! frames) on a free port, and the instances on a SQLite file (or on PostgreSQL:
//! CLUSTER_DATABASE=postgres://…, an empty database).

use std::collections::HashMap;
use std::io::Cursor;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use image::{DynamicImage, ImageFormat};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use reqwest::multipart::{Form, Part};
use serde_json::Value;
use tagsight::sim::SimSite;
use tagsight::sim::scene::{GuitarPlacement, Scene, SceneConfig};

#[path = "../tests/support/listening.rs"]
mod listening;

/// Frames each site keeps in flight.
const IN_FLIGHT_PER_SITE: usize = 2;
const SEED: u64 = 1;

struct Process(Child);

impl Drop for Process {
    fn drop(&mut self) {
        // SIGTERM first so the instance releases its leases and closes the database cleanly.
        let _ = Command::new("kill")
            .args(["-TERM", &self.0.id().to_string()])
            .status();
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.0.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn png(image: DynamicImage) -> Vec<u8> {
    let mut bytes = Vec::new();
    image
        .write_to(&mut Cursor::new(&mut bytes), ImageFormat::Png)
        .unwrap();
    bytes
}

fn start_nats(dir: &std::path::Path) -> (String, Process) {
    let port = free_port();
    let config = dir.join("nats.conf");
    std::fs::write(
        &config,
        format!(
            "listen: 127.0.0.1:{port}\nmax_payload: 8388608\njetstream {{ store_dir: {:?} }}\n",
            dir.join("nats").display().to_string()
        ),
    )
    .unwrap();
    let child = Command::new("/usr/sbin/nats-server")
        .arg("-c")
        .arg(&config)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("nats-server (Debian's nats-server package)");
    let deadline = Instant::now() + Duration::from_secs(10);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(Instant::now() < deadline, "nats-server did not start");
        std::thread::sleep(Duration::from_millis(50));
    }
    (format!("nats://127.0.0.1:{port}"), Process(child))
}

/// An instance; `nats` None runs it alone (for seeding).
fn start_instance(database: &str, nats: Option<&str>) -> (String, Process) {
    let mut command = Command::new(env!("CARGO_BIN_EXE_tagsight"));
    command
        .args(["serve", "--bind", "127.0.0.1:0", "--database", database])
        .args(["--rate-per-address", "0", "--rate-per-token", "0"])
        .env("TAGSIGHT_WORKERS", "1")
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
    if let Some(nats) = nats {
        command.args(["--nats-url", nats]);
    }
    let mut child = command.spawn().expect("tagsight starts");
    let base = listening::listening_url(&mut child);
    (base, Process(child))
}

/// Sums a counter of /metrics over its labels matching `label`.
async fn counter(client: &reqwest::Client, base: &str, name: &str, label: &str) -> f64 {
    let text = client
        .get(format!("{base}/metrics"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    text.lines()
        .filter(|l| l.starts_with(name) && l.contains(label))
        .filter_map(|l| l.rsplit(' ').next()?.parse::<f64>().ok())
        .sum()
}

struct SiteLoad {
    site: i64,
    camera: i64,
    guitar: GuitarPlacement,
    rgb: Vec<u8>,
    depth: Vec<u8>,
}

/// Upload times of frames whose event has not been seen, by frame id, and the latencies
/// measured so far.
#[derive(Default)]
struct Latencies {
    posted: HashMap<i64, (Instant, usize)>,
    measured: Vec<Duration>,
    measuring: bool,
}

/// One run's totals.
struct RunResult {
    report: String,
    frames_per_s: f64,
    cores_busy: f64,
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    if sorted.is_empty() {
        return Duration::ZERO;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

async fn run(instances: usize, database: &str, sites: &[SiteLoad], seconds: u64) -> RunResult {
    let dir = tempfile::tempdir().unwrap();
    let (nats, _nats) = start_nats(dir.path());
    let mut bases = Vec::new();
    let mut processes = Vec::new();
    for _ in 0..instances {
        let (base, process) = start_instance(database, Some(&nats));
        bases.push(base);
        processes.push(process);
    }
    // Let the leases settle: every site owned, handed to its preferred instance.
    tokio::time::sleep(Duration::from_secs(if instances > 1 { 8 } else { 2 })).await;
    let client = reqwest::Client::new();
    let latencies = Arc::new(Mutex::new(Latencies::default()));
    let mut tasks = Vec::new();
    let sim = SimSite::paper(SEED);
    for (s, load) in sites.iter().enumerate() {
        // A client on every instance; a frame's latency is taken on an instance other than
        // the one it was posted to (or the only one).
        for (i, base) in bases.iter().enumerate() {
            let url = format!(
                "{}/api/v1/sites/{}/stream",
                base.replacen("http://", "ws://", 1),
                load.site
            );
            let (mut socket, _) = tokio_tungstenite::connect_async(url).await.unwrap();
            let latencies = latencies.clone();
            tasks.push(tokio::spawn(async move {
                while let Some(Ok(message)) = socket.next().await {
                    let Ok(text) = message.to_text() else {
                        continue;
                    };
                    let Ok(event) = serde_json::from_str::<Value>(text) else {
                        continue;
                    };
                    if event["type"] != "frame" {
                        continue;
                    }
                    let Some(frame) = event["frame_id"].as_i64() else {
                        continue;
                    };
                    let mut l = latencies.lock().unwrap();
                    let Some(&(posted, to)) = l.posted.get(&frame) else {
                        continue;
                    };
                    if to == i && instances > 1 {
                        continue;
                    }
                    l.posted.remove(&frame);
                    if l.measuring {
                        l.measured.push(posted.elapsed());
                    }
                }
            }));
        }
        // Readings at 10 Hz, to the instances in turn.
        {
            let (client, sim, bases, guitar, site) = (
                client.clone(),
                sim.clone(),
                bases.clone(),
                load.guitar,
                load.site,
            );
            tasks.push(tokio::spawn(async move {
                let mut rng = Pcg64::seed_from_u64(SEED + s as u64);
                let mut ticker = tokio::time::interval(Duration::from_millis(100));
                for n in 0usize.. {
                    ticker.tick().await;
                    let now_ms = chrono::Utc::now().timestamp_millis();
                    if let Some(body) =
                        tagsight::demo::readings_body(&sim, &guitar, now_ms, &mut rng)
                    {
                        let base = &bases[n % bases.len()];
                        let _ = client
                            .post(format!("{base}/api/v1/sites/{site}/readings"))
                            .json(&body)
                            .send()
                            .await;
                    }
                }
            }));
        }
        // Frames, IN_FLIGHT_PER_SITE at a time, each posted to the next instance.
        for slot in 0..IN_FLIGHT_PER_SITE {
            let (client, bases, latencies) = (client.clone(), bases.clone(), latencies.clone());
            let (camera, rgb, depth) = (load.camera, load.rgb.clone(), load.depth.clone());
            tasks.push(tokio::spawn(async move {
                for n in (s + slot).. {
                    let to = n % bases.len();
                    let form = Form::new()
                        .part("rgb", Part::bytes(rgb.clone()).file_name("rgb.png"))
                        .part("depth", Part::bytes(depth.clone()).file_name("depth.png"));
                    let posted = Instant::now();
                    let Ok(response) = client
                        .post(format!(
                            "{}/api/v1/cameras/{camera}/frames?wait=true",
                            bases[to]
                        ))
                        .multipart(form)
                        .send()
                        .await
                    else {
                        continue;
                    };
                    if response.status() == reqwest::StatusCode::SERVICE_UNAVAILABLE {
                        tokio::time::sleep(Duration::from_millis(20)).await;
                        continue;
                    }
                    let Ok(result) = response.json::<Value>().await else {
                        continue;
                    };
                    // The event may come before the answer: the upload time stands either way.
                    if let Some(frame) = result["frame_id"].as_i64() {
                        let mut l = latencies.lock().unwrap();
                        l.posted.insert(frame, (posted, to));
                        // Conflation skips some frames' events: forget those, not the rest.
                        l.posted
                            .retain(|_, (at, _)| at.elapsed() < Duration::from_secs(10));
                    }
                }
            }));
        }
    }
    // Warm up, then measure.
    tokio::time::sleep(Duration::from_secs(3)).await;
    let mut before = Vec::new();
    for base in &bases {
        before.push((
            counter(&client, base, "tagsight_readings_total", "").await,
            counter(&client, base, "tagsight_frames_total", "done").await,
        ));
    }
    let cpu_before: Vec<f64> = processes.iter().map(|p| cpu_seconds(p.0.id())).collect();
    latencies.lock().unwrap().measuring = true;
    let started = Instant::now();
    tokio::time::sleep(Duration::from_secs(seconds)).await;
    let elapsed = started.elapsed().as_secs_f64();
    latencies.lock().unwrap().measuring = false;
    let mut report = format!(
        "{instances} instance(s), {} sites, {seconds} s:\n",
        sites.len()
    );
    let (mut readings_total, mut frames_total, mut cores_total) = (0.0, 0.0, 0.0);
    for (i, base) in bases.iter().enumerate() {
        let readings = counter(&client, base, "tagsight_readings_total", "").await - before[i].0;
        let frames = counter(&client, base, "tagsight_frames_total", "done").await - before[i].1;
        let cpu = cpu_seconds(processes[i].0.id()) - cpu_before[i];
        readings_total += readings;
        frames_total += frames;
        cores_total += cpu / elapsed;
        report += &format!(
            "  instance {i}: {:7.1} readings/s, {:6.2} frames/s, {:4.2} cores busy\n",
            readings / elapsed,
            frames / elapsed,
            cpu / elapsed
        );
    }
    let mut measured = std::mem::take(&mut latencies.lock().unwrap().measured);
    measured.sort();
    report += &format!(
        "  all:        {:7.1} readings/s, {:6.2} frames/s, {:6.2} frames/s per busy core; upload to event across instances: p50 {:.0} ms, p99 {:.0} ms ({} frames)\n",
        readings_total / elapsed,
        frames_total / elapsed,
        frames_total / elapsed / cores_total.max(f64::MIN_POSITIVE),
        percentile(&measured, 0.5).as_secs_f64() * 1000.0,
        percentile(&measured, 0.99).as_secs_f64() * 1000.0,
        measured.len()
    );
    for task in tasks {
        task.abort();
    }
    drop(processes);
    RunResult {
        report,
        frames_per_s: frames_total / elapsed,
        cores_busy: cores_total,
    }
}

/// A process's user + system CPU seconds so far.
fn cpu_seconds(pid: u32) -> f64 {
    let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
        return 0.0;
    };
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map_or("", |(_, rest)| rest)
        .split_whitespace()
        .collect();
    let ticks: f64 = fields.get(11..13).map_or(0.0, |f| {
        f.iter().filter_map(|v| v.parse::<f64>().ok()).sum()
    });
    ticks / 100.0
}

fn main() {
    let sites: usize = std::env::var("CLUSTER_SITES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(4);
    let seconds: u64 = std::env::var("CLUSTER_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(15);
    let dir = tempfile::tempdir().unwrap();
    let database = std::env::var("CLUSTER_DATABASE")
        .unwrap_or_else(|_| dir.path().join("cluster.db").display().to_string());
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let config = SceneConfig::default();
    let sim = SimSite::paper(SEED);
    let loads: Vec<SiteLoad> = runtime.block_on(async {
        // Seeded on a lone instance; the runs below start from that database.
        let (base, seeder) = start_instance(&database, None);
        let mut loads = Vec::new();
        for s in 0..sites {
            let (site, camera, _) = tagsight::demo::seed_trained_site_named(
                &base,
                &sim,
                &config,
                SEED + s as u64,
                &format!("site-{s}"),
            )
            .await
            .unwrap();
            let guitar = tagsight::demo::guitar_at(&config, s as f64 * 7.0);
            let frame = Scene::with_guitar(&config, guitar, SEED + s as u64).render();
            loads.push(SiteLoad {
                site,
                camera,
                guitar,
                rgb: png(DynamicImage::ImageRgb8(frame.rgb)),
                depth: png(DynamicImage::ImageLuma16(frame.depth)),
            });
            eprintln!("cluster: seeded site {site}");
        }
        drop(seeder);
        loads
    });
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("cluster benchmark on {cores} cores (each instance has one frame worker)");
    let runs: Vec<RunResult> = [1, 2]
        .into_iter()
        .map(|instances| {
            let result = runtime.block_on(run(instances, &database, &loads, seconds));
            print!("{}", result.report);
            result
        })
        .collect();
    let per_core = |r: &RunResult| r.frames_per_s / r.cores_busy.max(f64::MIN_POSITIVE);
    println!(
        "frames scale {:.2}x from one instance to two (target >= 1.8x), on {:.2} and {:.2} busy cores; per busy core two instances keep {:.0}% of one's rate",
        runs[1].frames_per_s / runs[0].frames_per_s.max(f64::MIN_POSITIVE),
        runs[0].cores_busy,
        runs[1].cores_busy,
        100.0 * per_core(&runs[1]) / per_core(&runs[0]).max(f64::MIN_POSITIVE)
    );
}
