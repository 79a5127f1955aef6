//! Readings ingestion over HTTP on loopback, in batches of 500 (target: >= 100k readings/s).
//!
//! The server runs in-process on its own multi-threaded runtime; the client posts batches
//! from the bench's runtime over a real TCP connection, as a reader gateway would.

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use serde_json::{Value, json};

const BATCH: usize = 500;
const READERS: usize = 4;
const OBJECTS: usize = 10;

struct Site {
    client: reqwest::Client,
    readings_url: String,
}

async fn seeded_site(base: &str) -> Site {
    let client = reqwest::Client::new();
    let post = |path: String, body: Value| {
        let client = client.clone();
        async move {
            let response = client.post(path).json(&body).send().await.unwrap();
            assert!(
                response.status().is_success(),
                "{}",
                response.text().await.unwrap()
            );
            response.json::<Value>().await.unwrap()
        }
    };
    let site = post(
        format!("{base}/api/v1/sites"),
        json!({"name": "bench", "width_m": 10.0, "length_m": 10.0}),
    )
    .await;
    let site = site["id"].as_i64().unwrap();
    for r in 0..READERS {
        let (x, y) = [(0.0, 0.0), (10.0, 0.0), (0.0, 10.0), (10.0, 10.0)][r];
        post(
            format!("{base}/api/v1/sites/{site}/readers"),
            json!({"name": format!("r{r}"), "x": x, "y": y, "z": 1.0}),
        )
        .await;
    }
    // a 0.5 m grid: 400 fingerprints with log-distance RSSI from each reader
    let mut rows = Vec::new();
    for i in 0..20 {
        for j in 0..20 {
            let (x, y) = (0.25 + 0.5 * i as f64, 0.25 + 0.5 * j as f64);
            let rssi: serde_json::Map<String, Value> = (0..READERS)
                .map(|r| {
                    let (rx, ry) = [(0.0, 0.0), (10.0, 0.0), (0.0, 10.0), (10.0, 10.0)][r];
                    let d = ((x - rx) * (x - rx) + (y - ry) * (y - ry) + 1.0f64).sqrt();
                    (format!("r{r}"), json!(-40.0 - 20.0 * d.log10()))
                })
                .collect();
            rows.push(json!({"x": x, "y": y, "rssi": rssi}));
        }
    }
    post(
        format!("{base}/api/v1/sites/{site}/fingerprints/import"),
        Value::Array(rows),
    )
    .await;
    for o in 0..OBJECTS {
        post(
            format!("{base}/api/v1/sites/{site}/objects"),
            json!({"name": format!("object-{o}"), "tags": [format!("E9C{o:04}")], "width_m": 0.4, "height_m": 1.0}),
        )
        .await;
    }
    Site {
        client,
        readings_url: format!("{base}/api/v1/sites/{site}/readings"),
    }
}

/// A batch stamped 10 ms after the previous one, as a reader streaming in real time would send.
fn batch(sequence: u64) -> String {
    let readings: Vec<Value> = (0..BATCH)
        .map(|i| {
            json!({
                "epc": format!("E9C{:04}", i % OBJECTS),
                "reader": format!("r{}", i % READERS),
                "rssi_dbm": -50.0 - (i % 17) as f64,
                "timestamp": chrono::DateTime::from_timestamp_millis(1_700_000_000_000 + sequence as i64 * 10).unwrap(),
            })
        })
        .collect();
    json!({"readings": readings}).to_string()
}

fn ingest(c: &mut Criterion) {
    let server_runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let server = server_runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        tagsight::app::spawn(listener, &dir.path().join("bench.db").into())
            .await
            .unwrap()
    });
    let base = format!("http://{}", server.addr);
    let client_runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let site = client_runtime.block_on(seeded_site(&base));

    let mut group = c.benchmark_group("readings_ingestion");
    group.throughput(Throughput::Elements(BATCH as u64));
    group.measurement_time(Duration::from_secs(8));
    let mut sequence = 0u64;
    group.bench_function("http_batch_500", |b| {
        b.to_async(&client_runtime).iter(|| {
            sequence += 1;
            let body = batch(sequence);
            let request = site
                .client
                .post(&site.readings_url)
                .header("content-type", "application/json")
                .body(body);
            async move {
                let response = request.send().await.unwrap();
                assert_eq!(response.status(), reqwest::StatusCode::ACCEPTED);
            }
        })
    });
    group.finish();
    server_runtime.block_on(server.stop()).unwrap();
}

criterion_group!(benches, ingest);
criterion_main!(benches);
