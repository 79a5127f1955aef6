//! Memory under a flood of new EPCs (#13: 20 s of them once took the RSS from 19 MB to 2.1 GB).
//!
//! Ignored by default: it measures the whole test process, so it runs alone, in release:
//! `cargo test --release --test api memory -- --ignored --nocapture`.

use reqwest::StatusCode;
use serde_json::{Value, json};
use tagsight::app::Settings;
use tagsight::limits::RateLimit;

use crate::helpers::spawn_app_with;

/// The brief's flood: 100k EPCs no object carries, 4 readings each.
const UNKNOWN_EPCS: usize = 100_000;
const READERS: usize = 4;
/// Readings per request: the API's largest batch.
const BATCH: usize = 10_000;
/// What the flood may add to the resident set.
const MAX_GROWTH_MB: f64 = 100.0;

/// The process's resident set in MB, from /proc (Linux).
fn rss_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("a VmRSS line");
    kb / 1024.0
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "measures the process RSS; run alone, in release"]
async fn a_flood_of_unknown_epcs_keeps_memory_bounded() {
    let app = spawn_app_with(Settings {
        rate_per_address: RateLimit::OFF,
        ..Settings::default()
    })
    .await;
    let site = app.create_site("flood").await;
    for r in 0..READERS {
        app.create_reader(site, &format!("r{r}"), r as f64, 0.0)
            .await;
    }
    app.create_object(site, "keys", &["AAAA"]).await;
    let now = chrono::Utc::now().to_rfc3339();
    let readings: Vec<Value> = (0..UNKNOWN_EPCS)
        .flat_map(|i| {
            let now = now.clone();
            (0..READERS).map(move |r| {
                json!({"epc": format!("{i:024X}"), "reader": format!("r{r}"), "rssi_dbm": -60.0, "timestamp": now})
            })
        })
        .collect();
    // Warm up allocator pools and connections with one batch before the baseline.
    let warm = app
        .post_readings(site, Value::Array(readings[..BATCH].to_vec()))
        .await;
    assert_eq!(warm.status(), StatusCode::ACCEPTED);
    let before = rss_mb();
    let mut unknown = 0;
    for batch in readings.chunks(BATCH) {
        let response = app.post_readings(site, Value::Array(batch.to_vec())).await;
        assert_eq!(response.status(), StatusCode::ACCEPTED);
        unknown += response.json::<Value>().await.unwrap()["unknown_epc"]
            .as_u64()
            .unwrap();
    }
    let after = rss_mb();
    assert_eq!(
        unknown as usize,
        UNKNOWN_EPCS * READERS,
        "every reading counted"
    );
    assert_eq!(app.state().tracker.tracked_objects(), 0, "none tracked");
    let growth = after - before;
    println!(
        "{} readings of {UNKNOWN_EPCS} unknown EPCs: RSS {before:.1} MB -> {after:.1} MB (+{growth:.1} MB)",
        UNKNOWN_EPCS * READERS
    );
    assert!(growth < MAX_GROWTH_MB, "RSS grew by {growth:.1} MB");
}
