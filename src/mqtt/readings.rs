//! Readings over MQTT: an Impinj IoT reader in MQTT mode publishes its tag events to the topic
//! set on its device (`mqtt_topic`). The adapter subscribes to every enabled device's topic and
//! feeds what arrives exactly as the device's webhook would. In a cluster the instances share
//! one subscription (`$share/tagsight/<topic>`), so the broker hands each message to one of
//! them, which routes it to the site's owner.

use std::collections::HashMap;

use rumqttc::{AsyncClient, QoS};

use crate::ingest::impinj;
use crate::service::impinj::{Sink, ingest};
use crate::store::{Device, Store, StoreResult};
use crate::tracking::Tracker;

/// The shared-subscription group of a cluster's instances.
const SHARED_GROUP: &str = "tagsight";

/// The devices the adapter reads, by the topic each publishes to.
#[derive(Debug, Default)]
pub(super) struct ReaderTopics {
    by_topic: HashMap<String, Device>,
    /// Whether the topics are subscribed as one share of a cluster's group.
    shared: bool,
}

impl ReaderTopics {
    pub(super) fn new(shared: bool) -> Self {
        Self {
            by_topic: HashMap::new(),
            shared,
        }
    }

    /// The filter subscribed for a device's topic.
    fn filter(&self, topic: &str) -> String {
        if self.shared {
            format!("$share/{SHARED_GROUP}/{topic}")
        } else {
            topic.to_owned()
        }
    }

    /// Re-reads the devices and (un)subscribes to match: after a reconnect (`all`, since a
    /// clean session forgets subscriptions) or when a device was added or removed.
    pub(super) async fn refresh(&mut self, store: &Store, client: &AsyncClient, all: bool) {
        let wanted = match topics_of_devices(store).await {
            Ok(wanted) => wanted,
            Err(error) => {
                tracing::warn!(%error, "cannot list devices to subscribe to their MQTT topics");
                return;
            }
        };
        for topic in self.by_topic.keys() {
            if !wanted.contains_key(topic) {
                if let Err(error) = client.try_unsubscribe(self.filter(topic)) {
                    tracing::warn!(%error, topic, "MQTT unsubscribe not queued");
                }
            }
        }
        for topic in wanted.keys() {
            if all || !self.by_topic.contains_key(topic) {
                if let Err(error) = client.try_subscribe(self.filter(topic), QoS::AtLeastOnce) {
                    tracing::warn!(%error, topic, "MQTT subscribe not queued");
                }
            }
        }
        self.by_topic = wanted;
    }

    pub(super) fn device(&self, topic: &str) -> Option<&Device> {
        self.by_topic.get(topic)
    }
}

/// Enabled `impinj-iot` devices that name a topic.
async fn topics_of_devices(store: &Store) -> StoreResult<HashMap<String, Device>> {
    Ok(store
        .list_devices(None)
        .await?
        .into_iter()
        .filter(|d| d.kind == "impinj-iot" && d.enabled)
        .filter_map(|d| Some((d.mqtt_topic.clone()?, d)))
        .collect())
}

/// Where a device's events go: the Impinj use case's sink (source `mqtt`), and the tracker
/// that knows the device's site.
pub(super) struct Feed<'a> {
    pub(super) tracker: &'a Tracker,
    pub(super) sink: Sink<'a>,
}

impl Feed<'_> {
    /// Feeds one message of `device`'s events. A message that is not Impinj JSON, or holds an
    /// invalid event, is logged and dropped whole, as the webhook would refuse it.
    pub(super) async fn message(&self, device: &Device, payload: &[u8]) {
        let parsed = match impinj::parse_body(payload) {
            Ok(parsed) => parsed,
            Err(error) => {
                tracing::warn!(device = device.id, %error, "MQTT message is not Impinj IoT events; dropped");
                return;
            }
        };
        let runtime = match self.tracker.runtime(device.site_id).await {
            Ok(Some(runtime)) => runtime,
            Ok(None) => return,
            Err(error) => {
                tracing::warn!(device = device.id, %error, "site not loaded; MQTT events dropped");
                return;
            }
        };
        if let Err(error) = ingest(&self.sink, &runtime, &parsed, |_| Some(device)).await {
            tracing::warn!(device = device.id, %error, "MQTT events refused");
        }
    }
}
