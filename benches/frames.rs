//! Frame ingestion over HTTP on loopback with 640x480 PNG RGB + 16-bit depth pairs rendered by
//! the simulator (the service's targets: >= 30 fps sustained on 2 cores, p99 upload-to-event
//! < 100 ms), and WebSocket fan-out of one event to many clients (p99 < 50 ms). The site is
//! the demo's, with the guitar's detector trained and its readings streaming at 10 Hz, so each
//! frame is searched as in service; the percentiles are printed from every measured event.

use std::io::Cursor;
use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use futures_util::StreamExt;
use image::{DynamicImage, ImageFormat};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use reqwest::multipart::{Form, Part};
use serde_json::{Value, json};
use tagsight::sim::SimSite;
use tagsight::sim::scene::{GuitarPlacement, Scene, SceneConfig};
use tokio::sync::Mutex;

/// Frames posted at once per iteration: enough to keep both workers busy.
const IN_FLIGHT: usize = 4;
const FANOUT_CLIENTS: usize = 1000;
/// Seed of the simulated site, survey and training samples.
const SEED: u64 = 1;
/// Fan-out events are published one stream period apart, so each is flushed as it comes
/// rather than conflated with the next.
const EVENT_PERIOD: Duration =
    Duration::from_millis((1000.0 / tagsight::events::DEFAULT_STREAM_RATE_HZ) as u64);

fn png(image: DynamicImage) -> Vec<u8> {
    let mut bytes = Vec::new();
    image
        .write_to(&mut Cursor::new(&mut bytes), ImageFormat::Png)
        .unwrap();
    bytes
}

async fn post(client: &reqwest::Client, url: String, body: Value) -> Value {
    let response = client.post(url).json(&body).send().await.unwrap();
    assert!(response.status().is_success());
    response.json().await.unwrap()
}

