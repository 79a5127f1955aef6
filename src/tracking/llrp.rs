//! LLRP devices as a source of readings: one client session per enabled `llrp` device, its tag
//! reads mapped antenna -> reader name -> index in the site's current runtime and fed to the
//! tracker in small batches with the reader's own timestamps, and its connection status
//! mirrored into the device registry.
//!
//! A device's task ends when it is stopped (device deleted), when its site or the device row is
//! gone (a site deletion cascades in the database), or at shutdown. Every registry write of a
//! task goes through a `Mirror` that is retired under a lock before the device is forgotten,
//! so a stopping task never resurrects a deleted device's status, even under a reused id.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use chrono::Utc;
use tokio::sync::{mpsc, oneshot};
use tokio::task::JoinHandle;
use tokio::time::{Instant, MissedTickBehavior, interval, timeout, timeout_at};

use super::devices::{ConnectionState, DeviceRegistry};
use super::{LiveReading, SiteRuntime, Tracker, lock};
use crate::ingest::llrp::session::{self, DeviceRead, SessionConfig, SessionState, SessionStatus};
use crate::ingest::network::Networks;
use crate::metrics::Metrics;
use crate::rfid::is_plausible_rssi_dbm;
use crate::store::Device;

/// The session teardown bound, defined with the session (`tagsight inspect llrp` uses it too).
pub use crate::ingest::llrp::session::STOP_LIMIT;

/// A batch closes this long after its first read: short next to a 1 s RSSI window, long enough
/// that a reader at 100+ reads/s hands the tracker a few reads at a time, not one.
pub const BATCH_WINDOW: Duration = Duration::from_millis(20);
/// A batch also closes at this many reads, bounding the time spent under the tracker's lock.
pub const BATCH_MAX_READS: usize = 100;
/// Reads queued between the session and the feeding task: several seconds at 130 reads/s
/// (the upper end of READERS.md's rates), so a slow store write does not stall the socket.
const READ_QUEUE: usize = 4096;
/// How often an idle device checks that its row still exists.
const EXISTENCE_CHECK_PERIOD: Duration = Duration::from_secs(1);

/// What happened to a device's reads besides being fed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FeedCounts {
    /// Fed to the tracker.
    pub fed: u64,
    /// From an antenna the device does not map, or mapped to a reader the site no longer has.
    pub unmapped: u64,
    /// RSSI outside the plausible range.
    pub invalid_rssi: u64,
}

#[derive(Debug, Default)]
struct Counters {
    fed: AtomicU64,
    unmapped: AtomicU64,
    invalid_rssi: AtomicU64,
}

impl Counters {
    fn snapshot(&self) -> FeedCounts {
        FeedCounts {
            fed: self.fed.load(Ordering::Relaxed),
            unmapped: self.unmapped.load(Ordering::Relaxed),
            invalid_rssi: self.invalid_rssi.load(Ordering::Relaxed),
        }
    }
}

/// What a device's status says of any failed connection; the server log has the cause.
pub const DEVICE_ERROR: &str =
    "the reader cannot be reached, or does not answer as an LLRP reader: see the server log";

/// One device's window onto the registry, closed for good by `retire`.
struct Mirror {
    registry: Arc<DeviceRegistry>,
    device_id: i64,
    live: Mutex<bool>,
}

impl Mirror {
    fn write(&self, change: impl FnOnce(&DeviceRegistry, i64)) {
        let live = lock(&self.live);
        if *live {
            change(&self.registry, self.device_id);
        }
    }

    fn retire(&self) {
        *lock(&self.live) = false;
    }

    fn session_state(&self, status: &SessionStatus) {
        let state = match status.state {
            SessionState::Connecting => ConnectionState::Connecting,
            SessionState::Connected => ConnectionState::Connected,
            SessionState::Error => ConnectionState::Error,
            SessionState::Stopped => return,
        };
        // The cause goes to the log only: told to the client, "refused" against "timed out"
        // would let anyone who may create devices scan ports through the server.
        let error = if state == ConnectionState::Error {
            if let Some(cause) = &status.last_error {
                tracing::warn!(device = self.device_id, error = %cause, "LLRP connection failed");
            }
            Some(DEVICE_ERROR.to_owned())
        } else {
            None
        };
        self.write(|registry, id| registry.set_state(id, state, error));
    }
}

struct Running {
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
    registry: Arc<DeviceRegistry>,
    metrics: Arc<Metrics>,
    sessions: Arc<Mutex<Sessions>>,
    /// Where devices may be: no session dials outside these ranges.
    networks: Networks,
}

