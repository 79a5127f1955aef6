//! One device's task: it owns the device's LLRP session, feeds its reads to the tracker in
//! batches, mirrors the session's status and ends itself when the device or its site is gone.

use std::collections::BTreeSet;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use chrono::Utc;
use tokio::sync::{mpsc, oneshot};
use tokio::time::{MissedTickBehavior, interval};

use super::batch::{AntennaReaders, BATCH_MAX_READS, next_batch, to_readings};
use super::mirror::Mirror;
use super::{STOP_LIMIT, Sessions};
use crate::ingest::llrp::session::{self, DeviceRead, SessionConfig};
use crate::metrics::Metrics;
use crate::store::Device;
use crate::tracking::{ReadingsSink, Tracker, lock};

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
pub(super) struct Counters {
    fed: AtomicU64,
    unmapped: AtomicU64,
    invalid_rssi: AtomicU64,
}

impl Counters {
    pub(super) fn snapshot(&self) -> FeedCounts {
        FeedCounts {
            fed: self.fed.load(Ordering::Relaxed),
            unmapped: self.unmapped.load(Ordering::Relaxed),
            invalid_rssi: self.invalid_rssi.load(Ordering::Relaxed),
        }
    }
}

/// Why a device's task ended by itself.
struct DeviceGone;

/// One device's task: owns its session, batches its reads into the tracker and mirrors its
/// status.
pub(super) struct Feeder {
    pub(super) device: Device,
    pub(super) generation: u64,
    pub(super) tracker: Arc<Tracker>,
    /// Where the readings go: the tracker, or in a cluster the site's owner.
    pub(super) sink: Arc<dyn ReadingsSink>,
    pub(super) metrics: Arc<Metrics>,
    pub(super) mirror: Arc<Mirror>,
    pub(super) counters: Arc<Counters>,
    pub(super) sessions: Arc<Mutex<Sessions>>,
    /// Unmapped antennas already logged, so that a busy one does not flood the log.
    pub(super) warned_antennas: BTreeSet<u16>,
}

impl Feeder {
    pub(super) async fn run(mut self, config: SessionConfig, mut stopped: oneshot::Receiver<()>) {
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
        match self.sink.feed(&map.runtime, &readings).await {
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
