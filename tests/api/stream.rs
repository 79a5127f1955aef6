use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use reqwest::StatusCode;
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

use tagsight::events::EventKey;

use crate::helpers::{TestApp, spawn_app, spawn_app_with};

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

/// The count a /metrics line gives.
async fn metric(app: &TestApp, name: &str) -> u64 {
    let text = app.get("/metrics").await.text().await.unwrap();
    text.lines()
        .find_map(|line| line.strip_prefix(&format!("{name} ")))
        .unwrap_or_else(|| panic!("{name} in /metrics"))
        .parse()
        .unwrap()
}

/// Clients on the test's own single thread, so a loop without an await holds them still.
async fn spawn_app_on_one_thread() -> TestApp {
    spawn_app_with(tagsight::app::Settings {
        stream_threads: 0,
        ..tagsight::app::Settings::default()
    })
    .await
}

#[tokio::test]
async fn a_slow_client_gets_the_latest_state_not_a_backlog() {
    let app = spawn_app_on_one_thread().await;
    let site = app.surveyed_site("lab").await;
    let guitar = app.create_object(site, "guitar", &["E1"]).await;
    let mut slow = connect(&app, site).await;
    // let the subscription land before the first event
    tokio::time::sleep(Duration::from_millis(100)).await;
    let bus = app.state().tracker.events().clone();
    // The test's runtime has one thread, which this loop holds: neither the client's task nor
    // the flusher runs until it ends, so the client is as far behind as a client can be.
    for seq in 0..1000 {
        bus.publish(
            site,
            EventKey::Object(guitar),
            vec![guitar],
            &json!({"type": "location", "object_id": guitar, "seq": seq}),
        );
    }
    let first = next_json(&mut slow).await;
    assert_eq!(first["seq"], 999, "the latest state, not the oldest");
    assert_eq!(
        metric(&app, "tagsight_stream_skipped_events_total").await,
        999
    );
    assert_eq!(metric(&app, "tagsight_stream_sent_events_total").await, 1);
    // Still connected: the next real location arrives, and nothing of the backlog before it.
    app.post_readings(site, readings("E1", -60.0, -60.0)).await;
    let next = next_json(&mut slow).await;
    assert_eq!(next["object_id"], guitar);
    assert_eq!(next["name"], "guitar");
    assert!(next.get("seq").is_none(), "{next}");
}

#[tokio::test]
async fn each_camera_and_object_keeps_its_own_latest_state() {
    let app = spawn_app_on_one_thread().await;
    let site = app.create_site("lab").await;
    let mut client = connect(&app, site).await;
    tokio::time::sleep(Duration::from_millis(100)).await;
    let bus = app.state().tracker.events().clone();
    // As above, nothing else runs during this loop.
    for seq in 0..10 {
        bus.publish(
            site,
            EventKey::Camera(1),
            vec![],
            &json!({"type": "frame", "camera_id": 1, "seq": seq}),
        );
        bus.publish(
            site,
            EventKey::Camera(2),
            vec![],
            &json!({"type": "frame", "camera_id": 2, "seq": seq}),
        );
        bus.publish(
            site,
            EventKey::Object(1),
            vec![1],
            &json!({"type": "location", "object_id": 1, "seq": seq}),
        );
    }
    let mut got = Vec::new();
    for _ in 0..3 {
        let event = next_json(&mut client).await;
        got.push((
            event["type"].as_str().unwrap().to_owned(),
            event["seq"].as_u64().unwrap(),
        ));
    }
    assert_eq!(
        got,
        [
            ("frame".to_owned(), 9),
            ("frame".to_owned(), 9),
            ("location".to_owned(), 9)
        ]
    );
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