impl LlrpDevices {
    pub fn new(
        tracker: Arc<Tracker>,
        registry: Arc<DeviceRegistry>,
        metrics: Arc<Metrics>,
        networks: Networks,
    ) -> Self {
        Self {
            tracker,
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

    /// Ends the device's session; it writes nothing more to the registry once this returns.
    /// The teardown finishes in the background (bounded by `STOP_LIMIT`).
    pub fn stop(&self, device_id: i64) {
        let mut sessions = lock(&self.sessions);
        if let Some(running) = sessions.running.remove(&device_id) {
            let task = running.retire();
            sessions.park(task);
        }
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

/// Why a device's task ended by itself.
struct DeviceGone;

/// One device's task: owns its session, batches its reads into the tracker and mirrors its
/// status.
struct Feeder {
    device: Device,
    generation: u64,
    tracker: Arc<Tracker>,
    metrics: Arc<Metrics>,
    mirror: Arc<Mirror>,
    counters: Arc<Counters>,
    sessions: Arc<Mutex<Sessions>>,
    /// Unmapped antennas already logged, so that a busy one does not flood the log.
    warned_antennas: BTreeSet<u16>,
}

impl Feeder {
    async fn run(mut self, config: SessionConfig, mut stopped: oneshot::Receiver<()>) {
        let (sender, mut reads) = mpsc::channel(READ_QUEUE);
        let session = session::spawn(config, sender);
        let mut status = session.status.watch();
        let mut existence = interval(EXISTENCE_CHECK_PERIOD);
        existence.set_missed_tick_behavior(MissedTickBehavior::Delay);
        let mut antennas: Option<AntennaReaders> = None;
        let mut batch = Vec::with_capacity(BATCH_MAX_READS);
        loop {
            tokio::select! {
                // Sent by `stop`, or dropped with the entry: either way, stop.
                _ = &mut stopped => break,
                changed = status.changed() => {
                    if changed.is_err() {
                        break;
                    }
                    let snapshot = status.borrow_and_update().clone();
                    self.mirror.session_state(&snapshot);
                }
                read = reads.recv() => {
                    let Some(first) = read else { break };
                    next_batch(first, &mut reads, &mut batch).await;
                    if self.feed(&batch, &mut antennas).await.is_err() {
                        self.retire_self();
                        break;
                    }
                }
                _ = existence.tick() => {
                    if self.check_exists().await.is_err() {
                        self.retire_self();
                        break;
                    }
                }
            }
        }
        if !session.stop_within(STOP_LIMIT).await {
            tracing::warn!(
                device = self.device.id,
                "LLRP teardown unanswered; connection dropped"
            );
        }
    }

    /// Maps and feeds one batch. Fails only when the site is gone.
    async fn feed(
        &mut self,
        batch: &[DeviceRead],
        antennas: &mut Option<AntennaReaders>,
    ) -> Result<(), DeviceGone> {
        let runtime = match self.tracker.runtime(self.device.site_id).await {
            Ok(Some(runtime)) => runtime,
            Ok(None) => return Err(DeviceGone),
            Err(error) => {
                tracing::warn!(device = self.device.id, %error, "site not loaded; LLRP reads dropped");
                return Ok(());
            }
        };
        let map = match antennas {
            Some(map) if Arc::ptr_eq(&map.runtime, &runtime) => map,
            _ => antennas.insert(AntennaReaders::resolve(&self.device.antennas, runtime)),
        };
        let (readings, skipped) = to_readings(batch, &map.index);
        self.counters
            .fed
            .fetch_add(readings.len() as u64, Ordering::Relaxed);
        self.counters
            .unmapped
            .fetch_add(skipped.unmapped, Ordering::Relaxed);
        self.counters
            .invalid_rssi
            .fetch_add(skipped.invalid_rssi, Ordering::Relaxed);
        for read in batch {
            if !map.index.contains_key(&read.antenna_id)
                && self.warned_antennas.insert(read.antenna_id)
            {
                tracing::warn!(
                    device = self.device.id,
                    antenna = read.antenna_id,
                    "reads of an antenna mapped to no reader of the site are counted, not used"
                );
            }
        }
        let now_ms = Utc::now().timestamp_millis();
        self.mirror
            .write(|registry, id| registry.report(id, readings.len() as u64, now_ms));
        if readings.is_empty() {
            return Ok(());
        }
        match self.tracker.ingest(&map.runtime, &readings).await {
            Ok(summary) => {
                self.metrics.readings(summary.accepted as u64);
                let unknown = summary.unknown_epc as u64;
                self.mirror
                    .write(|registry, id| registry.count_unknown(id, unknown));
            }
            Err(error) => {
                tracing::warn!(device = self.device.id, %error, "LLRP reads not ingested")
            }
        }
        Ok(())
    }

    /// Fails when the device's row is gone, or now belongs to another device (a reused id).
    async fn check_exists(&self) -> Result<(), DeviceGone> {
        match self.tracker.store().device(self.device.id).await {
            Ok(Some(row)) if row.created_at == self.device.created_at => Ok(()),
            Ok(_) => Err(DeviceGone),
            Err(error) => {
                tracing::warn!(device = self.device.id, %error, "cannot check the device");
                Ok(())
            }
        }
    }

    /// Removes this task's own entry, unless a newer session replaced it meanwhile.
    fn retire_self(&self) {
        let mut sessions = lock(&self.sessions);
        let mine = sessions
            .running
            .get(&self.device.id)
            .is_some_and(|r| r.generation == self.generation);
        if mine {
            tracing::info!(device = self.device.id, "LLRP device gone; session closing");
            let running = sessions
                .running
                .remove(&self.device.id)
                .expect("checked above");
            running.mirror.retire();
            self.mirror.registry.forget(self.device.id);
            // Its own handle: the task is ending, and shutdown may still wait for it.
            sessions.park(running.task);
        }
    }
}

/// A device's antennas resolved against one runtime; rebuilt when the runtime changes.
struct AntennaReaders {
    runtime: Arc<SiteRuntime>,
    index: BTreeMap<u16, usize>,
}

impl AntennaReaders {
    fn resolve(antennas: &BTreeMap<u16, String>, runtime: Arc<SiteRuntime>) -> Self {
        let index = resolve(antennas, |name| runtime.reader_index(name));
        Self { runtime, index }
    }
}

/// Antenna id -> reader index; an antenna whose reader the site does not have is left out.
fn resolve(
    antennas: &BTreeMap<u16, String>,
    reader_index: impl Fn(&str) -> Option<usize>,
) -> BTreeMap<u16, usize> {
    antennas
        .iter()
        .filter_map(|(&antenna, name)| Some((antenna, reader_index(name)?)))
        .collect()
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct Skipped {
    unmapped: u64,
    invalid_rssi: u64,
}

/// The batch's reads of mapped antennas with a plausible RSSI, timestamped by the reader.
fn to_readings(batch: &[DeviceRead], index: &BTreeMap<u16, usize>) -> (Vec<LiveReading>, Skipped) {
    let mut skipped = Skipped::default();
    let readings = batch
        .iter()
        .filter_map(|read| {
            let Some(&reader) = index.get(&read.antenna_id) else {
                skipped.unmapped += 1;
                return None;
            };
            if !is_plausible_rssi_dbm(read.rssi_dbm) {
                skipped.invalid_rssi += 1;
                return None;
            }
            Some(LiveReading {
                epc: read.epc_hex.clone(),
                reader,
                rssi_dbm: read.rssi_dbm,
                timestamp_ms: read.timestamp.timestamp_millis(),
                doppler_hz: read.doppler_hz,
                channel_index: read.channel_index,
                phase_rad: read.phase_rad,
            })
        })
        .collect();
    (readings, skipped)
}

/// Fills `batch` with `first` and whatever else arrives within `BATCH_WINDOW`, up to
/// `BATCH_MAX_READS`.
async fn next_batch(
    first: DeviceRead,
    reads: &mut mpsc::Receiver<DeviceRead>,
    batch: &mut Vec<DeviceRead>,
) {
    batch.clear();
    batch.push(first);
    let deadline = Instant::now() + BATCH_WINDOW;
    while batch.len() < BATCH_MAX_READS {
        match timeout_at(deadline, reads.recv()).await {
            Ok(Some(read)) => batch.push(read),
            Ok(None) | Err(_) => break,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use chrono::{DateTime, Utc};
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    use tokio::net::TcpListener;

    use super::*;
    use crate::events::EventBus;
    use crate::ingest::llrp::{
        ClientMessage, Epc, EventTimestamp, FrameSplitter, GeneralDeviceCapabilities, LlrpStatus,
        ReaderEvent, ReaderEventNotification, ReaderMessage, TagReport,
    };
    use crate::store::{NewDevice, NewFingerprint, NewObject, NewReader, NewSite, Store, Window};

    const EPC: &str = "E2000017010B016210000001";
    const EPC_BYTES: [u8; 12] = [0xE2, 0, 0, 0x17, 1, 0x0B, 1, 0x62, 0x10, 0, 0, 1];

    fn read(antenna_id: u16, rssi_dbm: f64, timestamp_ms: i64) -> DeviceRead {
        DeviceRead {
            epc_hex: EPC.into(),
            antenna_id,
            rssi_dbm,
            timestamp: DateTime::from_timestamp_millis(timestamp_ms).unwrap(),
            channel_index: None,
            phase_rad: None,
            doppler_hz: None,
        }
    }

    #[test]
    fn antennas_resolve_to_the_runtimes_reader_indices() {
        let antennas = BTreeMap::from([
            (1, "r1".to_string()),
            (2, "r2".to_string()),
            (3, "deleted".to_string()),
        ]);
        // The runtime's readers in fingerprint order are r2, r1: indices follow the runtime,
        // not the antenna numbering; a reader it lacks drops its antenna.
        let index = resolve(&antennas, |name| match name {
            "r2" => Some(0),
            "r1" => Some(1),
            _ => None,
        });
        assert_eq!(index, BTreeMap::from([(1, 1), (2, 0)]));
    }

    #[test]
    fn reads_become_readings_with_the_readers_timestamps() {
        let index = BTreeMap::from([(1, 0), (2, 1)]);
        let batch = [
            read(1, -60.25, 1_700_000_000_123),
            read(2, -71.0, 1_700_000_000_456),
            // antenna 4 maps to nothing
            read(4, -50.0, 1_700_000_000_500),
            // +3 dBm and -121 dBm lie outside READERS.md's [-120, 0] dBm
            read(1, 3.0, 1_700_000_000_600),
            read(2, -121.0, 1_700_000_000_700),
            // the range is inclusive at both ends
            read(2, -120.0, 1_700_000_000_800),
        ];
        let (readings, skipped) = to_readings(&batch, &index);
        let got: Vec<(usize, f64, i64)> = readings
            .iter()
            .map(|r| (r.reader, r.rssi_dbm, r.timestamp_ms))
            .collect();
        assert_eq!(
            got,
            vec![
                (0, -60.25, 1_700_000_000_123),
                (1, -71.0, 1_700_000_000_456),
                (1, -120.0, 1_700_000_000_800),
            ]
        );
        assert!(readings.iter().all(|r| r.epc == EPC));
        assert_eq!(
            skipped,
            Skipped {
                unmapped: 1,
                invalid_rssi: 2
            }
        );
    }

    #[tokio::test]
    async fn batches_close_at_the_size_cap_the_window_or_the_end() {
        let (sender, mut reads) = mpsc::channel(READ_QUEUE);
        for i in 0..250 {
            sender.send(read(1, -60.0, i)).await.unwrap();
        }
        let mut batch = Vec::new();
        // 250 queued reads: 100, 100, then the 50 left once the window passes.
        for expected in [100, 100, 50] {
            let first = reads.recv().await.unwrap();
            next_batch(first, &mut reads, &mut batch).await;
            assert_eq!(batch.len(), expected);
        }
        assert_eq!(batch.last().unwrap().timestamp.timestamp_millis(), 249);
        // Nothing else arrives: a lone read is a batch after the window.
        sender.send(read(1, -60.0, 250)).await.unwrap();
        let first = reads.recv().await.unwrap();
        let started = Instant::now();
        next_batch(first, &mut reads, &mut batch).await;
        assert_eq!(batch.len(), 1);
        assert!(started.elapsed() >= BATCH_WINDOW);
        // A closed channel ends the batch early.
        sender.send(read(1, -60.0, 251)).await.unwrap();
        drop(sender);
        let first = reads.recv().await.unwrap();
        next_batch(first, &mut reads, &mut batch).await;
        assert_eq!(batch.len(), 1);
    }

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
                name: "hall".into(),
                width_m: 4.0,
                length_m: 3.0,
                default_rssi_dbm: -90.0,
                k: 1,
                weighting: crate::rfid::Weighting::Idw,
                missing: crate::store::MissingMode::Penalty,
                window_ms: 1000,
                delta_m: None,
                method: crate::rfid::LocateMethod::Wknn,
                change_db: None,
                fill_from_survey: false,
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
