use reqwest::StatusCode;
use serde_json::json;

use crate::helpers::spawn_app;

#[tokio::test]
async fn data_survives_a_restart() {
    let mut app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "guitar", &["E1"]).await;
    let readings = json!([
        {"epc": "E1", "reader": "r1", "rssi_dbm": -60.0},
        {"epc": "E1", "reader": "r2", "rssi_dbm": -60.0},
    ]);
    assert_eq!(
        app.post_readings(site, readings).await.status(),
        StatusCode::ACCEPTED
    );
    let before = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;

    app.restart().await;

    assert_eq!(
        app.get_ok(&format!("/api/v1/sites/{site}")).await["name"],
        "lab"
    );
    assert_eq!(
        app.get_ok(&format!("/api/v1/sites/{site}/readers"))
            .await
            .as_array()
            .unwrap()
            .len(),
        2
    );
    assert_eq!(
        app.get_ok(&format!("/api/v1/sites/{site}/fingerprints"))
            .await
            .as_array()
            .unwrap()
            .len(),
        4
    );
    assert_eq!(
        app.get_ok(&format!("/api/v1/objects/{object}")).await["tags"],
        json!(["E1"])
    );
    // The stored fix comes back; what it knows of motion and freshness starts over.
    let after = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    for key in ["x", "y", "z", "error_m", "source", "timestamp"] {
        assert_eq!(after[key], before[key], "{key}: {after} vs {before}");
    }
    assert_eq!(after["state"], "unknown", "{after}");
    // and it still locates
    let fix = app
        .post_ok(
            &format!("/api/v1/sites/{site}/locate"),
            &json!({"rssi": {"r1": -40, "r2": -80}}),
            StatusCode::OK,
        )
        .await;
    assert_eq!(
        (fix["x"].as_f64().unwrap(), fix["y"].as_f64().unwrap()),
        (0.0, 0.0)
    );
}

#[tokio::test]
async fn a_capture_cut_by_a_restart_is_failed_not_lost() {
    let mut app = spawn_app().await;
    let site = app.create_site("lab").await;
    app.create_reader(site, "r1", 0.0, 0.0).await;
    let body = json!({"epc": "E", "x": 1, "y": 1, "duration_ms": 60000});
    let id = app
        .post_ok(
            &format!("/api/v1/sites/{site}/captures"),
            &body,
            StatusCode::ACCEPTED,
        )
        .await["id"]
        .as_i64()
        .unwrap();
    app.restart().await;
    let capture = app
        .get_ok(&format!("/api/v1/sites/{site}/captures/{id}"))
        .await;
    assert_eq!(capture["status"], "failed");
    assert!(capture["error"].as_str().unwrap().contains("restarted"));
}

/// Regression: a location saved with a far-future date (before such dates were refused) froze
/// the object across restarts, since no present fix replaces a newer one.
#[tokio::test]
async fn a_future_dated_stored_location_does_not_freeze_the_object() {
    let mut app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "guitar", &["E1"]).await;
    app.state()
        .store
        .save_location(&tagsight::store::StoredLocation {
            object_id: object,
            x: 4.0,
            y: 2.0,
            z: 0.0,
            error_m: 1.0,
            source: tagsight::fusion::FixSource::Rfid,
            timestamp: "9999-01-01T00:00:00Z".parse().unwrap(),
            frame_id: None,
            camera_id: None,
        })
        .await
        .unwrap();

    app.restart().await;

    let readings = json!([
        {"epc": "E1", "reader": "r1", "rssi_dbm": -60.0},
        {"epc": "E1", "reader": "r2", "rssi_dbm": -60.0},
    ]);
    app.post_readings(site, readings).await;
    let location = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert_eq!(
        (location["x"].as_f64(), location["y"].as_f64()),
        (Some(2.0), Some(0.0)),
        "{location}"
    );
}