fn frames(c: &mut Criterion) {
    let server_runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let server = server_runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        // Room for the fan-out's clients, all from one address.
        let settings = tagsight::app::Settings {
            streams: tagsight::limits::StreamCaps {
                global: FANOUT_CLIENTS + 8,
                per_address: FANOUT_CLIENTS + 8,
            },
            ..tagsight::app::Settings::default()
        };
        tagsight::app::spawn_with(listener, &dir.path().join("bench.db").into(), settings)
            .await
            .unwrap()
    });
    let base = format!("http://{}", server.addr);
    let client_runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let client = reqwest::Client::new();
    let config = SceneConfig::default();
    // The demo's site: readers, survey, camera and the guitar with its trained detector, so
    // that every frame is searched for it around its live RFID fix.
    let sim = SimSite::paper(SEED);
    let (site, camera, _) = client_runtime
        .block_on(tagsight::demo::seed_trained_site(
            &base, &sim, &config, SEED,
        ))
        .unwrap();
    let guitar = GuitarPlacement {
        x: 2.4,
        y: 1.2,
        yaw_rad: std::f64::consts::PI,
    };
    let readings_url = format!("{base}/api/v1/sites/{site}/readings");
    let readings = client_runtime.spawn({
        let (client, sim) = (client.clone(), sim.clone());
        async move {
            let mut rng = Pcg64::seed_from_u64(SEED);
            let mut ticker = tokio::time::interval(Duration::from_millis(100));
            loop {
                ticker.tick().await;
                let now_ms = chrono::Utc::now().timestamp_millis();
                if let Some(body) = tagsight::demo::readings_body(&sim, &guitar, now_ms, &mut rng) {
                    post(&client, readings_url.clone(), body).await;
                }
            }
        }
    });
    // A full one-second window of readings before the first frame.
    client_runtime.block_on(async { tokio::time::sleep(Duration::from_millis(1200)).await });
    let frame = Scene::with_guitar(&config, guitar, 5).render();
    let rgb = png(DynamicImage::ImageRgb8(frame.rgb));
    let depth = png(DynamicImage::ImageLuma16(frame.depth));
    let frames_url = format!("{base}/api/v1/cameras/{camera}/frames?wait=true");
    let form = || {
        Form::new()
            .part("rgb", Part::bytes(rgb.clone()))
            .part("depth", Part::bytes(depth.clone()))
    };

    let first: Value = client_runtime.block_on(async {
        let response = client
            .post(&frames_url)
            .multipart(form())
            .send()
            .await
            .unwrap();
        response.json().await.unwrap()
    });
    eprintln!(
        "frame_ingestion: the guitar's frame gives {} detection(s) {}, stages (ms) {}",
        first["detections"].as_array().map_or(0, Vec::len),
        first["detections"],
        first["timings_ms"]
    );

    let mut group = c.benchmark_group("frame_ingestion");
    group.throughput(Throughput::Elements(IN_FLIGHT as u64));
    group.measurement_time(Duration::from_secs(10));
    group.bench_function("png_pairs_640x480_http", |b| {
        b.to_async(&client_runtime).iter(|| async {
            let uploads = (0..IN_FLIGHT).map(|_| client.post(&frames_url).multipart(form()).send());
            for response in futures_util::future::join_all(uploads).await {
                assert_eq!(response.unwrap().status(), reqwest::StatusCode::OK);
            }
        })
    });
    group.finish();

    // Upload to the frame event on a WebSocket: the latency an operator's dashboard sees.
    let ws_url = format!("ws://{}/api/v1/sites/{site}/stream", server.addr);
    let (socket, _) = client_runtime
        .block_on(tokio_tungstenite::connect_async(&ws_url))
        .unwrap();
    let socket = Arc::new(Mutex::new(socket));
    let queued_url = format!("{base}/api/v1/cameras/{camera}/frames");
    let mut group = c.benchmark_group("frame_latency");
    group.measurement_time(Duration::from_secs(10));
    let upload_latencies = Latencies::default();
    group.bench_function("upload_to_websocket_event", |b| {
        b.to_async(&client_runtime).iter_custom(|iterations| {
            let (client, url, socket) = (&client, &queued_url, socket.clone());
            let (form, latencies) = (&form, &upload_latencies);
            async move {
                let mut socket = socket.lock().await;
                let mut total = Duration::ZERO;
                for _ in 0..iterations {
                    let started = Instant::now();
                    let accepted: Value = client
                        .post(url)
                        .multipart(form())
                        .send()
                        .await
                        .unwrap()
                        .json()
                        .await
                        .unwrap();
                    loop {
                        let message = socket.next().await.unwrap().unwrap();
                        let event: Value =
                            serde_json::from_str(message.to_text().unwrap()).unwrap();
                        if event["type"] == "frame" && event["frame_id"] == accepted["frame_id"] {
                            break;
                        }
                    }
                    latencies.record(started.elapsed());
                    total += started.elapsed();
                }
                total
            }
        })
    });
    group.finish();
    upload_latencies.report("upload_to_websocket_event", 100.0);
    readings.abort();

    // One event fanned out to many connected clients: time until the last has it. Each client
    // reads in its own task, as separate dashboards would.
    let received = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let arrived = Arc::new(tokio::sync::Notify::new());
    let readers: Vec<_> = client_runtime.block_on(async {
        let mut readers = Vec::with_capacity(FANOUT_CLIENTS);
        for _ in 0..FANOUT_CLIENTS {
            let (mut client, _) = tokio_tungstenite::connect_async(&ws_url).await.unwrap();
            let (received, arrived) = (received.clone(), arrived.clone());
            readers.push(tokio::spawn(async move {
                while let Some(Ok(_)) = client.next().await {
                    received.fetch_add(1, std::sync::atomic::Ordering::AcqRel);
                    arrived.notify_one();
                }
            }));
        }
        // The server subscribes each client just after its handshake: let every one settle.
        tokio::time::sleep(Duration::from_millis(500)).await;
        readers
    });
    let bus = server.state.tracker.events().clone();
    let mut group = c.benchmark_group("websocket_fanout");
    group.sample_size(20);
    let fanout_latencies = Latencies::default();
    group.bench_function("one_event_to_1000_clients", |b| {
        b.to_async(&client_runtime).iter_custom(|iterations| {
            let (bus, received, arrived) = (&bus, received.clone(), arrived.clone());
            let latencies = &fanout_latencies;
            async move {
                let mut total = Duration::ZERO;
                for i in 0..iterations {
                    let target =
                        received.load(std::sync::atomic::Ordering::Acquire) + FANOUT_CLIENTS;
                    let started = Instant::now();
                    bus.publish(
                        site,
                        tagsight::events::EventKey::Object(0),
                        vec![],
                        &json!({"type": "location", "seq": i}),
                    );
                    while received.load(std::sync::atomic::Ordering::Acquire) < target {
                        arrived.notified().await;
                    }
                    let latency = started.elapsed();
                    latencies.record(latency);
                    total += latency;
                    tokio::time::sleep_until((started + EVENT_PERIOD).into()).await;
                }
                total
            }
        })
    });
    group.finish();
    fanout_latencies.report("one_event_to_1000_clients", 50.0);
    for reader in &readers {
        reader.abort();
    }
    drop(socket);
    server_runtime.block_on(server.stop()).unwrap();
}

/// Every measured latency, for the percentiles criterion does not give (it reports the spread
/// of per-sample means, not of single events).
#[derive(Default)]
struct Latencies(std::sync::Mutex<Vec<Duration>>);

impl Latencies {
    fn record(&self, latency: Duration) {
        self.0.lock().unwrap().push(latency);
    }

    fn report(&self, name: &str, target_p99_ms: f64) {
        let mut all = self.0.lock().unwrap();
        if all.is_empty() {
            return;
        }
        all.sort();
        let ms = |q: f64| all[((all.len() - 1) as f64 * q).round() as usize].as_secs_f64() * 1e3;
        let p99 = ms(0.99);
        eprintln!(
            "{name}: {} events, p50 {:.2} ms, p90 {:.2} ms, p99 {p99:.2} ms, max {:.2} ms (target p99 < {target_p99_ms} ms: {})",
            all.len(),
            ms(0.5),
            ms(0.9),
            ms(1.0),
            if p99 < target_p99_ms { "met" } else { "MISSED" }
        );
    }
}

criterion_group!(benches, frames);
criterion_main!(benches);
