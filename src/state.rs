//! The state every request handler and service shares: the store, the live tracker, the worker
//! pool and the device sessions. It knows nothing of HTTP, so the API can use it without
//! depending on the application's wiring (`app`), which builds it.

use std::future::Future;
use std::net::IpAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use tokio::sync::watch;

use crate::cluster::ClusterHandle;
use crate::ingest::network::Networks;
use crate::limits::{RateLimiter, StreamSlots};
use crate::metrics::Metrics;
use crate::mqtt::MqttHandle;
use crate::store::{Device, Store, StoreError};
use crate::tracking::Tracker;
use crate::tracking::devices::DeviceRegistry;
use crate::tracking::llrp::LlrpDevices;
use crate::tracking::teaching::TeachingPace;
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
    pub guard: Arc<Guard>,
    /// The MQTT adapter, when a broker is configured.
    pub mqtt: Option<MqttHandle>,
    pub streams: Arc<StreamThreads>,
    /// How often live frames may teach each object.
    pub teaching: Arc<TeachingPace>,
    /// This instance's membership of a cluster, when `--nats-url` is given.
    pub cluster: Option<ClusterHandle>,
}

/// Where WebSocket clients run: threads of their own, so a flush to a thousand clients never
/// stands in the run queue before a request; or, with none, the server's own runtime.
pub struct StreamThreads {
    runtime: Option<tokio::runtime::Runtime>,
}

impl StreamThreads {
    /// `threads` 0 runs clients on the caller's runtime. Panics if the OS gives no threads,
    /// as starting the server's own runtime does.
    pub fn new(threads: usize) -> Self {
        let runtime = (threads > 0).then(|| {
            tokio::runtime::Builder::new_multi_thread()
                .worker_threads(threads)
                .thread_name("tagsight-stream")
                .on_thread_start(yield_to_requests)
                .enable_all()
                .build()
                .expect("threads for WebSocket clients")
        });
        Self { runtime }
    }

    /// Runs `client` on the stream threads and waits for it to end.
    pub async fn run(&self, client: impl Future<Output = ()> + Send + 'static) {
        match &self.runtime {
            Some(runtime) => {
                let _ = runtime.spawn(client).await;
            }
            None => client.await,
        }
    }
}

/// The nice value the stream threads take over the server's: when every core is busy the
/// kernel runs requests first, and fan-out gets what is left; its clients then miss flushes and
/// skip to the latest states, as a slow client does, instead of slowing ingestion.
pub const STREAM_NICE: i32 = 10;

/// Lowers the calling thread's priority by [`STREAM_NICE`] below the server's (at most to 19,
/// the lowest); where that is refused (or on another OS) the thread runs as it is.
fn yield_to_requests() {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: on Linux a nice value is per thread, and PRIO_PROCESS with id 0 names the
        // calling thread; neither call reads or writes memory of ours.
        let refused = unsafe {
            let current = libc::getpriority(libc::PRIO_PROCESS, 0);
            libc::setpriority(libc::PRIO_PROCESS, 0, (current + STREAM_NICE).min(19))
        } != 0;
        if refused {
            tracing::debug!("the stream threads keep the server's priority");
        }
    }
}

impl Drop for StreamThreads {
    fn drop(&mut self) {
        // Dropped from async code when the server stops; a plain drop would block there.
        if let Some(runtime) = self.runtime.take() {
            runtime.shutdown_background();
        }
    }
}

/// Who may reach the server and how much of it they may take: the policy the API's access
/// layer enforces, and the counters behind its limits.
#[derive(Debug)]
pub struct Guard {
    /// Host names (lower case) accepted besides loopback names and the connection's own
    /// address: the names clients use to reach this server.
    pub allowed_hosts: Vec<String>,
    /// Origins (`scheme://host[:port]`) whose pages may call the API across origins.
    pub cors_origins: Vec<String>,
    /// Where devices may be; tagsight dials nothing outside these ranges.
    pub device_networks: Networks,
    pub by_address: RateLimiter<IpAddr>,
    /// Keyed by token id.
    pub by_token: RateLimiter<i64>,
    pub streams: StreamSlots,
    /// Latched once a token is seen: tokens are never deleted, only revoked.
    auth_on: AtomicBool,
}

impl Guard {
    pub fn new(
        allowed_hosts: Vec<String>,
        cors_origins: Vec<String>,
        device_networks: Networks,
        by_address: RateLimiter<IpAddr>,
        by_token: RateLimiter<i64>,
        streams: StreamSlots,
    ) -> Self {
        Self {
            allowed_hosts: allowed_hosts
                .into_iter()
                .map(|h| h.trim().to_ascii_lowercase())
                .collect(),
            cors_origins,
            device_networks,
            by_address,
            by_token,
            streams,
            auth_on: AtomicBool::new(false),
        }
    }

    /// Whether requests need a token: once the database holds one (a token made with the CLI
    /// while the server runs counts from the next request).
    pub async fn auth_required(&self, store: &Store) -> Result<bool, StoreError> {
        if self.auth_on.load(Ordering::Relaxed) {
            return Ok(true);
        }
        let on = store.has_tokens().await?;
        if on {
            self.auth_on.store(true, Ordering::Relaxed);
        }
        Ok(on)
    }
}

impl AppState {
    /// Connects to a new enabled LLRP device (its status starts as connecting), and subscribes
    /// to a new MQTT reader's topic. In a cluster only the site's owner connects, and the other
    /// instances hear of the device.
    pub fn device_added(&self, device: &Device) {
        match &self.cluster {
            Some(cluster) => {
                if cluster.owns(device.site_id) {
                    self.llrp.start(device);
                }
                cluster.announce_devices_changed(device.site_id);
            }
            None => self.llrp.start(device),
        }
        if let Some(mqtt) = &self.mqtt {
            mqtt.devices_changed();
        }
    }

    /// Closes the device's session before forgetting its status, so none comes back.
    pub fn device_removed(&self, device: &Device) {
        self.llrp.stop(device.id);
        self.devices.forget(device.id);
        if let Some(cluster) = &self.cluster {
            cluster.announce_devices_changed(device.site_id);
        }
        if let Some(mqtt) = &self.mqtt {
            mqtt.devices_changed();
        }
    }
}
