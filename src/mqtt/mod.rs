//! The MQTT adapter: every object's location on `tagsight/<site>/<object>/state`, and Home
//! Assistant discovery so each object appears as a `device_tracker` there.
//!
//! Shell code: it listens to the location event bus (`events`) like a WebSocket client does,
//! and reads the tracker's current answers to re-publish them whenever the broker comes back.
//! Sites and objects are named by id in topics, since names may hold `/`, `+` or `#`.
//!
//! It also subscribes to the topics of Impinj IoT readers in MQTT mode (`readings`).

mod readings;
mod target;

use std::collections::HashSet;
use std::sync::Arc;
use std::time::Duration;

use rumqttc::{
    AsyncClient, Event, LastWill, MqttOptions, Packet, QoS, TlsConfiguration, Transport,
};
use serde::Deserialize;
use serde_json::{Value, json};
use tokio::sync::{broadcast, mpsc, watch};

pub use target::MqttTarget;

use crate::metrics::{Metrics, ReadingSource};
use crate::service::impinj::Sink;
use crate::service::readings::Route;
use crate::tracking::devices::DeviceRegistry;
use crate::tracking::{Tracker, millis_to_datetime};
use readings::{Feed, ReaderTopics};

/// Where tagsight says whether it is online; the broker says `offline` for it (last will).
pub const AVAILABILITY_TOPIC: &str = "tagsight/status";
pub const ONLINE: &str = "online";
pub const OFFLINE: &str = "offline";
/// Home Assistant's state for a tracker in no zone.
pub const NOT_HOME: &str = "not_home";

/// Reconnect backoff: quick after a blip, at most half a minute while the broker is down.
const MIN_BACKOFF: Duration = Duration::from_millis(500);
const MAX_BACKOFF: Duration = Duration::from_secs(30);
/// Requests queued for the broker: every object's three messages on a reconnect fit.
const REQUEST_CAPACITY: usize = 4_096;
const KEEP_ALIVE: Duration = Duration::from_secs(30);
/// Largest message read from the broker: a reader's batch of events, as the webhook's limit.
const MAX_INCOMING_PACKET: usize = 4 * 1024 * 1024;
/// Largest message sent: a discovery config or a state is well under a kilobyte.
const MAX_OUTGOING_PACKET: usize = 64 * 1024;

/// The JSON attributes of `tagsight/<site>/<object>/state`.
pub fn state_topic(site_id: i64, object_id: i64) -> String {
    format!("tagsight/{site_id}/{object_id}/state")
}

/// Home Assistant's state for the tracker: the zone's name or `not_home`.
pub fn zone_topic(site_id: i64, object_id: i64) -> String {
    format!("tagsight/{site_id}/{object_id}/zone")
}

pub fn unique_id(site_id: i64, object_id: i64) -> String {
    format!("tagsight_{site_id}_{object_id}")
}

pub fn discovery_topic(site_id: i64, object_id: i64) -> String {
    format!(
        "homeassistant/device_tracker/{}/config",
        unique_id(site_id, object_id)
    )
}

/// Home Assistant's discovery document for one object's tracker.
pub fn discovery_config(site_id: i64, object_id: i64, name: &str) -> Value {
    let id = unique_id(site_id, object_id);
    json!({
        "name": null,
        "unique_id": id,
        "state_topic": zone_topic(site_id, object_id),
        "json_attributes_topic": state_topic(site_id, object_id),
        "availability_topic": AVAILABILITY_TOPIC,
        "payload_available": ONLINE,
        "payload_not_available": OFFLINE,
        "payload_not_home": NOT_HOME,
        "source_type": "router",
        "device": {
            "identifiers": [id],
            "name": name,
            "manufacturer": "tagsight",
            "model": "RFID-tagged object",
        },
    })
}

/// A location as the state topic carries it.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
pub struct ObjectState {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub error_m: f64,
    pub source: Value,
    pub state: Value,
    pub zone: Option<String>,
    pub near: Option<String>,
    pub confidence: f64,
    pub timestamp: Value,
}

/// A `location` event off the bus: whose, and the state.
#[derive(Debug, Deserialize)]
struct LocationMessage {
    #[serde(rename = "type")]
    kind: String,
    object_id: i64,
    name: String,
    #[serde(flatten)]
    state: ObjectState,
}

