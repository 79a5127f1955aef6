//! A real LLRP peer: llrpkit 0.3.0's reader emulator (`pip install llrpkit==0.3.0`, Python >=
//! 3.11) on a free 127.0.0.1 port, scripted with per-antenna RSSI for a tag at a known survey
//! point. The device is created through the API; the object's location, the device status
//! through a reader death and return and a server restart, and the session's end with its
//! site are checked. Also
//! `inspect`, the installer's view of the same reader.

use std::time::Duration;

use reqwest::StatusCode;
use serde_json::{Value, json};
use tagsight::ingest::llrp::inspect;
use tagsight::ingest::llrp::session::{self, SessionConfig, SessionState};
use tokio::sync::mpsc;
use tokio::time::{Instant, sleep};

use crate::helpers::{TestApp, spawn_app};
use crate::llrp_emulator::{Emulator, require_llrpkit};

const TAG: &str = "E2000017010B016210000001";

/// The tag sits at the survey point (4, 0): antenna 1 feeds r1, antenna 2 feeds r2, and
/// antenna 3 is mapped to nothing. All values are above the emulator's -72 dBm visibility
/// limit with room for its 1.5 dB noise.
const SCRIPT: [(&str, u16, f64); 3] = [(TAG, 1, -66.0), (TAG, 2, -44.0), (TAG, 3, -50.0)];

/// (x, y, r1 dBm, r2 dBm): r1 at (0, 0) and r2 at (4, 0), each 10 dB weaker or stronger than
/// its neighbour, so that swapping the antennas would put the tag at (0, 0) instead.
const SURVEY: [(f64, f64, f64, f64); 4] = [
    (0.0, 0.0, -44.0, -66.0),
    (2.0, 0.0, -55.0, -55.0),
    (4.0, 0.0, -66.0, -44.0),
    (2.0, 2.0, -60.0, -60.0),
];

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Polls GET `path` until `ok` holds for its JSON, for at most `within`; returns that JSON.
async fn poll(
    app: &TestApp,
    path: &str,
    what: &str,
    within: Duration,
    ok: impl Fn(&Value) -> bool,
) -> Value {
    let deadline = Instant::now() + within;
    loop {
        let response = app.get(path).await;
        let body: Value = response.json().await.unwrap_or(Value::Null);
        if ok(&body) {
            return body;
        }
        assert!(
            Instant::now() < deadline,
            "{what} within {within:?}: {body}"
        );
        sleep(Duration::from_millis(50)).await;
    }
}

