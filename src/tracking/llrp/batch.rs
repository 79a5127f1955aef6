//! A device's reads turned into tracker readings: gathered into small batches, each antenna
//! mapped to its reader's index in the site's runtime, implausible RSSI left out.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::mpsc;
use tokio::time::{Instant, timeout_at};

use crate::ingest::llrp::session::DeviceRead;
use crate::rfid::is_plausible_rssi_dbm;
use crate::tracking::{LiveReading, SiteRuntime};

/// A batch closes this long after its first read: short next to a 1 s RSSI window, long enough
/// that a reader at 100+ reads/s hands the tracker a few reads at a time, not one.
pub const BATCH_WINDOW: Duration = Duration::from_millis(20);
/// A batch also closes at this many reads, bounding the time spent under the tracker's lock.
pub const BATCH_MAX_READS: usize = 100;

/// A device's antennas resolved against one runtime; rebuilt when the runtime changes.
pub(super) struct AntennaReaders {
    pub(super) runtime: Arc<SiteRuntime>,
    pub(super) index: BTreeMap<u16, usize>,
}

impl AntennaReaders {
    pub(super) fn resolve(antennas: &BTreeMap<u16, String>, runtime: Arc<SiteRuntime>) -> Self {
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
pub(super) struct Skipped {
    pub(super) unmapped: u64,
    pub(super) invalid_rssi: u64,
}

/// The batch's reads of mapped antennas with a plausible RSSI, timestamped by the reader.
pub(super) fn to_readings(
    batch: &[DeviceRead],
    index: &BTreeMap<u16, usize>,
) -> (Vec<LiveReading>, Skipped) {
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
pub(super) async fn next_batch(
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
    use chrono::DateTime;

    use super::*;

    const EPC: &str = "E2000017010B016210000001";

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
        let (sender, mut reads) = mpsc::channel(BATCH_MAX_READS * 4);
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
}