/// What the API tells the adapter beyond locations: objects that appeared or went.
#[derive(Debug)]
enum Command {
    Announce {
        site_id: i64,
        object_id: i64,
        name: String,
    },
    Forget {
        site_id: i64,
        object_id: i64,
    },
    /// A device was added or removed: its MQTT topic may need (un)subscribing.
    DevicesChanged,
}

/// The API's way to reach the adapter; cheap to clone.
#[derive(Debug, Clone)]
pub struct MqttHandle {
    commands: mpsc::UnboundedSender<Command>,
}

impl MqttHandle {
    /// A new object gets its discovery config before its first location.
    pub fn object_created(&self, site_id: i64, object_id: i64, name: &str) {
        let _ = self.commands.send(Command::Announce {
            site_id,
            object_id,
            name: name.to_owned(),
        });
    }

    /// A deleted object's config is removed with an empty retained message, so Home Assistant
    /// drops the entity; its retained states go too.
    pub fn object_deleted(&self, site_id: i64, object_id: i64) {
        let _ = self.commands.send(Command::Forget { site_id, object_id });
    }

    /// Re-reads the devices, so a new reader's topic is subscribed and a deleted one's is not.
    pub fn devices_changed(&self) {
        let _ = self.commands.send(Command::DevicesChanged);
    }
}

fn options(target: &MqttTarget) -> MqttOptions {
    let client_id = format!("tagsight-{}", std::process::id());
    let mut options = MqttOptions::new(client_id, target.host.clone(), target.port);
    options.set_keep_alive(KEEP_ALIVE);
    options.set_request_channel_capacity(REQUEST_CAPACITY);
    options.set_max_packet_size(MAX_INCOMING_PACKET, MAX_OUTGOING_PACKET);
    options.set_last_will(LastWill::new(
        AVAILABILITY_TOPIC,
        OFFLINE,
        QoS::AtLeastOnce,
        true,
    ));
    if let Some(user) = &target.username {
        options.set_credentials(user.clone(), target.password.clone().unwrap_or_default());
    }
    if target.tls {
        options.set_transport(Transport::tls_with_config(TlsConfiguration::Rustls(
            Arc::new(tls_config(target.ca_file.as_deref())),
        )));
    }
    options
}

/// TLS with the system's roots and ring's primitives: aws-lc (rustls' default, with post-quantum
/// key exchange) needs a C toolchain and minutes to build, for a broker that is usually on the LAN.
#[allow(deprecated)]
fn tls_config(ca_file: Option<&std::path::Path>) -> rustls::ClientConfig {
    let mut roots = rustls::RootCertStore::empty();
    // Checked when the URL was parsed; read again at each connection, so a renewed CA is used.
    match ca_file.map(target::load_ca_file) {
        Some(Ok(certs)) => {
            let (added, ignored) = roots.add_parsable_certificates(certs);
            if ignored > 0 || added == 0 {
                tracing::warn!(
                    added,
                    ignored,
                    "some of the MQTT ca_file's certificates were not usable"
                );
            }
        }
        Some(Err(error)) => tracing::error!(%error, "the MQTT ca_file could not be read"),
        None => {}
    }
    let found = rustls_native_certs::load_native_certs();
    for error in &found.errors {
        tracing::warn!(%error, "a system CA certificate could not be loaded");
    }
    let (added, _) = roots.add_parsable_certificates(found.certs);
    if added == 0 {
        tracing::warn!("no system CA certificates: mqtts connections will fail to verify");
    }
    rustls::ClientConfig::builder_with_provider(Arc::new(rustls::crypto::ring::default_provider()))
        .with_safe_default_protocol_versions()
        .expect("ring supports TLS 1.2 and 1.3")
        .with_root_certificates(roots)
        .with_no_client_auth()
}

/// Starts the adapter on the current runtime; it runs until `shutdown` turns true.
pub fn start(target: MqttTarget, shared: Shared, shutdown: watch::Receiver<bool>) -> MqttHandle {
    let (commands, received) = mpsc::unbounded_channel();
    let events = shared.tracker.events().tap();
    tokio::spawn(run(target, shared, events, received, shutdown));
    MqttHandle { commands }
}

