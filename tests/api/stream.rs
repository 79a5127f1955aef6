use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use reqwest::StatusCode;
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

use crate::helpers::{TestApp, spawn_app};

type Socket =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

async fn connect(app: &TestApp, site: i64) -> Socket {
    let (socket, _) =
        tokio_tungstenite::connect_async(app.ws_url(&format!("/api/v1/sites/{site}/stream")))
            .await
            .expect("the stream accepts");
    socket
}

async fn next_json(socket: &mut Socket) -> Value {
    loop {
        let message = tokio::time::timeout(Duration::from_secs(5), socket.next())
            .await
            .expect("an event within 5 s")
            .expect("the stream stays open")
            .expect("a valid frame");
        if let Message::Text(text) = message {
            return serde_json::from_str(&text).unwrap();
        }
    }
}

fn readings(epc: &str, r1: f64, r2: f64) -> Value {
    json!([{"epc": epc, "reader": "r1", "rssi_dbm": r1}, {"epc": epc, "reader": "r2", "rssi_dbm": r2}])
}

#[tokio::test]
async fn location_events_reach_subscribers() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let guitar = app.create_object(site, "guitar", &["E1"]).await;
    let chair = app.create_object(site, "chair", &["E2"]).await;
    let mut everything = connect(&app, site).await;
    let mut only_chair = connect(&app, site).await;
    only_chair
        .send(Message::Text(
            json!({"subscribe": [chair]}).to_string().into(),
        ))
        .await
        .unwrap();
    // let the subscription land before the first event
    tokio::time::sleep(Duration::from_millis(100)).await;

    app.post_readings(site, readings("E1", -60.0, -60.0)).await;
    app.post_readings(site, readings("E2", -40.0, -80.0)).await;

    let first = next_json(&mut everything).await;
    assert_eq!(first["type"], "location");
    assert_eq!(first["object_id"], guitar);
    assert_eq!(first["name"], "guitar");
    assert_eq!(
        (first["x"].as_f64().unwrap(), first["y"].as_f64().unwrap()),
        (2.0, 0.0)
    );
    assert_eq!(first["source"], "rfid");
    assert_eq!(next_json(&mut everything).await["object_id"], chair);
    assert_eq!(next_json(&mut only_chair).await["object_id"], chair);
}

#[tokio::test]
async fn stream_of_unknown_site_is_404() {
    let app = spawn_app().await;
    let response = app.get("/api/v1/sites/5/stream").await;
    assert_eq!(response.status(), StatusCode::NOT_FOUND);
}

#[tokio::test]
async fn slow_clients_get_lagged_and_stay_connected() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    app.create_object(site, "guitar", &["E1"]).await;
    let mut slow = connect(&app, site).await;
    // more events than the ring holds while the client reads nothing
    let bus = app.state().tracker.events().clone();
    for i in 0..(tagsight::events::EVENT_BUFFER + 50) {
        bus.publish(site, vec![], &json!({"type": "location", "seq": i}));
    }
    let mut saw_lagged = false;
    for _ in 0..tagsight::events::EVENT_BUFFER + 60 {
        let event = next_json(&mut slow).await;
        if event["type"] == "lagged" {
            assert!(event["skipped"].as_u64().unwrap() >= 1);
            saw_lagged = true;
            break;
        }
    }
    assert!(saw_lagged, "a lagged event");
    // still connected: a new event arrives
    app.post_readings(site, readings("E1", -60.0, -60.0)).await;
    loop {
        let event = next_json(&mut slow).await;
        if event.get("object_id").is_some() {
            break;
        }
    }
}

#[tokio::test]
async fn shutdown_closes_open_streams() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    let mut socket = connect(&app, site).await;
    tokio::time::sleep(Duration::from_millis(50)).await;
    tokio::time::timeout(Duration::from_secs(5), app.stop())
        .await
        .expect("shutdown does not hang on open sockets");
    let message = tokio::time::timeout(Duration::from_secs(5), socket.next())
        .await
        .expect("the socket ends");
    match message {
        Some(Ok(Message::Close(frame))) => assert_eq!(frame.map(|f| u16::from(f.code)), Some(1001)),
        other => panic!("expected a Close frame, got {other:?}"),
    }
}
