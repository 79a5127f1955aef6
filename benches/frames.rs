//! Frame ingestion over HTTP on loopback with 640x480 PNG RGB + 16-bit depth pairs rendered by
//! the simulator (DESIGN section 7: >= 30 fps sustained on 2 cores, p99 upload-to-event
//! < 100 ms), and WebSocket fan-out of one event to many clients (p99 < 50 ms).

use std::io::Cursor;
use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use futures_util::StreamExt;
use image::{DynamicImage, ImageFormat};
use reqwest::multipart::{Form, Part};
use serde_json::{Value, json};
use tagsight::sim::scene::{GuitarPlacement, Scene, SceneConfig};
use tokio::sync::Mutex;

/// Frames posted at once per iteration: enough to keep both workers busy.
const IN_FLIGHT: usize = 4;
const FANOUT_CLIENTS: usize = 1000;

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
        tagsight::app::spawn(listener, &dir.path().join("bench.db"))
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
    let (site, camera) = client_runtime.block_on(async {
        let site = post(
            &client,
            format!("{base}/api/v1/sites"),
            json!({"name": "bench", "width_m": 4.8, "length_m": 2.4}),
        )
        .await;
        let site = site["id"].as_i64().unwrap();
        let body = tagsight::demo::camera_resource(&config);
        let camera = post(&client, format!("{base}/api/v1/sites/{site}/cameras"), body).await["id"]
            .as_i64()
            .unwrap();
        (site, camera)
    });
    let frame = Scene::with_guitar(
        &config,
        GuitarPlacement {
            x: 2.4,
            y: 1.2,
            yaw_rad: std::f64::consts::PI,
        },
        5,
    )
    .render();
    let rgb = png(DynamicImage::ImageRgb8(frame.rgb));
    let depth = png(DynamicImage::ImageLuma16(frame.depth));
    let frames_url = format!("{base}/api/v1/cameras/{camera}/frames?wait=true");
    let form = || {
        Form::new()
            .part("rgb", Part::bytes(rgb.clone()))
            .part("depth", Part::bytes(depth.clone()))
    };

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
    group.bench_function("upload_to_websocket_event", |b| {
        b.to_async(&client_runtime).iter_custom(|iterations| {
            let (client, url, socket) = (&client, &queued_url, socket.clone());
            let form = &form;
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
                    total += started.elapsed();
                }
                total
            }
        })
    });
    group.finish();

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
    group.bench_function("one_event_to_1000_clients", |b| {
        b.to_async(&client_runtime).iter_custom(|iterations| {
            let (bus, received, arrived) = (&bus, received.clone(), arrived.clone());
            async move {
                let mut total = Duration::ZERO;
                for i in 0..iterations {
                    let target =
                        received.load(std::sync::atomic::Ordering::Acquire) + FANOUT_CLIENTS;
                    let started = Instant::now();
                    bus.publish(site, vec![], &json!({"type": "location", "seq": i}));
                    while received.load(std::sync::atomic::Ordering::Acquire) < target {
                        arrived.notified().await;
                    }
                    total += started.elapsed();
                }
                total
            }
        })
    });
    group.finish();
    for reader in &readers {
        reader.abort();
    }
    drop(socket);
    server_runtime.block_on(server.stop()).unwrap();
}

criterion_group!(benches, frames);
criterion_main!(benches);
