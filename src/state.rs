//! The state every request handler and service shares: the store, the live tracker, the worker
//! pool and the device sessions. It knows nothing of HTTP, so the API can use it without
//! depending on the application's wiring (`app`), which builds it.

use std::sync::Arc;

use tokio::sync::watch;

use crate::metrics::Metrics;
use crate::store::{Device, Store};
use crate::tracking::Tracker;
use crate::tracking::devices::DeviceRegistry;
use crate::tracking::llrp::LlrpDevices;
use crate::tracking::vision::VisionWorkers;

/// Shared by every handler; cheap to clone.
#[derive(Clone)]
pub struct AppState {
    pub store: Store,
    pub tracker: Arc<Tracker>,
    pub metrics: Arc<Metrics>,
    pub devices: Arc<DeviceRegistry>,
    pub vision: Arc<VisionWorkers>,
    /// The sessions of the LLRP devices, feeding the tracker.
    pub llrp: Arc<LlrpDevices>,
    /// Flips to true when the server stops, so upgraded WebSockets close themselves.
    pub shutdown: watch::Receiver<bool>,
}

impl AppState {
    /// Connects to a new enabled LLRP device; its status starts as connecting.
    pub fn device_added(&self, device: &Device) {
        self.llrp.start(device);
    }

    /// Closes the device's session before forgetting its status, so none comes back.
    pub fn device_removed(&self, device_id: i64) {
        self.llrp.stop(device_id);
        self.devices.forget(device_id);
    }
}
