//! LLRP devices as a source of readings: one client session per enabled `llrp` device, its tag
//! reads mapped antenna -> reader name -> index in the site's current runtime and fed to the
//! tracker in small batches with the reader's own timestamps, and its connection status
//! mirrored into the device registry. In a cluster only the instance that runs a site holds
//! its devices' sessions (a reader takes one client), moving them with the site's lease.
//!
//! A device's task ends when it is stopped (device deleted), when its site or the device row is
//! gone (a site deletion cascades in the database), or at shutdown. Every registry write of a
//! task goes through a `Mirror` that is retired under a lock before the device is forgotten,
//! so a stopping task never resurrects a deleted device's status, even under a reused id.

mod batch;
mod feeder;
mod mirror;

use std::collections::{BTreeSet, HashMap};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use tokio::time::timeout;

pub use batch::{BATCH_MAX_READS, BATCH_WINDOW};
pub use feeder::FeedCounts;
pub use mirror::DEVICE_ERROR;

use super::devices::{ConnectionState, DeviceRegistry};
use super::{ReadingsSink, Tracker, lock};
use crate::ingest::llrp::session::SessionConfig;
use crate::ingest::network::Networks;
use crate::metrics::Metrics;
use crate::store::Device;
use feeder::{Counters, Feeder};
use mirror::Mirror;

/// The session teardown bound, defined with the session (`tagsight inspect llrp` uses it too).
pub use crate::ingest::llrp::session::STOP_LIMIT;

struct Running {
    /// The device as the session was started for it, to tell a changed one.
    device: Device,
    generation: u64,
    mirror: Arc<Mirror>,
    counters: Arc<Counters>,
    stop: oneshot::Sender<()>,
    task: JoinHandle<()>,
}

impl Running {
    /// Stops its registry writes at once and asks the task to end; returns the task to await.
    fn retire(self) -> JoinHandle<()> {
        self.mirror.retire();
        let _ = self.stop.send(());
        self.task
    }
}

#[derive(Default)]
struct Sessions {
    running: HashMap<i64, Running>,
    /// Tasks told to stop and maybe still tearing down; shutdown waits for them.
    stopping: Vec<JoinHandle<()>>,
    next_generation: u64,
    closed: bool,
}

impl Sessions {
    fn park(&mut self, task: JoinHandle<()>) {
        self.stopping.retain(|t| !t.is_finished());
        self.stopping.push(task);
    }
}

/// Every LLRP device's session and feeding task, keyed by device id.
pub struct LlrpDevices {
    tracker: Arc<Tracker>,
    sink: Arc<dyn ReadingsSink>,
    registry: Arc<DeviceRegistry>,
    metrics: Arc<Metrics>,
    sessions: Arc<Mutex<Sessions>>,
    /// Where devices may be: no session dials outside these ranges.
    networks: Networks,
}

impl LlrpDevices {
    /// Sessions whose reads go to `sink` (the tracker itself, or a cluster's route).
    pub fn new(
        tracker: Arc<Tracker>,
        sink: Arc<dyn ReadingsSink>,
        registry: Arc<DeviceRegistry>,
        metrics: Arc<Metrics>,
        networks: Networks,
    ) -> Self {
        Self {
            tracker,
            sink,
            registry,
            metrics,
            sessions: Arc::default(),
            networks,
        }
    }