/// What the adapter reads and feeds: the tracker, where readings go, and the device counts and
/// metrics that readings arriving over MQTT update.
pub struct Shared {
    pub tracker: Arc<Tracker>,
    pub route: Route,
    pub devices: Arc<DeviceRegistry>,
    pub metrics: Arc<Metrics>,
    /// In a cluster: subscribe to the readers' topics as one of the instances' shared group.
    pub clustered: bool,
}

struct Publisher {
    client: AsyncClient,
    /// Objects whose discovery config went out since the last connect.
    announced: HashSet<i64>,
}

impl Publisher {
    /// Queues a message without waiting: the event loop that sends it runs on this task.
    fn send(&self, topic: String, retain: bool, payload: Vec<u8>) {
        if let Err(error) = self
            .client
            .try_publish(topic, QoS::AtLeastOnce, retain, payload)
        {
            tracing::warn!(%error, "MQTT queue full: a message was dropped");
        }
    }

    fn announce(&mut self, site_id: i64, object_id: i64, name: &str) {
        let config = discovery_config(site_id, object_id, name);
        self.send(
            discovery_topic(site_id, object_id),
            true,
            config.to_string().into_bytes(),
        );
        self.announced.insert(object_id);
    }

    fn state(&self, site_id: i64, object_id: i64, state: &ObjectState) {
        let json = serde_json::to_vec(state).expect("plain data serialises");
        self.send(state_topic(site_id, object_id), true, json);
        let zone = state.zone.as_deref().unwrap_or(NOT_HOME);
        self.send(
            zone_topic(site_id, object_id),
            true,
            zone.as_bytes().to_vec(),
        );
    }

    fn forget(&mut self, site_id: i64, object_id: i64) {
        for topic in [
            discovery_topic(site_id, object_id),
            state_topic(site_id, object_id),
            zone_topic(site_id, object_id),
        ] {
            self.send(topic, true, Vec::new());
        }
        self.announced.remove(&object_id);
    }

    /// Everything there is to say: online, every object's config and current state.
    async fn republish(&mut self, tracker: &Tracker) {
        self.announced.clear();
        self.send(AVAILABILITY_TOPIC.to_owned(), true, ONLINE.into());
        let sites = match tracker.store().list_sites().await {
            Ok(sites) => sites,
            Err(error) => {
                tracing::warn!(%error, "cannot list sites to publish to MQTT");
                return;
            }
        };
        for site in sites {
            let runtime = tracker.runtime(site.id).await.ok().flatten();
            let objects = match tracker.store().list_objects(site.id, None).await {
                Ok(objects) => objects,
                Err(error) => {
                    tracing::warn!(%error, site = site.id, "cannot list objects for MQTT");
                    continue;
                }
            };
            for object in objects {
                self.announce(site.id, object.id, &object.name);
                let Some((answer, _)) = tracker.location(object.id) else {
                    continue;
                };
                let fix = answer.fix();
                let (zone, near) = runtime
                    .as_deref()
                    .map_or((None, None), |r| r.place(fix.x, fix.y));
                let state = ObjectState {
                    x: fix.x,
                    y: fix.y,
                    z: fix.z,
                    error_m: fix.error_m,
                    source: json!(fix.source),
                    state: json!(answer.location.state),
                    zone: zone.map(str::to_owned),
                    near: near.map(|(n, _)| n.to_owned()),
                    confidence: answer.location.confidence,
                    timestamp: json!(millis_to_datetime(fix.timestamp_ms)),
                };
                self.state(site.id, object.id, &state);
            }
        }
    }

    fn location(&mut self, site_id: i64, json: &str) {
        let Ok(message) = serde_json::from_str::<LocationMessage>(json) else {
            return;
        };
        if message.kind != "location" {
            return;
        }
        if !self.announced.contains(&message.object_id) {
            self.announce(site_id, message.object_id, &message.name);
        }
        self.state(site_id, message.object_id, &message.state);
    }
}

