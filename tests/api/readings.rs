use reqwest::StatusCode;
use serde_json::{Value, json};

use crate::helpers::{assert_problem, spawn_app};

/// Readings of `epc` with the fingerprint of (2,0), stamped `at`.
fn at_two_zero(epc: &str, at: &str) -> Value {
    json!([
        {"epc": epc, "reader": "r1", "rssi_dbm": -60.0, "timestamp": at},
        {"epc": epc, "reader": "r2", "rssi_dbm": -60.0, "timestamp": at},
    ])
}

#[tokio::test]
async fn readings_locate_the_object() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "guitar", &["E1"]).await;
    let response = app
        .post_readings(site, at_two_zero("E1", "2026-01-01T10:00:00Z"))
        .await;
    assert_eq!(response.status(), StatusCode::ACCEPTED);
    assert_eq!(
        response.json::<Value>().await.unwrap(),
        json!({"accepted": 2, "unknown_epc": 0, "dropped": 0})
    );
    let location = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert_eq!(
        (
            location["x"].as_f64().unwrap(),
            location["y"].as_f64().unwrap()
        ),
        (2.0, 0.0)
    );
    assert_eq!(location["source"], "rfid");
    assert_eq!(location["timestamp"], "2026-01-01T10:00:00Z");
    let listed = app
        .get_ok(&format!("/api/v1/sites/{site}/objects?name=guitar"))
        .await;
    assert_eq!(listed[0]["location"]["x"], 2.0);
}

/// The tracker runs on the readings' clock: a tag heard elsewhere five seconds later (by its
/// timestamps, not by when they arrive) is followed in the next answer.
#[tokio::test]
async fn a_move_shows_in_the_next_answer_on_the_readings_clock() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "guitar", &["E1"]).await;
    app.post_readings(site, at_two_zero("E1", "2026-01-01T10:00:00Z"))
        .await;
    // Five seconds later by the readings' clock, the tag sits at (0,0).
    let readings = json!([
        {"epc": "E1", "reader": "r1", "rssi_dbm": -40.0, "timestamp": "2026-01-01T10:00:05Z"},
        {"epc": "E1", "reader": "r2", "rssi_dbm": -80.0, "timestamp": "2026-01-01T10:00:05Z"},
    ]);
    app.post_readings(site, readings).await;
    let location = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    let (x, y) = (
        location["x"].as_f64().unwrap(),
        location["y"].as_f64().unwrap(),
    );
    assert!(x.hypot(y) < 0.1, "{location}");
    assert_ne!(location["state"], "stationary", "{location}");
}

#[tokio::test]
async fn two_tags_average_their_fixes() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "guitar", &["E1", "E2"]).await;
    let mut readings = at_two_zero("E1", "2026-01-01T10:00:00Z");
    readings.as_array_mut().unwrap().extend([
        json!({"epc": "E2", "reader": "r1", "rssi_dbm": -60.0, "timestamp": "2026-01-01T10:00:00Z"}),
        json!({"epc": "E2", "reader": "r2", "rssi_dbm": -85.0, "timestamp": "2026-01-01T10:00:00Z"}),
    ]);
    app.post_readings(site, readings).await;
    // E1 matches (2,0) exactly, E2 matches (0,2): the object is at their mean (1,1).
    let location = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert_eq!(
        (
            location["x"].as_f64().unwrap(),
            location["y"].as_f64().unwrap()
        ),
        (1.0, 1.0)
    );
}

