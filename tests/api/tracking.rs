//! The tracker through the API: answers carry state, since, confidence and age; a camera fix
//! holds while only RFID is heard; a site tunes itself and its fill follows its survey.

use chrono::{Duration, Utc};
use reqwest::StatusCode;
use serde_json::{Value, json};
use tagsight::fusion::{FixSource, LocationFix};
use tagsight::tracking::FixOrigin;

use crate::helpers::{TestApp, assert_problem, spawn_app};

const HOTELPITT_CSV: &str = include_str!("../fixtures/anyplace-hotelpitt/floor0-fingerprints.csv");
/// The better of the two leave-one-out references on HOTELPITT floor 0: the penalty default.
const HOTELPITT_BEST_REFERENCE_M: f64 = 2.39;

/// One second of readings of `epc` near the fingerprint of (2, 0), starting `at`.
fn second_at(epc: &str, at: chrono::DateTime<Utc>, jitter_db: f64) -> Value {
    let readings: Vec<Value> = (0..4)
        .flat_map(|i| {
            let t = (at + Duration::milliseconds(i * 250)).to_rfc3339();
            let wobble = if i % 2 == 0 { jitter_db } else { -jitter_db };
            [
                json!({"epc": epc, "reader": "r1", "rssi_dbm": -60.0 + wobble, "timestamp": t}),
                json!({"epc": epc, "reader": "r2", "rssi_dbm": -60.0 - wobble, "timestamp": t}),
            ]
        })
        .collect();
    Value::Array(readings)
}

async fn location(app: &TestApp, object: i64) -> Value {
    app.get_ok(&format!("/api/v1/objects/{object}/location"))
        .await
}

#[tokio::test]
async fn answers_say_state_since_confidence_and_age() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "guitar", &["E1"]).await;
    let start = Utc::now() - Duration::seconds(20);
    for s in 0..10 {
        let response = app
            .post_readings(site, second_at("E1", start + Duration::seconds(s), 1.0))
            .await;
        assert_eq!(response.status(), StatusCode::ACCEPTED);
    }
    let answer = location(&app, object).await;
    assert_eq!(answer["state"], "stationary", "{answer}");
    let confidence = answer["confidence"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&confidence), "{answer}");
    let age = answer["age_s"].as_f64().unwrap();
    assert!(age >= 0.0, "{answer}");
    let since: chrono::DateTime<Utc> = answer["since"].as_str().unwrap().parse().unwrap();
    let newest: chrono::DateTime<Utc> = answer["timestamp"].as_str().unwrap().parse().unwrap();
    let first_read = start - Duration::milliseconds(1);
    assert!(since >= first_read && since <= newest, "{answer}");
}

#[tokio::test]
async fn a_camera_fix_holds_while_only_rfid_is_heard() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "guitar", &["E1"]).await;
    let start = Utc::now() - Duration::seconds(40);
    for s in 0..5 {
        app.post_readings(site, second_at("E1", start + Duration::seconds(s), 1.0))
            .await;
    }
    // The camera sees it 0.6 m from where RFID puts it.
    let runtime = app.state().tracker.runtime(site).await.unwrap().unwrap();
    let fix = LocationFix {
        x: 1.4,
        y: 0.4,
        z: 0.5,
        error_m: 0.08,
        source: FixSource::Depth,
        timestamp_ms: (start + Duration::seconds(5)).timestamp_millis(),
    };
    let origin = FixOrigin {
        frame_id: Some(1),
        camera_id: Some(1),
    };
    app.state()
        .tracker
        .offer_vision(&runtime, object, fix, 0.95, origin)
        .await
        .unwrap();
    for s in 5..35 {
        app.post_readings(site, second_at("E1", start + Duration::seconds(s), 2.0))
            .await;
        let answer = location(&app, object).await;
        let (x, y) = (answer["x"].as_f64().unwrap(), answer["y"].as_f64().unwrap());
        assert!(
            (x - 1.4).hypot(y - 0.4) < 0.2,
            "second {s}: RFID alone moved a camera fix: {answer}"
        );
        assert_eq!(answer["source"], "depth", "{answer}");
    }
}

