//! Reference tags: marked objects whose readings measure reader drift, which then corrects
//! every live reading of the site.

use reqwest::StatusCode;
use serde_json::{Value, json};

use crate::helpers::{TestApp, assert_problem, spawn_app};

const READERS: [(&str, f64, f64); 4] = [
    ("r1", 0.0, 0.0),
    ("r2", 4.0, 0.0),
    ("r3", 0.0, 3.0),
    ("r4", 4.0, 3.0),
];
/// Since the survey, r1 hears 8 dB quieter and r2 5 dB louder.
const DRIFT_DB: [f64; 4] = [-8.0, 5.0, 0.0, 0.0];

/// What the survey day's reader `i` heard from (x, y): 8 dB less per metre.
fn survey_rssi(i: usize, x: f64, y: f64) -> f64 {
    let (_, rx, ry) = READERS[i];
    -40.0 - 8.0 * (x - rx).hypot(y - ry)
}

/// A 4 m x 3 m site surveyed every half metre by four corner readers.
async fn drifting_site(app: &TestApp, name: &str) -> i64 {
    let site = app.create_site(name).await;
    for (reader, x, y) in READERS {
        app.create_reader(site, reader, x, y).await;
    }
    for i in 0..=8 {
        for j in 0..=6 {
            let (x, y) = (f64::from(i) * 0.5, f64::from(j) * 0.5);
            let rssi: serde_json::Map<String, Value> = READERS
                .iter()
                .enumerate()
                .map(|(r, (name, _, _))| (name.to_string(), json!(survey_rssi(r, x, y))))
                .collect();
            app.add_fingerprint(site, x, y, Value::Object(rssi)).await;
        }
    }
    site
}

/// One read per reader of a tag at (x, y), as the drifted readers hear it today.
fn drifted_reads(epc: &str, x: f64, y: f64) -> Value {
    READERS
        .iter()
        .enumerate()
        .map(|(r, (name, _, _))| {
            json!({"epc": epc, "reader": name, "rssi_dbm": survey_rssi(r, x, y) + DRIFT_DB[r]})
        })
        .collect()
}

async fn located_error(app: &TestApp, object: i64, x: f64, y: f64) -> f64 {
    let location = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    (location["x"].as_f64().unwrap() - x).hypot(location["y"].as_f64().unwrap() - y)
}

#[tokio::test]
async fn a_reference_tag_measures_reader_drift_and_corrects_other_tags() {
    let app = spawn_app().await;
    let (wallet_x, wallet_y) = (3.0, 1.0);
    let mut errors = Vec::new();
    for with_reference in [false, true] {
        let site = drifting_site(&app, if with_reference { "marked" } else { "plain" }).await;
        let anchor = app.create_object(site, "anchor", &["A0"]).await;
        let wallet = app.create_object(site, "wallet", &["B0"]).await;
        if with_reference {
            let path = format!("/api/v1/objects/{anchor}/reference");
            let mark = app.put_ok(&path, &json!({"x": 1.0, "y": 2.0})).await;
            assert_eq!(
                (mark["x"].as_f64(), mark["y"].as_f64()),
                (Some(1.0), Some(2.0))
            );
        }
        for _ in 0..20 {
            let response = app.post_readings(site, drifted_reads("A0", 1.0, 2.0)).await;
            assert_eq!(response.status(), StatusCode::ACCEPTED);
        }
        for _ in 0..5 {
            let response = app
                .post_readings(site, drifted_reads("B0", wallet_x, wallet_y))
                .await;
            assert_eq!(response.status(), StatusCode::ACCEPTED);
        }
        let view = app.get_ok(&format!("/api/v1/sites/{site}")).await;
        let offsets = view["reader_offsets"].as_array().unwrap();
        if with_reference {
            assert_eq!(offsets.len(), 4, "{view}");
            for (offset, drift) in offsets.iter().zip(DRIFT_DB) {
                assert!(
                    (offset["offset_db"].as_f64().unwrap() - drift).abs() < 1e-3,
                    "{offset}"
                );
                assert_eq!(offset["applied"], true);
                assert_eq!(offset["residuals"], 20);
            }
        } else {
            assert!(offsets.is_empty(), "no reference tag, no offsets: {view}");
        }
        errors.push(located_error(&app, wallet, wallet_x, wallet_y).await);
    }
    let [uncorrected, corrected] = errors[..] else {
        unreachable!()
    };
    assert!(corrected < 0.25, "corrected error {corrected:.2} m");
    assert!(
        corrected + 0.2 < uncorrected,
        "the drift misleads the uncorrected site: {uncorrected:.2} m vs {corrected:.2} m"
    );
}

#[tokio::test]
async fn reference_marks_are_validated_and_removed() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "anchor", &["A0"]).await;
    let path = format!("/api/v1/objects/{object}/reference");
    assert_problem(app.get(&path).await, StatusCode::NOT_FOUND).await;
    let detail = assert_problem(
        app.put(&path, &json!({"x": 9.0, "y": 1.0})).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("x must be on the site"), "{detail}");
    assert_problem(
        app.put(
            "/api/v1/objects/999/reference",
            &json!({"x": 1.0, "y": 1.0}),
        )
        .await,
        StatusCode::NOT_FOUND,
    )
    .await;
    app.put_ok(&path, &json!({"x": 1.0, "y": 1.0})).await;
    let moved = app.put_ok(&path, &json!({"x": 2.0, "y": 1.5})).await;
    assert_eq!(app.get_ok(&path).await, moved);
    assert_eq!(app.delete(&path).await.status(), StatusCode::NO_CONTENT);
    assert_problem(app.delete(&path).await, StatusCode::NOT_FOUND).await;
    app.put_ok(&path, &json!({"x": 1.0, "y": 1.0})).await;
    assert_eq!(
        app.delete(&format!("/api/v1/objects/{object}"))
            .await
            .status(),
        StatusCode::NO_CONTENT
    );
    assert_problem(app.get(&path).await, StatusCode::NOT_FOUND).await;
}
