//! Survey captures in progress: a tag's readings collected over a window, then averaged.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use chrono::{DateTime, Utc};

use super::{LiveSite, Tracker, lock};
use crate::store::{Capture, CaptureStatus, NewFingerprint, Store, StoreError};

/// Longest capture: nobody holds a tag still for more than a minute.
pub const MAX_CAPTURE_MS: i64 = 60_000;
/// How long after its window a capture may still be storing its fingerprint.
const FINISH_GRACE_MS: i64 = 30_000;
/// Why an abandoned capture failed.
pub const ABANDONED: &str = "the server recording the capture stopped before it ended";
/// Why a capture left by the previous run of a lone server failed.
const RESTARTED: &str = "the server restarted during the capture";

/// Whether a capture still recording can no longer end: its window closed longer ago than
/// storing the result takes, so whoever recorded it has stopped.
pub fn is_abandoned(capture: &Capture, now: DateTime<Utc>) -> bool {
    capture.status == CaptureStatus::Recording
        && now.timestamp_millis()
            > capture.started_at.timestamp_millis() + capture.duration_ms + FINISH_GRACE_MS
}

/// Marks failed the captures nobody will end, and says how many. At a lone server's start that
/// is every capture still recording, since the process that ran them is gone; in a cluster,
/// where another instance may be recording one, only the abandoned ones.
pub async fn fail_abandoned_captures(
    store: &Store,
    every_recording: bool,
) -> Result<usize, StoreError> {
    let now = Utc::now();
    let mut failed = 0;
    for capture in store.recording_captures().await? {
        if every_recording || is_abandoned(&capture, now) {
            store
                .finish_capture(
                    capture.id,
                    CaptureStatus::Failed,
                    capture.reads,
                    None,
                    Some(if every_recording {
                        RESTARTED
                    } else {
                        ABANDONED
                    }),
                )
                .await?;
            failed += 1;
        }
    }
    Ok(failed)
}

#[derive(Debug)]
pub(super) struct ActiveCapture {
    pub id: i64,
    pub epc: String,
    reads: Vec<(String, f64)>,
}

impl ActiveCapture {
    pub fn record(&mut self, reader: String, rssi_dbm: f64) {
        self.reads.push((reader, rssi_dbm));
    }
}

/// What a finished capture produced.
#[derive(Debug, Clone, PartialEq)]
pub enum CaptureOutcome {
    Done { reads: usize, fingerprint_id: i64 },
    Failed { reads: usize, reason: String },
}

/// Mean and population standard deviation per reader; readers never heard are `None`.
fn average(
    reads: &[(String, f64)],
    reader_names: &[String],
) -> (BTreeMap<String, Option<f64>>, BTreeMap<String, Option<f64>>) {
    let mut sums: BTreeMap<&str, (f64, f64, usize)> = BTreeMap::new();
    for (reader, rssi) in reads {
        let entry = sums.entry(reader.as_str()).or_default();
        entry.0 += rssi;
        entry.1 += rssi * rssi;
        entry.2 += 1;
    }
    let mut mean = BTreeMap::new();
    let mut std = BTreeMap::new();
    for name in reader_names {
        let stats = sums.get(name.as_str()).map(|&(sum, sum_sq, n)| {
            let m = sum / n as f64;
            (m, (sum_sq / n as f64 - m * m).max(0.0).sqrt())
        });
        mean.insert(name.clone(), stats.map(|s| s.0));
        std.insert(name.clone(), stats.map(|s| s.1));
    }
    (mean, std)
}

impl Tracker {
    /// Starts collecting the capture's tag readings. The caller spawns [`Tracker::run_capture`].
    pub fn begin_capture(&self, site_id: i64, capture: &Capture) {
        let mut live = lock(&self.live);
        // No readers known here: the first ingest sizes the drift estimator.
        let site = live.entry(site_id).or_insert_with(|| LiveSite::new(0));
        site.captures.push(ActiveCapture {
            id: capture.id,
            epc: capture.epc.clone(),
            reads: Vec::new(),
        });
    }

    /// Reads collected so far by a capture that is still recording.
    pub fn capture_reads(&self, site_id: i64, capture_id: i64) -> Option<usize> {
        let live = lock(&self.live);
        let site = live.get(&site_id)?;
        site.captures
            .iter()
            .find(|c| c.id == capture_id)
            .map(|c| c.reads.len())
    }

    /// Waits out the capture window, then stores the averaged fingerprint (or the failure).
    pub async fn run_capture(
        self: Arc<Self>,
        capture: Capture,
    ) -> Result<CaptureOutcome, StoreError> {
        tokio::time::sleep(Duration::from_millis(capture.duration_ms as u64)).await;
        let reads = {
            let mut live = lock(&self.live);
            live.get_mut(&capture.site_id)
                .and_then(|site| {
                    let at = site.captures.iter().position(|c| c.id == capture.id)?;
                    Some(site.captures.swap_remove(at).reads)
                })
                .unwrap_or_default()
        };
        self.finish_capture(&capture, &reads).await
    }