    /// Connects to the device if it is an enabled `llrp` device, replacing any session it had.
    /// Other devices are left alone (a disabled one loses its session). Needs a tokio runtime.
    pub fn start(&self, device: &Device) {
        let mut sessions = lock(&self.sessions);
        if sessions.closed {
            return;
        }
        if let Some(previous) = sessions.running.remove(&device.id) {
            let task = previous.retire();
            sessions.park(task);
        }
        if device.kind != "llrp" || !device.enabled {
            return;
        }
        let mirror = Arc::new(Mirror {
            registry: self.registry.clone(),
            device_id: device.id,
            live: Mutex::new(true),
        });
        let Some(host) = device.host.clone() else {
            mirror.write(|registry, id| {
                registry.set_state(
                    id,
                    ConnectionState::Error,
                    Some("an llrp device needs a host to connect to".into()),
                );
            });
            return;
        };
        mirror.write(|registry, id| registry.set_state(id, ConnectionState::Connecting, None));
        sessions.next_generation += 1;
        let generation = sessions.next_generation;
        let counters = Arc::<Counters>::default();
        let (stop, stopped) = oneshot::channel();
        let feeder = Feeder {
            device: device.clone(),
            generation,
            tracker: self.tracker.clone(),
            sink: self.sink.clone(),
            metrics: self.metrics.clone(),
            mirror: mirror.clone(),
            counters: counters.clone(),
            sessions: self.sessions.clone(),
            warned_antennas: BTreeSet::new(),
        };
        let config = SessionConfig {
            allowed: Some(self.networks.clone()),
            ..SessionConfig::new(host, device.port)
        };
        // Spawned under the lock, so the task cannot look for its own entry before it exists.
        let task = tokio::spawn(feeder.run(config, stopped));
        sessions.running.insert(
            device.id,
            Running {
                device: device.clone(),
                generation,
                mirror,
                counters,
                stop,
                task,
            },
        );
    }

    /// Starts every enabled `llrp` device of `devices` (the server's start).
    pub fn start_all(&self, devices: &[Device]) {
        for device in devices {
            self.start(device);
        }
    }

    /// Makes this instance hold exactly the sessions of `devices` (the site's rows) that an
    /// enabled `llrp` device needs: the ones it took over in a cluster, or none when it lost the
    /// site. A session whose device is unchanged keeps running.
    pub fn run_site(&self, site_id: i64, devices: &[Device]) {
        let wanted: HashMap<i64, &Device> = devices
            .iter()
            .filter(|d| d.site_id == site_id && d.kind == "llrp" && d.enabled)
            .map(|d| (d.id, d))
            .collect();
        let (stale, missing): (Vec<i64>, Vec<&Device>) = {
            let sessions = lock(&self.sessions);
            let stale = sessions
                .running
                .iter()
                .filter(|(id, r)| {
                    r.device.site_id == site_id && wanted.get(id).is_none_or(|d| **d != r.device)
                })
                .map(|(&id, _)| id)
                .collect();
            let missing = wanted
                .values()
                .filter(|d| sessions.running.get(&d.id).is_none_or(|r| r.device != ***d))
                .copied()
                .collect();
            (stale, missing)
        };
        for id in stale {
            self.stop(id);
        }
        for device in missing {
            self.start(device);
        }
    }

    /// Ends the device's session; it writes nothing more to the registry once this returns.
    /// The teardown finishes in the background (bounded by `STOP_LIMIT`).
    pub fn stop(&self, device_id: i64) {
        let mut sessions = lock(&self.sessions);
        if let Some(running) = sessions.running.remove(&device_id) {
            let task = running.retire();
            sessions.park(task);
        }
    }

    /// The ids of the devices whose sessions run here.
    pub fn running_devices(&self) -> Vec<i64> {
        let mut ids: Vec<i64> = lock(&self.sessions).running.keys().copied().collect();
        ids.sort_unstable();
        ids
    }

    pub fn is_running(&self, device_id: i64) -> bool {
        lock(&self.sessions).running.contains_key(&device_id)
    }

    /// The device's counts since its session started, `None` if it has none.
    pub fn feed_counts(&self, device_id: i64) -> Option<FeedCounts> {
        lock(&self.sessions)
            .running
            .get(&device_id)
            .map(|r| r.counters.snapshot())
    }