#[tokio::test]
async fn readings_carry_doppler_phase_and_channel_checked() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    app.create_object(site, "guitar", &["E1"]).await;
    let good = json!([{"epc": "E1", "reader": "r1", "rssi_dbm": -60.0,
        "doppler_hz": -1.5, "phase_rad": 3.1, "channel_index": 7}]);
    assert_eq!(
        app.post_readings(site, good).await.status(),
        StatusCode::ACCEPTED
    );
    let bad = json!([{"epc": "E1", "reader": "r1", "rssi_dbm": -60.0, "doppler_hz": 1e6}]);
    let detail = assert_problem(
        app.post_readings(site, bad).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("readings[0].doppler_hz"), "{detail}");
}

/// A HOTELPITT floor-0 site with every transmitter as a reader, sized to hold the survey.
async fn hotelpitt_site(app: &TestApp, mut body: Value) -> i64 {
    let header: Vec<&str> = HOTELPITT_CSV.lines().next().unwrap().split(',').collect();
    let (mut width, mut length) = (0.0f64, 0.0f64);
    for line in HOTELPITT_CSV.lines().skip(1) {
        let mut cells = line.split(',');
        width = width.max(cells.next().unwrap().parse().unwrap());
        length = length.max(cells.next().unwrap().parse().unwrap());
    }
    body["width_m"] = json!(width + 1.0);
    body["length_m"] = json!(length + 1.0);
    let site = app.create_site_with(body).await;
    for mac in &header[4..] {
        app.create_reader(site, mac, 0.0, 0.0).await;
    }
    let response = app
        .post_raw(
            &format!("/api/v1/sites/{site}/fingerprints/import"),
            "text/csv",
            HOTELPITT_CSV,
        )
        .await;
    assert_eq!(response.status(), StatusCode::CREATED);
    site
}

/// The weakest RSSI the survey heard.
fn weakest_heard_dbm() -> f64 {
    HOTELPITT_CSV
        .lines()
        .skip(1)
        .flat_map(|line| line.split(',').skip(4))
        .filter_map(|cell| cell.parse::<f64>().ok())
        .fold(f64::INFINITY, f64::min)
}

#[tokio::test]
async fn after_an_import_the_fill_follows_the_survey_unless_set() {
    let app = spawn_app().await;
    let site = hotelpitt_site(&app, json!({"name": "follows"})).await;
    let view = app.get_ok(&format!("/api/v1/sites/{site}")).await;
    let expected = (weakest_heard_dbm() - tagsight::rfid::FILL_MARGIN_DB).round();
    assert_eq!(view["default_rssi_dbm"].as_f64(), Some(expected), "{view}");

    let site = hotelpitt_site(&app, json!({"name": "fixed", "default_rssi_dbm": -90.0})).await;
    let view = app.get_ok(&format!("/api/v1/sites/{site}")).await;
    assert_eq!(view["default_rssi_dbm"].as_f64(), Some(-90.0), "{view}");
}

#[tokio::test]
async fn tune_applies_settings_at_least_as_good_as_the_references() {
    let app = spawn_app().await;
    let site = hotelpitt_site(&app, json!({"name": "hotelpitt"})).await;
    let report = app
        .post_ok(
            &format!("/api/v1/sites/{site}/tune"),
            &json!({}),
            StatusCode::OK,
        )
        .await;
    let before = report["before"]["mean_m"].as_f64().unwrap();
    let after = report["after"]["mean_m"].as_f64().unwrap();
    assert!(after <= before, "{report}");
    assert!(after <= HOTELPITT_BEST_REFERENCE_M, "{report}");
    assert_eq!(report["validation"], "leave_one_out", "{report}");
    let view = app.get_ok(&format!("/api/v1/sites/{site}")).await;
    for key in ["method", "k", "weighting", "missing", "default_rssi_dbm"] {
        assert_eq!(
            view[key], report["applied"][key],
            "{key}: {view} vs {report}"
        );
    }
}

#[tokio::test]
async fn tuning_a_site_without_a_survey_is_refused() {
    let app = spawn_app().await;
    let site = app.create_site("empty").await;
    let response = app
        .post(&format!("/api/v1/sites/{site}/tune"), &json!({}))
        .await;
    let detail = assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert!(detail.contains("no fingerprints"), "{detail}");
}