async fn run(
    target: MqttTarget,
    shared: Shared,
    mut events: broadcast::Receiver<Arc<crate::events::TapEvent>>,
    mut commands: mpsc::UnboundedReceiver<Command>,
    mut shutdown: watch::Receiver<bool>,
) {
    let (client, mut eventloop) = AsyncClient::new(options(&target), REQUEST_CAPACITY);
    let mut publisher = Publisher {
        client,
        announced: HashSet::new(),
    };
    let tracker = &shared.tracker;
    let feed = Feed {
        tracker,
        sink: Sink {
            route: &shared.route,
            devices: &shared.devices,
            metrics: &shared.metrics,
            source: ReadingSource::Mqtt,
        },
    };
    let mut readers = ReaderTopics::new(shared.clustered);
    let mut backoff = MIN_BACKOFF;
    let mut connected = false;
    loop {
        tokio::select! {
            polled = eventloop.poll() => match polled {
                Ok(Event::Incoming(Packet::ConnAck(_))) => {
                    tracing::info!(broker = %target, "MQTT connected");
                    connected = true;
                    backoff = MIN_BACKOFF;
                    publisher.republish(tracker).await;
                    readers.refresh(tracker.store(), &publisher.client, true).await;
                }
                Ok(Event::Incoming(Packet::Publish(message))) => {
                    if let Some(device) = readers.device(&message.topic) {
                        feed.message(device, &message.payload).await;
                    }
                }
                Ok(_) => {}
                Err(error) => {
                    if connected {
                        tracing::warn!(broker = %target, %error, "MQTT connection lost; reconnecting");
                    } else {
                        tracing::warn!(broker = %target, %error, retry_s = backoff.as_secs_f64(), "cannot reach the MQTT broker");
                    }
                    connected = false;
                    tokio::select! {
                        () = tokio::time::sleep(backoff) => {}
                        _ = shutdown.changed() => break,
                    }
                    backoff = (backoff * 2).min(MAX_BACKOFF);
                }
            },
            event = events.recv() => match event {
                Ok(event) => publisher.location(event.site_id, &event.json),
                Err(broadcast::error::RecvError::Lagged(_)) => {
                    if connected {
                        publisher.republish(tracker).await;
                    }
                }
                Err(broadcast::error::RecvError::Closed) => break,
            },
            Some(command) = commands.recv() => match command {
                Command::Announce { site_id, object_id, name } => {
                    publisher.announce(site_id, object_id, &name);
                }
                Command::Forget { site_id, object_id } => publisher.forget(site_id, object_id),
                Command::DevicesChanged => {
                    if connected {
                        readers.refresh(tracker.store(), &publisher.client, false).await;
                    }
                }
            },
            _ = shutdown.changed() => break,
        }
    }
    if connected {
        publisher.send(AVAILABILITY_TOPIC.to_owned(), true, OFFLINE.into());
        let _ = publisher.client.try_disconnect();
        // Let the event loop send what is queued, the goodbye last.
        let flush = async {
            while let Ok(event) = eventloop.poll().await {
                if matches!(event, Event::Outgoing(rumqttc::Outgoing::Disconnect)) {
                    break;
                }
            }
        };
        let _ = tokio::time::timeout(Duration::from_secs(2), flush).await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discovery_names_the_topics_and_the_device() {
        let config = discovery_config(1, 7, "guitar");
        assert_eq!(
            discovery_topic(1, 7),
            "homeassistant/device_tracker/tagsight_1_7/config"
        );
        assert_eq!(config["unique_id"], "tagsight_1_7");
        assert_eq!(config["state_topic"], "tagsight/1/7/zone");
        assert_eq!(config["json_attributes_topic"], "tagsight/1/7/state");
        assert_eq!(config["availability_topic"], AVAILABILITY_TOPIC);
        assert_eq!(config["device"]["name"], "guitar");
        assert_eq!(config["device"]["identifiers"], json!(["tagsight_1_7"]));
    }

    #[test]
    fn a_location_event_becomes_its_state() {
        let event = r#"{"type":"location","object_id":7,"name":"guitar","x":1.5,"y":2.0,"z":0.25,"error_m":0.1,"source":"depth","state":"stationary","since":"1970-01-01T00:00:00Z","confidence":0.5,"timestamp":"1970-01-01T00:00:00Z","zone":"living room","near":null,"frame_id":3}"#;
        let message: LocationMessage = serde_json::from_str(event).unwrap();
        assert_eq!((message.object_id, message.name.as_str()), (7, "guitar"));
        assert_eq!(
            serde_json::to_value(&message.state).unwrap(),
            json!({"x": 1.5, "y": 2.0, "z": 0.25, "error_m": 0.1, "source": "depth",
                   "state": "stationary", "zone": "living room", "near": null,
                   "confidence": 0.5, "timestamp": "1970-01-01T00:00:00Z"})
        );
    }
}
