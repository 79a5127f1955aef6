use reqwest::StatusCode;
use serde_json::{Value, json};

use crate::helpers::{assert_problem, spawn_app};

#[tokio::test]
async fn devices_map_antennas_to_readers() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let path = format!("/api/v1/sites/{site}/devices");
    let body = json!({"name": "r700", "kind": "impinj-iot", "host": "impinj-13-F8-F5.local", "antennas": {"1": "r1", "2": "r2"}});
    let device = app.post_ok(&path, &body, StatusCode::CREATED).await;
    assert_eq!(
        device["port"],
        Value::Null,
        "tagsight never dials a push device"
    );
    assert_eq!(
        device["webhook_path"],
        format!("/api/v1/devices/{}/impinj", device["id"])
    );
    assert_eq!(device["enabled"], true);
    assert_eq!(device["status"], "waiting", "no event yet");
    assert_eq!(device["reads_total"], 0);
    let id = device["id"].as_i64().unwrap();
    assert_eq!(app.get_ok(&path).await.as_array().unwrap().len(), 1);
    assert_problem(app.post(&path, &body).await, StatusCode::CONFLICT).await;
    #[rustfmt::skip]
    let cases = [
        (json!({"name": "a", "kind": "zebra", "antennas": {"1": "r1"}}), "kind"),
        (json!({"name": "a", "kind": "llrp", "antennas": {"1": "r1"}}), "host"),
        (json!({"name": "a", "kind": "impinj-iot", "antennas": {"one": "r1"}}), "antenna id"),
        (json!({"name": "a", "kind": "impinj-iot", "antennas": {"1": "r9"}}), "unknown reader"),
        (json!({"name": "a", "kind": "impinj-iot", "antennas": {}}), "at least one"),
        (json!({"name": "a", "kind": "llrp", "host": "10.0.0.9", "antennas": {"1": "r1"}, "mqtt_topic": "t"}), "mqtt_topic is for impinj-iot"),
        (json!({"name": "a", "kind": "impinj-iot", "antennas": {"1": "r1"}, "mqtt_topic": "readers/+"}), "wildcards"),
        (json!({"name": "a", "kind": "impinj-iot", "antennas": {"1": "r1"}, "mqtt_topic": ""}), "1 to 256 bytes"),
        (json!({"name": "a", "kind": "impinj-iot", "antennas": {"1": "r1"}, "mqtt_topic": " t"}), "space"),
    ];
    for (body, expected) in cases {
        let detail = assert_problem(
            app.post(&path, &body).await,
            StatusCode::UNPROCESSABLE_ENTITY,
        )
        .await;
        assert!(detail.contains(expected), "{body}: {detail}");
    }
    assert_eq!(
        app.delete(&format!("/api/v1/devices/{id}")).await.status(),
        StatusCode::NO_CONTENT
    );
    assert_problem(
        app.get(&format!("/api/v1/devices/{id}")).await,
        StatusCode::NOT_FOUND,
    )
    .await;
}

#[tokio::test]
async fn an_mqtt_topic_names_one_device() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let path = format!("/api/v1/sites/{site}/devices");
    let body = json!({"name": "r700", "kind": "impinj-iot", "antennas": {"1": "r1"}, "mqtt_topic": "impinj/r700/events"});
    let device = app.post_ok(&path, &body, StatusCode::CREATED).await;
    assert_eq!(device["mqtt_topic"], "impinj/r700/events");
    let again = json!({"name": "r720", "kind": "impinj-iot", "antennas": {"1": "r1"}, "mqtt_topic": "impinj/r700/events"});
    let detail = assert_problem(app.post(&path, &again).await, StatusCode::CONFLICT).await;
    assert!(detail.contains("MQTT topic"), "{detail}");
    let webhook = json!({"name": "r720", "kind": "impinj-iot", "antennas": {"1": "r1"}});
    let device = app.post_ok(&path, &webhook, StatusCode::CREATED).await;
    assert_eq!(device["mqtt_topic"], Value::Null);
}

fn event(host: &str, antenna: u16, epc: &str, cdbm: i32) -> Value {
    json!({"timestamp": "2026-01-01T10:00:00Z", "hostname": host, "eventType": "tagInventory",
           "tagInventoryEvent": {"epcHex": epc, "antennaPort": antenna, "peakRssiCdbm": cdbm}})
}

