use std::time::Duration;

use reqwest::StatusCode;
use serde_json::{Value, json};

use crate::helpers::{TestApp, assert_problem, spawn_app};

async fn wait_until_finished(app: &TestApp, site: i64, id: i64) -> Value {
    for _ in 0..100 {
        let capture = app
            .get_ok(&format!("/api/v1/sites/{site}/captures/{id}"))
            .await;
        if capture["status"] != "recording" {
            return capture;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    panic!("capture {id} never finished");
}

#[tokio::test]
async fn capture_averages_live_readings_into_a_fingerprint() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    app.create_reader(site, "r1", 0.0, 0.0).await;
    app.create_reader(site, "r2", 4.0, 0.0).await;
    // The capture names the tag in lower case; readings come in upper case and with separators.
    let body = json!({"epc": "5e5e", "x": 1.2, "y": 0.8, "survey": "north", "duration_ms": 300});
    let capture = app
        .post_ok(
            &format!("/api/v1/sites/{site}/captures"),
            &body,
            StatusCode::ACCEPTED,
        )
        .await;
    assert_eq!(capture["status"], "recording");
    let id = capture["id"].as_i64().unwrap();
    let readings = json!([
        {"epc": "5E5E", "reader": "r1", "rssi_dbm": -50.0},
        {"epc": "5E-5E", "reader": "r1", "rssi_dbm": -54.0},
        {"epc": "0E0E", "reader": "r2", "rssi_dbm": -40.0},
    ]);
    app.post_readings(site, readings).await;
    let recording = app
        .get_ok(&format!("/api/v1/sites/{site}/captures/{id}"))
        .await;
    assert_eq!(recording["reads"], 2, "live progress");
    let done = wait_until_finished(&app, site, id).await;
    assert_eq!(done["status"], "done");
    assert_eq!(done["reads"], 2);
    assert_eq!(
        done["fingerprint"]["rssi"],
        json!({"r1": -52.0, "r2": null})
    );
    assert_eq!(done["fingerprint"]["survey"], "north");
    let survey = app
        .get_ok(&format!("/api/v1/sites/{site}/fingerprints"))
        .await;
    assert_eq!(survey.as_array().unwrap().len(), 1);
    assert_eq!(survey[0]["samples"], 2);
}

#[tokio::test]
async fn capture_without_readings_fails_with_a_reason() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    app.create_reader(site, "r1", 0.0, 0.0).await;
    let body = json!({"epc": "5E5E", "x": 1.0, "y": 1.0, "duration_ms": 50});
    let id = app
        .post_ok(
            &format!("/api/v1/sites/{site}/captures"),
            &body,
            StatusCode::ACCEPTED,
        )
        .await["id"]
        .as_i64()
        .unwrap();
    let failed = wait_until_finished(&app, site, id).await;
    assert_eq!(failed["status"], "failed");
    assert!(
        failed["error"].as_str().unwrap().contains("no reading"),
        "{failed}"
    );
    assert_eq!(failed["fingerprint"], json!(null));
}

#[tokio::test]
async fn capture_errors() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    let path = format!("/api/v1/sites/{site}/captures");
    let detail = assert_problem(
        app.post(&path, &json!({"epc": "E", "x": 1, "y": 1})).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("no readers"), "{detail}");
    app.create_reader(site, "r1", 0.0, 0.0).await;
    let response = app
        .post(
            &path,
            &json!({"epc": "E", "x": 1, "y": 1, "duration_ms": 0}),
        )
        .await;
    assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    let response = app
        .post(&path, &json!({"epc": "E", "x": 100, "y": 1}))
        .await;
    assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_problem(
        app.get(&format!("/api/v1/sites/{site}/captures/77")).await,
        StatusCode::NOT_FOUND,
    )
    .await;
}