async fn llrp_site(app: &TestApp) -> i64 {
    // k = 1: the fix is the nearest fingerprint itself.
    let site = app
        .create_site_with(json!({"name": "dock", "width_m": 4.0, "length_m": 3.0, "k": 1}))
        .await;
    app.create_reader(site, "r1", 0.0, 0.0).await;
    app.create_reader(site, "r2", 4.0, 0.0).await;
    for (x, y, r1, r2) in SURVEY {
        app.add_fingerprint(site, x, y, json!({"r1": r1, "r2": r2}))
            .await;
    }
    site
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_llrp_reader_locates_a_tag_and_its_device_survives_the_reader_dying() {
    require_llrpkit();
    let mut app = spawn_app().await;
    let site = llrp_site(&app).await;
    // Registered in lower case, as sllurp and reader CSV exports print it; the reader reports
    // upper case (regression: the two never matched).
    let object = app
        .create_object(site, "cart", &[&TAG.to_ascii_lowercase()])
        .await;
    let port = free_port();
    let emulator = Emulator::start(port, &SCRIPT);

    let body = json!({"name": "speedway", "kind": "llrp", "host": "127.0.0.1", "port": port,
                      "antennas": {"1": "r1", "2": "r2"}});
    let device = app
        .post_ok(
            &format!("/api/v1/sites/{site}/devices"),
            &body,
            StatusCode::CREATED,
        )
        .await;
    let id = device["id"].as_i64().unwrap();
    let device_path = format!("/api/v1/devices/{id}");
    poll(
        &app,
        &device_path,
        "connected",
        Duration::from_secs(10),
        |d| d["status"] == "connected",
    )
    .await;

    // The scripted RSSI is the fingerprint of (4, 0).
    let location_path = format!("/api/v1/objects/{object}/location");
    let location = poll(
        &app,
        &location_path,
        "a location",
        Duration::from_secs(5),
        |l| l["x"].is_number(),
    )
    .await;
    assert_eq!(
        (&location["x"], &location["y"], &location["source"]),
        (&json!(4.0), &json!(0.0), &json!("rfid")),
        "{location}"
    );
    let status = app.get_ok(&device_path).await;
    assert!(status["reads_total"].as_u64().unwrap() > 0, "{status}");
    assert!(status["reads_per_s"].as_f64().unwrap() > 0.0, "{status}");
    assert!(status["last_report_at"].is_string(), "{status}");
    assert_eq!(status["last_error"], Value::Null);
    let counts = app.state().llrp.feed_counts(id).expect("a running session");
    assert!(
        counts.unmapped > 0 && counts.fed > 0,
        "antenna 3 is counted, not fed: {counts:?}"
    );

    // The reader dies: the device says so.
    emulator.kill();
    let failed = poll(&app, &device_path, "error", Duration::from_secs(5), |d| {
        d["status"] == "error"
    })
    .await;
    assert!(failed["last_error"].is_string(), "{failed}");
    let reads_before = failed["reads_total"].as_u64().unwrap();

    // It comes back on the same port: tagsight reconnects by itself and reads resume.
    let emulator = Emulator::start(port, &SCRIPT);
    poll(
        &app,
        &device_path,
        "reconnected and reading",
        Duration::from_secs(15),
        |d| d["status"] == "connected" && d["reads_total"].as_u64() > Some(reads_before),
    )
    .await;
    let resumed = app.get_ok(&device_path).await;
    assert_eq!(resumed["last_error"], Value::Null, "{resumed}");

    // A restart closes the session cleanly and the new server connects at start. Its first
    // batch waits for the site's runtime (loaded from the store, the survey's leave-one-out
    // run), which can take seconds in a debug build while the other tests load the machine.
    tokio::time::timeout(Duration::from_secs(10), app.restart())
        .await
        .expect("the server restarts");
    poll(
        &app,
        &device_path,
        "connected after the restart",
        Duration::from_secs(30),
        |d| d["status"] == "connected" && d["reads_total"].as_u64() > Some(0),
    )
    .await;

    // Deleting the site cascades to the device: its session ends and the reader is free for
    // another client (the emulator serves one at a time).
    assert_eq!(
        app.delete(&format!("/api/v1/sites/{site}")).await.status(),
        StatusCode::NO_CONTENT
    );
    let deadline = Instant::now() + Duration::from_secs(5);
    while app.state().llrp.is_running(id) {
        assert!(Instant::now() < deadline, "the session outlived its site");
        sleep(Duration::from_millis(50)).await;
    }
    let (sender, _reads) = mpsc::channel(4096);
    let other = session::spawn(SessionConfig::new("127.0.0.1", port), sender);
    let deadline = Instant::now() + Duration::from_secs(10);
    while other.status.snapshot().state != SessionState::Connected {
        assert!(
            Instant::now() < deadline,
            "the reader never became free: {:?}",
            other.status.snapshot()
        );
        sleep(Duration::from_millis(50)).await;
    }
    other.stop().await;

    tokio::time::timeout(Duration::from_secs(10), app.stop())
        .await
        .expect("the server stops");
    drop(emulator);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_device_deleted_through_the_api_lets_go_of_its_reader() {
    require_llrpkit();
    let app = spawn_app().await;
    let site = llrp_site(&app).await;
    let port = free_port();
    let _emulator = Emulator::start(port, &SCRIPT);
    let body = json!({"name": "speedway", "kind": "llrp", "host": "127.0.0.1", "port": port,
                      "antennas": {"1": "r1"}});
    let device = app
        .post_ok(
            &format!("/api/v1/sites/{site}/devices"),
            &body,
            StatusCode::CREATED,
        )
        .await;
    let device_path = format!("/api/v1/devices/{}", device["id"]);
    poll(
        &app,
        &device_path,
        "connected",
        Duration::from_secs(10),
        |d| d["status"] == "connected",
    )
    .await;
    assert_eq!(
        app.delete(&device_path).await.status(),
        StatusCode::NO_CONTENT
    );
    // The same reader under a new device: it connects, so the old connection was closed.
    let again = app
        .post_ok(
            &format!("/api/v1/sites/{site}/devices"),
            &json!({"name": "speedway-2", "kind": "llrp", "host": "127.0.0.1", "port": port,
                    "antennas": {"1": "r1"}}),
            StatusCode::CREATED,
        )
        .await;
    poll(
        &app,
        &format!("/api/v1/devices/{}", again["id"]),
        "the new device connected",
        Duration::from_secs(10),
        |d| d["status"] == "connected" && d["reads_total"].as_u64() > Some(0),
    )
    .await;
    tokio::time::timeout(Duration::from_secs(10), app.stop())
        .await
        .expect("the server stops");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn inspect_prints_every_read_and_sums_up_per_antenna() {
    require_llrpkit();
    let port = free_port();
    let _emulator = Emulator::start(port, &SCRIPT);
    let config = inspect::target_config(&format!("127.0.0.1:{port}")).unwrap();
    let mut out = Vec::new();
    let summary = inspect::inspect(config, Duration::from_millis(1500), &mut out)
        .await
        .expect("the emulator answers");
    let text = String::from_utf8(out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len() as u64, summary.reads_total);
    assert!(summary.reads_total >= 30, "{summary}");
    for line in &lines {
        // EPC, "antenna", id, RSSI, "dBm", time
        let fields: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(fields.len(), 6, "{line}");
        assert_eq!((fields[0], fields[1], fields[4]), (TAG, "antenna", "dBm"));
        assert!(
            chrono::DateTime::parse_from_rfc3339(fields[5]).is_ok(),
            "{line}"
        );
    }
    assert_eq!(summary.distinct_tags, 1);
    let antennas: Vec<u16> = summary.antennas.iter().map(|a| a.antenna_id).collect();
    assert_eq!(antennas, vec![1, 2, 3], "{summary}");
    for (antenna, (_, _, scripted_dbm)) in summary.antennas.iter().zip(SCRIPT) {
        // The emulator's noise is sigma 1.5 dB; a mean of 10+ reads lies well within 1.5 dB.
        assert!(
            (antenna.mean_rssi_dbm - scripted_dbm).abs() < 1.5,
            "{summary}"
        );
    }
    assert_eq!(summary.connections, 1);
    assert!(summary.listened >= Duration::from_millis(1500));
    assert!(summary.to_string().contains(" reads of 1 tags in "));
}
