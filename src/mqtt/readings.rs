//! Readings over MQTT: an Impinj IoT reader in MQTT mode publishes its tag events to the topic
//! set on its device (`mqtt_topic`). The adapter subscribes to every enabled device's topic and
//! feeds what arrives exactly as the device's webhook would.

use std::collections::HashMap;

use rumqttc::{AsyncClient, QoS};

use crate::ingest::impinj;
use crate::metrics::{Metrics, ReadingSource};
use crate::service::impinj::{Sink, ingest};
use crate::store::{Device, Store, StoreResult};
use crate::tracking::Tracker;
use crate::tracking::devices::DeviceRegistry;

/// The devices the adapter reads, by the topic each publishes to.
#[derive(Debug, Default)]
pub(super) struct ReaderTopics {
    by_topic: HashMap<String, Device>,
}

impl ReaderTopics {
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
                if let Err(error) = client.try_unsubscribe(topic.clone()) {
                    tracing::warn!(%error, topic, "MQTT unsubscribe not queued");
                }
            }
        }
        for topic in wanted.keys() {
            if all || !self.by_topic.contains_key(topic) {
                if let Err(error) = client.try_subscribe(topic.clone(), QoS::AtLeastOnce) {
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

/// Where a device's events go: the tracker, with the device's counts and the metrics.
pub(super) struct Feed<'a> {
    pub(super) tracker: &'a Tracker,
    pub(super) devices: &'a DeviceRegistry,
    pub(super) metrics: &'a Metrics,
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
        let sink = Sink {
            tracker: self.tracker,
            devices: self.devices,
            metrics: self.metrics,
            source: ReadingSource::Mqtt,
        };
        if let Err(error) = ingest(&sink, &runtime, &parsed, |_| Some(device)).await {
            tracing::warn!(device = device.id, %error, "MQTT events refused");
        }
    }
}
