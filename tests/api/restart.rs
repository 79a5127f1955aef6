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

/// The binary on `database`, and the address it says it listens on.
fn serve(database: &std::path::Path) -> (std::process::Child, String) {
    use std::process::{Command, Stdio};

    let mut child = Command::new(env!("CARGO_BIN_EXE_tagsight"))
        .args(["serve", "--bind", "127.0.0.1:0", "--database"])
        .arg(database)
        .env("TAGSIGHT_RATE_PER_ADDRESS", "0")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("the binary runs");
    let url = crate::listening::listening_url(&mut child);
    (child, url)
}

/// A kill -9 in the middle of a stream of writes loses none that was acknowledged (#13).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_kill_9_loses_no_acknowledged_write() {
    let dir = tempfile::tempdir().unwrap();
    let database = dir.path().join("t.db");
    let (mut child, url) = serve(&database);
    let client = reqwest::Client::new();
    let writers: Vec<_> = (0..4)
        .map(|writer| {
            let (client, url) = (client.clone(), url.clone());
            tokio::spawn(async move {
                let mut acknowledged = Vec::new();
                for i in 0.. {
                    let body =
                        json!({"name": format!("w{writer}-{i}"), "width_m": 4.0, "length_m": 3.0});
                    let Ok(response) = client
                        .post(format!("{url}/api/v1/sites"))
                        .json(&body)
                        .send()
                        .await
                    else {
                        break;
                    };
                    if response.status() != StatusCode::CREATED {
                        break;
                    }
                    let Ok(site) = response.json::<serde_json::Value>().await else {
                        break;
                    };
                    acknowledged.push(site["id"].as_i64().unwrap());
                }
                acknowledged
            })
        })
        .collect();
    tokio::time::sleep(std::time::Duration::from_millis(1500)).await;
    child.kill().unwrap();
    child.wait().unwrap();
    let mut acknowledged = Vec::new();
    for writer in writers {
        acknowledged.extend(writer.await.unwrap());
    }
    assert!(
        acknowledged.len() > 20,
        "{} writes before the kill",
        acknowledged.len()
    );

    let (mut child, url) = serve(&database);
    let sites: Vec<serde_json::Value> = client
        .get(format!("{url}/api/v1/sites"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    child.kill().unwrap();
    child.wait().unwrap();
    let kept: std::collections::HashSet<i64> =
        sites.iter().map(|s| s["id"].as_i64().unwrap()).collect();
    let lost: Vec<&i64> = acknowledged
        .iter()
        .filter(|id| !kept.contains(id))
        .collect();
    assert!(
        lost.is_empty(),
        "{} of {} lost: {lost:?}",
        lost.len(),
        acknowledged.len()
    );
    println!("{} acknowledged writes, all kept", acknowledged.len());
}