#[tokio::test]
async fn impinj_events_locate_objects() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app
        .create_object(site, "guitar", &["E2801190A5021F80055817CA"])
        .await;
    let body = json!({"name": "r700", "kind": "impinj-iot", "host": "impinj-13-F8-F5.local", "antennas": {"1": "r1", "2": "r2"}});
    let device = app
        .post_ok(
            &format!("/api/v1/sites/{site}/devices"),
            &body,
            StatusCode::CREATED,
        )
        .await;
    let path = format!("/api/v1/sites/{site}/readings/impinj");

    // webhook: a JSON array; the fingerprint of (2,0) is -60/-60 dBm
    let webhook = json!([
        event("impinj-13-f8-f5", 1, "e2801190a5021f80055817ca", -6000),
        event("impinj-13-f8-f5", 2, "E2801190A5021F80055817CA", -6000),
        event("impinj-13-f8-f5", 3, "E2801190A5021F80055817CA", -6000),
        event("another-reader", 1, "E2801190A5021F80055817CA", -6000),
        json!({"timestamp": "2026-01-01T10:00:00Z", "hostname": "impinj-13-f8-f5", "inventoryStatusEvent": {}}),
    ]);
    let accepted = app.post_ok(&path, &webhook, StatusCode::ACCEPTED).await;
    assert_eq!(accepted, json!({"accepted": 2, "unknown": 2, "ignored": 1}));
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

    // NDJSON: one event a line, with the stream's blank keepalive lines; now at (0,0)
    let mut a = event("impinj-13-f8-f5", 1, "E2801190A5021F80055817CA", -4000);
    let mut b = event("impinj-13-f8-f5", 2, "E2801190A5021F80055817CA", -8000);
    a["timestamp"] = json!("2026-01-01T10:00:05Z");
    b["timestamp"] = json!("2026-01-01T10:00:05Z");
    let ndjson = format!("{a}\r\n\r\n{b}\r\n");
    let response = app.post_raw(&path, "application/x-ndjson", ndjson).await;
    assert_eq!(response.status(), StatusCode::ACCEPTED);
    let location = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    let (x, y) = (
        location["x"].as_f64().unwrap(),
        location["y"].as_f64().unwrap(),
    );
    assert!(x.hypot(y) < 0.1, "the tracker follows the move: {location}");

    let status = app
        .get_ok(&format!("/api/v1/devices/{}", device["id"]))
        .await;
    assert_eq!(status["status"], "receiving");
    assert_eq!(status["reads_total"], 4);
    assert!(status["last_report_at"].is_string());

    assert_problem(
        app.post_raw(&path, "application/json", "[{").await,
        StatusCode::BAD_REQUEST,
    )
    .await;
    let loud = json!([event("impinj-13-f8-f5", 1, "E2801190A5021F80055817CA", 500)]);
    assert_problem(
        app.post(&path, &loud).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
}

#[tokio::test]
async fn a_device_webhook_needs_no_hostname_match() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app
        .create_object(site, "guitar", &["E2801190A5021F80055817CA"])
        .await;
    let devices = format!("/api/v1/sites/{site}/devices");
    let body = json!({"name": "r700", "kind": "impinj-iot", "antennas": {"1": "r1", "2": "r2"}});
    let device = app.post_ok(&devices, &body, StatusCode::CREATED).await;
    let webhook = device["webhook_path"].as_str().unwrap().to_owned();
    // The reader names itself by its serial, not by the device's name or host.
    let events = json!([
        event("SpeedwayR-11-22-33", 1, "e2801190a5021f80055817ca", -6000),
        event("SpeedwayR-11-22-33", 2, "E2801190A5021F80055817CA", -6000),
        event("SpeedwayR-11-22-33", 9, "E2801190A5021F80055817CA", -6000),
    ]);
    let site_route = format!("/api/v1/sites/{site}/readings/impinj");
    let by_host = app
        .post_ok(&site_route, &events, StatusCode::ACCEPTED)
        .await;
    assert_eq!(
        (by_host["accepted"].as_u64(), by_host["unknown"].as_u64()),
        (Some(0), Some(3))
    );
    let accepted = app.post_ok(&webhook, &events, StatusCode::ACCEPTED).await;
    assert_eq!(accepted["accepted"], 2);
    assert_eq!(accepted["unknown"], 1, "antenna 9 maps to no reader");
    let location = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert!(location["x"].is_number(), "{location}");
    let status = app
        .get_ok(&format!("/api/v1/devices/{}", device["id"]))
        .await;
    assert_eq!(status["status"], "receiving");
    assert_eq!(status["reads_total"], 2);

    let llrp = json!({"name": "speedway", "kind": "llrp", "host": "127.0.0.1", "port": 1, "antennas": {"1": "r1"}, "enabled": false});
    let llrp = app.post_ok(&devices, &llrp, StatusCode::CREATED).await;
    let detail = assert_problem(
        app.post(&format!("/api/v1/devices/{}/impinj", llrp["id"]), &events)
            .await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("only impinj-iot devices"), "{detail}");
    assert_problem(
        app.post("/api/v1/devices/999/impinj", &events).await,
        StatusCode::NOT_FOUND,
    )
    .await;
    let off =
        json!({"name": "off", "kind": "impinj-iot", "antennas": {"1": "r1"}, "enabled": false});
    let off = app.post_ok(&devices, &off, StatusCode::CREATED).await;
    assert_eq!(off["status"], "disabled");
    assert_problem(
        app.post(off["webhook_path"].as_str().unwrap(), &events)
            .await,
        StatusCode::CONFLICT,
    )
    .await;
}