#[tokio::test]
async fn bad_readings_reject_the_whole_batch() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "guitar", &["E1"]).await;
    #[rustfmt::skip]
    let cases = [
        (json!([{"epc": "E1", "reader": "r1", "rssi_dbm": -60}, {"epc": "E1", "reader": "r7", "rssi_dbm": -60}]), "readings[1].reader"),
        (json!([{"epc": "E1", "reader": "r1", "rssi_dbm": -121}]), "readings[0].rssi_dbm"),
        (json!([{"epc": "E1", "reader": "r1", "rssi_dbm": 5}]), "readings[0].rssi_dbm"),
        (json!([{"epc": "", "reader": "r1", "rssi_dbm": -50}]), "readings[0].epc"),
        (json!([{"epc": "E1", "reader": "r1", "rssi_dbm": -50}, {"epc": "XY", "reader": "r1", "rssi_dbm": -50}]), "readings[1].epc"),
        (json!([{"epc": "E1", "reader": "r1", "rssi_dbm": -50, "timestamp": "2999-01-01T00:00:00Z"}]), "readings[0].timestamp"),
        (json!([{"epc": "E1", "reader": "r1", "rssi_dbm": -50, "timestamp": "yesterday"}]), "timestamp"),
    ];
    for (readings, expected) in cases {
        let detail = assert_problem(
            app.post_readings(site, readings.clone()).await,
            StatusCode::UNPROCESSABLE_ENTITY,
        )
        .await;
        assert!(detail.contains(expected), "{readings}: {detail}");
    }
    let response = app
        .post_raw(
            &format!("/api/v1/sites/{site}/readings"),
            "application/json",
            r#"{"readings":[{"epc":"E1","reader":"r1","rssi_dbm":NaN}]}"#,
        )
        .await;
    assert_problem(response, StatusCode::BAD_REQUEST).await;
    assert_problem(
        app.get(&format!("/api/v1/objects/{object}/location")).await,
        StatusCode::NOT_FOUND,
    )
    .await;
    assert_problem(
        app.post_readings(999, json!([])).await,
        StatusCode::NOT_FOUND,
    )
    .await;
}

#[tokio::test]
async fn readings_of_unknown_tags_are_counted() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let response = app
        .post_readings(site, at_two_zero("5A5A", "2026-01-01T10:00:00Z"))
        .await;
    assert_eq!(
        response.json::<Value>().await.unwrap(),
        json!({"accepted": 0, "unknown_epc": 2, "dropped": 0})
    );
}

/// Regression: an object registered with a lower-case EPC (as sllurp and reader CSV exports
/// print it) was never located from the upper-case EPCs that readers report.
#[tokio::test]
async fn every_spelling_of_an_epc_is_the_same_tag() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app
        .create_object(site, "guitar", &["303435fc8803d056d15b963f"])
        .await;
    let stored = app.get_ok(&format!("/api/v1/objects/{object}")).await;
    assert_eq!(stored["tags"], json!(["303435FC8803D056D15B963F"]));
    let response = app
        .post_readings(
            site,
            at_two_zero("3034-35FC-8803-D056-D15B-963F", "2026-01-01T10:00:00Z"),
        )
        .await;
    assert_eq!(
        response.json::<Value>().await.unwrap(),
        json!({"accepted": 2, "unknown_epc": 0, "dropped": 0})
    );
    let location = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert_eq!(location["x"].as_f64(), Some(2.0));
    // The upper-case spelling is the same tag, so it cannot go on a second object.
    let duplicate = app
        .post(
            &format!("/api/v1/sites/{site}/objects"),
            &json!({"name": "case", "tags": ["303435FC8803D056D15B963F"], "width_m": 0.4, "height_m": 1.0}),
        )
        .await;
    assert_problem(duplicate, StatusCode::CONFLICT).await;
    let not_hex = app
        .post(
            &format!("/api/v1/sites/{site}/objects"),
            &json!({"name": "case", "tags": ["tag-one"], "width_m": 0.4, "height_m": 1.0}),
        )
        .await;
    let detail = assert_problem(not_hex, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert!(detail.contains("tags[0]"), "{detail}");
}

/// Regression: one reading dated 9999-01-01 froze the object's location, because no present
/// fix ever replaces a newer one, and the batch was still answered as accepted.
#[tokio::test]
async fn future_dated_readings_are_refused() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "guitar", &["E1"]).await;
    let detail = assert_problem(
        app.post_readings(site, at_two_zero("E1", "9999-01-01T00:00:00Z"))
            .await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("readings[0].timestamp"), "{detail}");
    assert_problem(
        app.get(&format!("/api/v1/objects/{object}/location")).await,
        StatusCode::NOT_FOUND,
    )
    .await;
    // A present reading still locates it.
    let now = chrono::Utc::now().to_rfc3339();
    app.post_readings(site, at_two_zero("E1", &now)).await;
    let location = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert_eq!(location["x"].as_f64(), Some(2.0));
}