    /// Stores what a capture's window collected, `(reader, RSSI)` per reading of its tag: the
    /// averaged fingerprint, or the failure.
    pub async fn finish_capture(
        &self,
        capture: &Capture,
        reads: &[(String, f64)],
    ) -> Result<CaptureOutcome, StoreError> {
        let outcome = self.store_capture(capture, reads).await?;
        match &outcome {
            CaptureOutcome::Done {
                reads,
                fingerprint_id,
            } => {
                self.store
                    .finish_capture(
                        capture.id,
                        CaptureStatus::Done,
                        *reads as i64,
                        Some(*fingerprint_id),
                        None,
                    )
                    .await?;
                self.invalidate(capture.site_id);
            }
            CaptureOutcome::Failed { reads, reason } => {
                self.store
                    .finish_capture(
                        capture.id,
                        CaptureStatus::Failed,
                        *reads as i64,
                        None,
                        Some(reason),
                    )
                    .await?;
            }
        }
        Ok(outcome)
    }

    async fn store_capture(
        &self,
        capture: &Capture,
        reads: &[(String, f64)],
    ) -> Result<CaptureOutcome, StoreError> {
        if reads.is_empty() {
            return Ok(CaptureOutcome::Failed {
                reads: 0,
                reason: format!(
                    "no reading of tag {} arrived in the {} ms window: check that the tag is in range and the readers are sending",
                    capture.epc, capture.duration_ms
                ),
            });
        }
        let readers = self.store.list_readers(capture.site_id).await?;
        let names: Vec<String> = readers.into_iter().map(|r| r.name).collect();
        let (rssi, rssi_std) = average(reads, &names);
        let fingerprint = NewFingerprint {
            x: capture.x,
            y: capture.y,
            z: capture.z,
            survey: capture.survey.clone(),
            rssi,
            rssi_std: Some(rssi_std),
            samples: Some(reads.len() as i64),
        };
        let stored = self
            .store
            .insert_fingerprints(capture.site_id, &[fingerprint])
            .await?;
        Ok(CaptureOutcome::Done {
            reads: reads.len(),
            fingerprint_id: stored[0].id,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::NewCapture;

    fn recording(started_at: DateTime<Utc>, duration_ms: i64) -> Capture {
        Capture {
            id: 1,
            site_id: 1,
            epc: "E1".into(),
            x: 0.0,
            y: 0.0,
            z: 0.0,
            survey: "default".into(),
            duration_ms,
            status: CaptureStatus::Recording,
            reads: 0,
            fingerprint_id: None,
            error: None,
            started_at,
        }
    }

    #[test]
    fn a_capture_is_abandoned_only_once_its_window_and_the_grace_have_passed() {
        let started = DateTime::from_timestamp_millis(1_700_000_000_000).unwrap();
        let capture = recording(started, 2_000);
        let at = |ms: i64| started + chrono::Duration::milliseconds(ms);
        assert!(!is_abandoned(&capture, at(2_000 + FINISH_GRACE_MS)));
        assert!(is_abandoned(&capture, at(2_001 + FINISH_GRACE_MS)));
        let done = Capture {
            status: CaptureStatus::Done,
            ..capture
        };
        assert!(!is_abandoned(&done, at(MAX_CAPTURE_MS * 10)));
    }

    #[tokio::test]
    async fn a_lone_server_fails_every_capture_left_and_a_cluster_only_abandoned_ones() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("t.db").into()).await.unwrap();
        let site = store
            .create_site(&crate::store::test_backends::new_site("hall"))
            .await
            .unwrap();
        let capture = NewCapture {
            epc: "E1".into(),
            x: 1.0,
            y: 1.0,
            z: 0.0,
            survey: "default".into(),
            duration_ms: 1_000,
        };
        let fresh = store.create_capture(site.id, &capture).await.unwrap();
        // Just started: another instance of a cluster may be recording it.
        assert_eq!(fail_abandoned_captures(&store, false).await.unwrap(), 0);
        assert_eq!(fail_abandoned_captures(&store, true).await.unwrap(), 1);
        let failed = store.capture(site.id, fresh.id).await.unwrap().unwrap();
        assert_eq!(failed.status, CaptureStatus::Failed);
        assert_eq!(failed.error.as_deref(), Some(RESTARTED));
        assert_eq!(fail_abandoned_captures(&store, true).await.unwrap(), 0);
    }

    #[test]
    fn average_per_reader_with_unheard_readers() {
        let reads = vec![
            ("a".to_owned(), -50.0),
            ("a".to_owned(), -54.0),
            ("b".to_owned(), -70.0),
        ];
        let names = vec!["a".to_owned(), "b".to_owned(), "c".to_owned()];
        let (mean, std) = average(&reads, &names);
        // mean of -50 and -54 is -52, population sd 2 (hand computation)
        assert_eq!(mean["a"], Some(-52.0));
        assert_eq!(std["a"], Some(2.0));
        assert_eq!(mean["b"], Some(-70.0));
        assert_eq!(std["b"], Some(0.0));
        assert_eq!(mean["c"], None);
    }
}
