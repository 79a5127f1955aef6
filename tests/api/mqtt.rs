//! The MQTT adapter against a real broker: Debian's mosquitto on a free port, started here.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use reqwest::StatusCode;
use rumqttc::{AsyncClient, Event, MqttOptions, Packet, QoS};
use serde_json::{Value, json};
use tagsight::app;
use tokio::sync::mpsc;

use crate::helpers::spawn_app_with;

/// A mosquitto of our own; killed when dropped.
struct Broker {
    child: Child,
}

impl Drop for Broker {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn mosquitto_binary() -> String {
    let on_path = std::env::var_os("PATH")
        .map(|paths| {
            std::env::split_paths(&paths)
                .map(|dir| dir.join("mosquitto"))
                .find(|p| p.is_file())
        })
        .unwrap_or_default();
    on_path
        .or_else(|| {
            ["/usr/sbin/mosquitto", "/usr/bin/mosquitto"]
                .iter()
                .map(std::path::PathBuf::from)
                .find(|p| p.is_file())
        })
        .expect("mosquitto is not installed: apt-get install mosquitto (.ci/run does)")
        .display()
        .to_string()
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

async fn start_broker(port: u16) -> Broker {
    let child = Command::new(mosquitto_binary())
        .args(["-p", &port.to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("mosquitto starts");
    listening(&[port]).await;
    Broker { child }
}

/// Waits until mosquitto listens on every port.
async fn listening(ports: &[u16]) {
    let deadline = Instant::now() + Duration::from_secs(10);
    for &port in ports {
        while tokio::net::TcpStream::connect(("127.0.0.1", port))
            .await
            .is_err()
        {
            assert!(
                Instant::now() < deadline,
                "mosquitto did not listen on {port}"
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
}

/// Subscribes to everything tagsight and discovery publish, resubscribing after reconnects;
/// messages arrive as (topic, payload).
fn subscriber(port: u16, name: &str) -> mpsc::UnboundedReceiver<(String, Vec<u8>)> {
    let (tx, rx) = mpsc::unbounded_channel();
    let mut options = MqttOptions::new(format!("test-{name}-{port}"), "127.0.0.1", port);
    options.set_keep_alive(Duration::from_secs(5));
    let (client, mut eventloop) = AsyncClient::new(options, 64);
    tokio::spawn(async move {
        loop {
            match eventloop.poll().await {
                Ok(Event::Incoming(Packet::ConnAck(_))) => {
                    for filter in ["homeassistant/#", "tagsight/#"] {
                        let _ = client.try_subscribe(filter, QoS::AtLeastOnce);
                    }
                }
                Ok(Event::Incoming(Packet::Publish(p))) => {
                    if tx.send((p.topic.clone(), p.payload.to_vec())).is_err() {
                        return;
                    }
                }
                Ok(_) => {}
                Err(_) => tokio::time::sleep(Duration::from_millis(100)).await,
            }
        }
    });
    rx
}

/// The first message on `topic` that `accept` takes, within `limit`.
async fn wait_for(
    messages: &mut mpsc::UnboundedReceiver<(String, Vec<u8>)>,
    topic: &str,
    limit: Duration,
    accept: impl Fn(&[u8]) -> bool,
) -> Vec<u8> {
    let deadline = tokio::time::Instant::now() + limit;
    loop {
        let received = tokio::time::timeout_at(deadline, messages.recv())
            .await
            .unwrap_or_else(|_| panic!("nothing acceptable on {topic} within {limit:?}"))
            .expect("the subscriber runs");
        if received.0 == topic && accept(&received.1) {
            return received.1;
        }
    }
}

#[tokio::test]
async fn locations_and_discovery_reach_a_real_broker_and_come_back_after_it_restarts() {
    let port = free_port();
    let broker = start_broker(port).await;
    let settings = app::Settings {
        mqtt: Some(format!("mqtt://127.0.0.1:{port}").parse().unwrap()),
        ..app::Settings::default()
    };
    let app = spawn_app_with(settings).await;
    let site = app.surveyed_site("home").await;
    let plan = json!({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "living room"}, "geometry": {"type": "Polygon",
            "coordinates": [[[1, 1], [3, 1], [3, 3], [1, 3], [1, 1]]]}},
        {"type": "Feature", "properties": {"name": "sofa"}, "geometry": {"type": "Point", "coordinates": [2.3, 2.0]}}]});
    assert_eq!(
        app.put(&format!("/api/v1/sites/{site}/floorplan"), &plan)
            .await
            .status(),
        StatusCode::OK
    );
    let object = app.create_object(site, "guitar", &["E1"]).await;
    let mut messages = subscriber(port, "main");

    let config_topic = format!("homeassistant/device_tracker/tagsight_{site}_{object}/config");
    let config = wait_for(&mut messages, &config_topic, Duration::from_secs(10), |p| {
        !p.is_empty()
    })
    .await;
    let config: Value = serde_json::from_slice(&config).unwrap();
    let state_topic = format!("tagsight/{site}/{object}/state");
    let zone_topic = format!("tagsight/{site}/{object}/zone");
    assert_eq!(config["json_attributes_topic"], state_topic.as_str());
    assert_eq!(config["state_topic"], zone_topic.as_str());
    assert_eq!(config["availability_topic"], "tagsight/status");
    assert_eq!(config["unique_id"], format!("tagsight_{site}_{object}"));
    assert_eq!(config["device"]["name"], "guitar");

    let readings = json!([
        {"epc": "E1", "reader": "r1", "rssi_dbm": -70.0},
        {"epc": "E1", "reader": "r2", "rssi_dbm": -70.0},
    ]);
    let posted = Instant::now();
    app.post_readings(site, readings).await;
    let state = wait_for(&mut messages, &state_topic, Duration::from_secs(2), |_| {
        true
    })
    .await;
    assert!(posted.elapsed() < Duration::from_secs(2));
    let state: Value = serde_json::from_slice(&state).unwrap();
    assert_eq!(state["zone"], "living room");
    assert_eq!(state["near"], "sofa");
    assert_eq!(state["source"], "rfid");
    for key in ["x", "y", "z", "error_m", "confidence"] {
        assert!(state[key].is_f64(), "{key} in {state}");
    }
    assert!(
        state["timestamp"].is_string() && state["state"].is_string(),
        "{state}"
    );
    let zone = wait_for(&mut messages, &zone_topic, Duration::from_secs(2), |_| true).await;
    assert_eq!(zone, b"living room");

    // The broker goes away and comes back empty (no persistence): every state is published again.
    drop(broker);
    let _broker = start_broker(port).await;
    let again = wait_for(&mut messages, &state_topic, Duration::from_secs(15), |_| {
        true
    })
    .await;
    assert_eq!(
        serde_json::from_slice::<Value>(&again).unwrap()["zone"],
        "living room"
    );
    let mut late = subscriber(port, "late");
    wait_for(&mut late, "tagsight/status", Duration::from_secs(5), |p| {
        p == b"online"
    })
    .await;

    // Deleting the object removes its tracker from Home Assistant: an empty retained config.
    assert_eq!(
        app.delete(&format!("/api/v1/objects/{object}"))
            .await
            .status(),
        StatusCode::NO_CONTENT
    );
    wait_for(
        &mut messages,
        &config_topic,
        Duration::from_secs(2),
        <[u8]>::is_empty,
    )
    .await;
    app.stop().await;
}

/// Publishes `payload` to `topic` from a client of its own, waiting until the broker has it.
async fn publish(port: u16, topic: &str, payload: Vec<u8>) {
    let options = MqttOptions::new(format!("test-reader-{port}"), "127.0.0.1", port);
    let (client, mut eventloop) = AsyncClient::new(options, 16);
    client
        .publish(topic, QoS::AtLeastOnce, false, payload)
        .await
        .unwrap();
    let acked = async {
        loop {
            match eventloop.poll().await {
                Ok(Event::Incoming(Packet::PubAck(_))) => return,
                Ok(_) => {}
                Err(error) => panic!("publishing to the broker: {error}"),
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(5), acked)
        .await
        .expect("the broker acknowledges");
    let _ = client.disconnect().await;
}

#[tokio::test]
async fn an_impinj_reader_in_mqtt_mode_locates_objects_through_the_broker() {
    let port = free_port();
    let _broker = start_broker(port).await;
    let settings = app::Settings {
        mqtt: Some(format!("mqtt://127.0.0.1:{port}").parse().unwrap()),
        ..app::Settings::default()
    };
    let app = spawn_app_with(settings).await;
    let site = app.surveyed_site("home").await;
    let object = app
        .create_object(site, "keys", &["E2801190A5021F80055817CA"])
        .await;
    let topic = "impinj/r700/events";
    let device = app
        .post_ok(
            &format!("/api/v1/sites/{site}/devices"),
            &json!({"name": "r700", "kind": "impinj-iot", "antennas": {"1": "r1", "2": "r2"}, "mqtt_topic": topic}),
            StatusCode::CREATED,
        )
        .await;
    let device = device["id"].as_i64().unwrap();
    // The reader's own spelling: lower-case hex, one event per line, its hostname unmatched.
    let events = |at: chrono::DateTime<chrono::Utc>| {
        [(1, -4000), (2, -7500)]
            .iter()
            .map(|(antenna, cdbm)| {
                json!({"timestamp": at.to_rfc3339(), "hostname": "not-the-device-name",
                       "tagInventoryEvent": {"epcHex": "e2801190a5021f80055817ca",
                                             "antennaPort": antenna, "peakRssiCdbm": cdbm}})
                .to_string()
            })
            .collect::<Vec<_>>()
            .join("\n")
            .into_bytes()
    };
    // The adapter subscribes once it hears of the device; publish until the object is located.
    let deadline = Instant::now() + Duration::from_secs(10);
    let location = loop {
        publish(port, topic, events(chrono::Utc::now())).await;
        let response = app.get(&format!("/api/v1/objects/{object}/location")).await;
        if response.status() == StatusCode::OK {
            break response.json::<Value>().await.unwrap();
        }
        assert!(
            Instant::now() < deadline,
            "the MQTT events never located the object"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    assert_eq!(location["source"], "rfid");
    assert!(
        location["x"].as_f64().unwrap() < 1.0,
        "nearest r1: {location}"
    );
    let status = app.get_ok(&format!("/api/v1/devices/{device}")).await;
    assert_eq!(status["status"], "receiving", "{status}");
    assert!(status["reads_total"].as_u64().unwrap() >= 2, "{status}");

    // A message dated an hour ahead is refused whole, as the webhook refuses it: the object
    // is not pinned to a future fix.
    let before = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    publish(
        port,
        topic,
        events(chrono::Utc::now() + chrono::Duration::hours(1)),
    )
    .await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let after = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert_eq!(before["timestamp"], after["timestamp"]);

    // A deleted device's topic is read no more.
    assert_eq!(
        app.delete(&format!("/api/v1/devices/{device}"))
            .await
            .status(),
        StatusCode::NO_CONTENT
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    publish(port, topic, events(chrono::Utc::now())).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let last = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert_eq!(last["timestamp"], after["timestamp"]);
    app.stop().await;
}

/// A CA of the test's own and a broker certificate it signed for `localhost`, made with the
/// openssl command line as a home user would; returns the CA, certificate and key paths.
fn private_ca(
    dir: &std::path::Path,
) -> (std::path::PathBuf, std::path::PathBuf, std::path::PathBuf) {
    let path = |name: &str| dir.join(name);
    let openssl = |args: &[&str]| {
        let status = Command::new("openssl")
            .args(args)
            .current_dir(dir)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .expect("openssl runs (Debian's openssl package)");
        assert!(status.success(), "openssl {args:?}");
    };
    openssl(&[
        "req",
        "-x509",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-days",
        "2",
        "-subj",
        "/CN=test home CA",
        "-keyout",
        "ca.key",
        "-out",
        "ca.pem",
    ]);
    openssl(&[
        "req",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-subj",
        "/CN=localhost",
        "-keyout",
        "broker.key",
        "-out",
        "broker.csr",
    ]);
    std::fs::write(
        path("san.ext"),
        "subjectAltName=DNS:localhost,IP:127.0.0.1\n",
    )
    .unwrap();
    openssl(&[
        "x509",
        "-req",
        "-in",
        "broker.csr",
        "-CA",
        "ca.pem",
        "-CAkey",
        "ca.key",
        "-CAcreateserial",
        "-days",
        "2",
        "-extfile",
        "san.ext",
        "-out",
        "broker.pem",
    ]);
    // Started as root, mosquitto drops to its own user, which must read the throwaway key.
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o755)).unwrap();
    for file in ["ca.pem", "broker.pem", "broker.key"] {
        std::fs::set_permissions(path(file), std::fs::Permissions::from_mode(0o644)).unwrap();
    }
    (path("ca.pem"), path("broker.pem"), path("broker.key"))
}

#[tokio::test]
async fn mqtts_reaches_a_broker_whose_certificate_a_private_ca_signed() {
    let dir = tempfile::tempdir().unwrap();
    let (ca, cert, key) = private_ca(dir.path());
    let (tls_port, plain_port) = (free_port(), free_port());
    let conf = dir.path().join("mosquitto.conf");
    std::fs::write(
        &conf,
        format!(
            "per_listener_settings false\nallow_anonymous true\n\
             listener {tls_port} 127.0.0.1\ncafile {}\ncertfile {}\nkeyfile {}\n\
             listener {plain_port} 127.0.0.1\n",
            ca.display(),
            cert.display(),
            key.display()
        ),
    )
    .unwrap();
    let child = Command::new(mosquitto_binary())
        .args(["-c", conf.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("mosquitto starts");
    let _broker = Broker { child };
    listening(&[tls_port, plain_port]).await;

    let url = format!("mqtts://localhost:{tls_port}?ca_file={}", ca.display());
    let settings = app::Settings {
        mqtt: Some(url.parse().unwrap()),
        ..app::Settings::default()
    };
    let app = spawn_app_with(settings).await;
    let site = app.surveyed_site("home").await;
    let object = app.create_object(site, "guitar", &["E1"]).await;
    // What tagsight sent over TLS, read on the broker's plain listener.
    let mut messages = subscriber(plain_port, "tls");
    let config_topic = format!("homeassistant/device_tracker/tagsight_{site}_{object}/config");
    wait_for(&mut messages, &config_topic, Duration::from_secs(10), |p| {
        !p.is_empty()
    })
    .await;
    app.stop().await;
}
