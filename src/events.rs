//! The event bus behind the WebSocket stream: one broadcast channel, events serialised once.

use std::sync::Arc;

use serde::Serialize;
use tokio::sync::broadcast;

/// Events buffered per subscriber before it is told it lagged. At 100 events/s this is 10 s.
pub const EVENT_BUFFER: usize = 1024;

/// One event as it goes on the wire, pre-serialised so fan-out to many clients costs a clone.
#[derive(Debug)]
pub struct SiteEvent {
    pub site_id: i64,
    /// The objects it concerns, for subscription filters; empty means every subscriber.
    pub object_ids: Vec<i64>,
    pub json: Arc<str>,
}

#[derive(Clone, Debug)]
pub struct EventBus {
    sender: broadcast::Sender<Arc<SiteEvent>>,
}

impl Default for EventBus {
    fn default() -> Self {
        Self::new(EVENT_BUFFER)
    }
}

impl EventBus {
    pub fn new(capacity: usize) -> Self {
        let (sender, _) = broadcast::channel(capacity);
        Self { sender }
    }

    /// Serialises `event` and hands it to every current subscriber; no subscriber is not an error.
    pub fn publish(&self, site_id: i64, object_ids: Vec<i64>, event: &impl Serialize) {
        let json: Arc<str> = serde_json::to_string(event)
            .expect("events are plain data and always serialise")
            .into();
        let _ = self.sender.send(Arc::new(SiteEvent {
            site_id,
            object_ids,
            json,
        }));
    }

    pub fn subscribe(&self) -> broadcast::Receiver<Arc<SiteEvent>> {
        self.sender.subscribe()
    }
}