    /// Stops every session and waits for their teardowns, at most `STOP_LIMIT` plus a margin
    /// for a batch still being written; refuses new sessions afterwards.
    pub async fn shutdown(&self) {
        let tasks: Vec<JoinHandle<()>> = {
            let mut sessions = lock(&self.sessions);
            sessions.closed = true;
            let running: Vec<Running> = sessions.running.drain().map(|(_, r)| r).collect();
            let mut tasks: Vec<JoinHandle<()>> = running.into_iter().map(Running::retire).collect();
            tasks.append(&mut sessions.stopping);
            tasks
        };
        let aborts: Vec<_> = tasks.iter().map(JoinHandle::abort_handle).collect();
        let all = futures_util::future::join_all(tasks);
        if timeout(STOP_LIMIT + Duration::from_secs(1), all)
            .await
            .is_err()
        {
            tracing::warn!("LLRP sessions still busy at shutdown; aborted");
            for abort in aborts {
                abort.abort();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use chrono::Utc;
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    use tokio::net::TcpListener;
    use tokio::time::Instant;

    use super::*;
    use crate::events::EventBus;
    use crate::ingest::llrp::{
        ClientMessage, Epc, EventTimestamp, FrameSplitter, GeneralDeviceCapabilities, LlrpStatus,
        ReaderEvent, ReaderEventNotification, ReaderMessage, TagReport,
    };
    use crate::store::{NewDevice, NewFingerprint, NewObject, NewReader, NewSite, Store, Window};

    const EPC: &str = "E2000017010B016210000001";
    const EPC_BYTES: [u8; 12] = [0xE2, 0, 0, 0x17, 1, 0x0B, 1, 0x62, 0x10, 0, 0, 1];

    /// A site with readers r1 (0,0) and r2 (4,0), fingerprints at both, and one tagged object;
    /// k = 1 so the fix is exactly the nearest fingerprint.
    struct Fixture {
        _dir: tempfile::TempDir,
        store: Store,
        tracker: Arc<Tracker>,
        registry: Arc<DeviceRegistry>,
        devices: LlrpDevices,
        site_id: i64,
        object_id: i64,
    }

    async fn fixture() -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("t.db").into()).await.unwrap();
        let site = store
            .create_site(&NewSite {
                k: 1,
                weighting: crate::rfid::Weighting::Idw,
                missing: crate::store::MissingMode::Penalty,
                fill_from_survey: false,
                ..crate::store::test_backends::new_site("hall")
            })
            .await
            .unwrap();
        for (name, x) in [("r1", 0.0), ("r2", 4.0)] {
            let reader = NewReader {
                name: name.into(),
                x,
                y: 0.0,
                z: 1.0,
            };
            store.create_reader(site.id, &reader).await.unwrap();
        }
        let fingerprint = |x: f64, r1: f64, r2: f64| NewFingerprint {
            x,
            y: 0.0,
            z: 0.0,
            survey: "test".into(),
            rssi: BTreeMap::from([("r1".into(), Some(r1)), ("r2".into(), Some(r2))]),
            rssi_std: None,
            samples: None,
        };
        store
            .insert_fingerprints(
                site.id,
                &[
                    fingerprint(0.0, -45.0, -65.0),
                    fingerprint(4.0, -65.0, -45.0),
                ],
            )
            .await
            .unwrap();
        let object = store
            .create_object(
                site.id,
                &NewObject {
                    name: "cart".into(),
                    tags: vec![EPC.into()],
                    width_m: 0.4,
                    height_m: 1.0,
                    window: Window {
                        width: 32,
                        height: 80,
                    },
                },
            )
            .await
            .unwrap();
        let tracker = Arc::new(
            Tracker::new(store.clone(), EventBus::default())
                .await
                .unwrap(),
        );
        let registry = Arc::<DeviceRegistry>::default();
        let devices = LlrpDevices::new(
            tracker.clone(),
            tracker.clone(),
            registry.clone(),
            Arc::default(),
            Networks::default(),
        );
        Fixture {
            _dir: dir,
            store,
            tracker,
            registry,
            devices,
            site_id: site.id,
            object_id: object.id,
        }
    }

    impl Fixture {
        async fn llrp_device(&self, port: u16) -> Device {
            let device = NewDevice {
                name: "speedway".into(),
                kind: "llrp".into(),
                host: Some("127.0.0.1".into()),
                port,
                antennas: BTreeMap::from([(1, "r1".into()), (2, "r2".into())]),
                enabled: true,
                mqtt_topic: None,
            };
            self.store
                .create_device(self.site_id, &device)
                .await
                .unwrap()
        }

        fn status(&self, device_id: i64) -> crate::tracking::devices::DeviceStatus {
            self.registry
                .status(device_id, true, false, Utc::now().timestamp_millis())
        }

        async fn wait_for(&self, what: &str, ok: impl Fn() -> bool) {
            let deadline = Instant::now() + Duration::from_secs(10);
            while !ok() {
                assert!(Instant::now() < deadline, "{what}");
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        }
    }

    /// A reader that completes the set-up, sends one report with antennas 1, 2 and the
    /// unmapped 9, then never answers again (not even the teardown).
    async fn mute_after_one_report(listener: TcpListener) {
        let (mut stream, _) = listener.accept().await.unwrap();
        let hello = ReaderMessage::ReaderEventNotification(ReaderEventNotification {
            timestamp: EventTimestamp::UtcUs(1),
            events: vec![ReaderEvent::ConnectionAttempt { status: 0 }],
        });
        stream.write_all(&hello.encode(0)).await.unwrap();
        let mut splitter = FrameSplitter::default();
        let mut buf = [0u8; 4096];
        loop {
            let Some(frame) = splitter.next_frame().unwrap() else {
                let n = stream.read(&mut buf).await.unwrap();
                if n == 0 {
                    return;
                }
                splitter.push(&buf[..n]);
                continue;
            };
            let (header, message) = ClientMessage::decode(&frame.bytes).unwrap();
            let answer = match &message {
                ClientMessage::GetReaderCapabilities => {
                    ReaderMessage::GetReaderCapabilitiesResponse {
                        status: LlrpStatus::success(),
                        general: Some(GeneralDeviceCapabilities {
                            max_antennas: 4,
                            can_set_antenna_properties: false,
                            has_utc_clock: true,
                            manufacturer_pen: 1,
                            model: 1,
                            firmware_version: "mute".into(),
                        }),
                    }
                }
                other => ReaderMessage::Response {
                    message_type: other.response_type().unwrap(),
                    status: LlrpStatus::success(),
                },
            };
            stream
                .write_all(&answer.encode(header.message_id))
                .await
                .unwrap();
            if matches!(message, ClientMessage::StartRoSpec { .. }) {
                break;
            }
        }
        let now_us = Utc::now().timestamp_micros() as u64;
        let tag = |antenna: u16, rssi: i8| TagReport {
            antenna_id: Some(antenna),
            peak_rssi_dbm: Some(rssi),
            first_seen_utc_us: Some(now_us),
            ..TagReport::new(Epc::from_bytes(&EPC_BYTES))
        };
        // The fingerprint at (4, 0): r1 -65 dBm, r2 -45 dBm.
        let report = ReaderMessage::RoAccessReport {
            tags: vec![tag(1, -65), tag(2, -45), tag(9, -50)],
        };
        stream.write_all(&report.encode(1000)).await.unwrap();
        // Read and ignore everything, the teardown included, until the client hangs up.
        while stream.read(&mut buf).await.is_ok_and(|n| n > 0) {}
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn reads_reach_the_tracker_and_a_mute_reader_does_not_hang_shutdown() {
        let fx = fixture().await;
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let port = listener.local_addr().unwrap().port();
        let reader = tokio::spawn(mute_after_one_report(listener));
        let device = fx.llrp_device(port).await;
        fx.devices.start(&device);
        assert!(fx.devices.is_running(device.id));

        fx.wait_for("two reads fed", || fx.status(device.id).reads_total == 2)
            .await;
        let status = fx.status(device.id);
        assert_eq!(status.status, ConnectionState::Connected);
        assert!(status.last_report_at.is_some());
        assert_eq!(
            fx.devices.feed_counts(device.id),
            Some(FeedCounts {
                fed: 2,
                unmapped: 1,
                invalid_rssi: 0
            })
        );
        let (answer, _) = fx.tracker.location(fx.object_id).expect("a fix");
        assert_eq!((answer.fix().x, answer.fix().y), (4.0, 0.0));

        // STOP_ROSPEC goes unanswered: the teardown is cut at STOP_LIMIT, not the 5 s timeout.
        let started = Instant::now();
        timeout(STOP_LIMIT + Duration::from_secs(2), fx.devices.shutdown())
            .await
            .expect("shutdown returns although the reader never answers");
        assert!(started.elapsed() >= STOP_LIMIT, "the teardown was tried");
        assert!(!fx.devices.is_running(device.id));
        timeout(Duration::from_secs(2), reader)
            .await
            .expect("the connection was closed")
            .unwrap();
        // Closed for good: a late device_added starts nothing.
        fx.devices.start(&device);
        assert!(!fx.devices.is_running(device.id));
    }

    fn unused_port() -> u16 {
        std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port()
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn running_a_site_keeps_unchanged_sessions_and_ends_the_others() {
        let fx = fixture().await;
        let device = fx.llrp_device(unused_port()).await;
        let generation = |id: i64| {
            lock(&fx.devices.sessions)
                .running
                .get(&id)
                .map(|r| r.generation)
        };
        fx.devices
            .run_site(fx.site_id, std::slice::from_ref(&device));
        let first = generation(device.id).expect("a session for the site's device");

        fx.devices
            .run_site(fx.site_id, std::slice::from_ref(&device));
        assert_eq!(
            generation(device.id),
            Some(first),
            "an unchanged device keeps its session"
        );

        let moved = Device {
            port: unused_port(),
            ..device.clone()
        };
        fx.devices
            .run_site(fx.site_id, std::slice::from_ref(&moved));
        let second = generation(device.id).expect("a session for the changed device");
        assert_ne!(second, first, "a changed device gets a new session");

        // Another site's rows start nothing here, and running it leaves this site's alone.
        let elsewhere = Device {
            id: device.id + 100,
            site_id: fx.site_id + 1,
            ..device.clone()
        };
        fx.devices
            .run_site(fx.site_id, std::slice::from_ref(&elsewhere));
        assert!(!fx.devices.is_running(elsewhere.id));
        assert!(
            !fx.devices.is_running(device.id),
            "the site's device is no longer listed"
        );

        fx.devices
            .run_site(fx.site_id, std::slice::from_ref(&moved));
        fx.devices.run_site(fx.site_id + 1, &[]);
        assert!(
            fx.devices.is_running(device.id),
            "another site's lease leaves it alone"
        );
        let disabled = Device {
            enabled: false,
            ..moved
        };
        fx.devices.run_site(fx.site_id, &[disabled]);
        assert!(
            !fx.devices.is_running(device.id),
            "a disabled device has no session"
        );
        fx.devices.shutdown().await;
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_stopped_device_writes_no_more_status() {
        let fx = fixture().await;
        let device = fx.llrp_device(unused_port()).await;
        fx.devices.start(&device);
        fx.wait_for("connection refused", || {
            fx.status(device.id).status == ConnectionState::Error
        })
        .await;
        fx.devices.stop(device.id);
        fx.registry.forget(device.id);
        assert!(!fx.devices.is_running(device.id));
        // The session retries every 0.5 s or so; none of its errors may land after the stop.
        tokio::time::sleep(Duration::from_millis(1500)).await;
        let status = fx.status(device.id);
        assert_eq!(
            (status.status, status.last_error),
            (ConnectionState::Connecting, None)
        );
        fx.devices.shutdown().await;
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn deleting_the_site_ends_its_devices_sessions() {
        let fx = fixture().await;
        let device = fx.llrp_device(unused_port()).await;
        fx.devices.start(&device);
        fx.wait_for("connection refused", || {
            fx.status(device.id).last_error.is_some()
        })
        .await;
        // What DELETE /sites/{id} does: the row cascades to the device, the tracker forgets.
        assert!(fx.store.delete_site(fx.site_id).await.unwrap());
        fx.tracker.forget_site(fx.site_id, &[fx.object_id]);
        fx.wait_for("the session ended by itself", || {
            !fx.devices.is_running(device.id)
        })
        .await;
        assert_eq!(
            fx.status(device.id).last_error,
            None,
            "its status is forgotten"
        );
        fx.devices.shutdown().await;
    }
}
