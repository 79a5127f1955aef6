//! Live status of each device: connection state, last error and read counts.

use std::collections::{HashMap, VecDeque};
use std::sync::Mutex;

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::lock;

/// Span over which `reads_per_s` is averaged.
pub const READ_RATE_WINDOW_MS: i64 = 5_000;
/// A push device (Impinj IoT) counts as receiving while it posted within this span.
pub const PUSH_FRESHNESS_MS: i64 = 60_000;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum ConnectionState {
    /// tagsight is dialling the reader (LLRP).
    Connecting,
    /// The session is up (LLRP).
    Connected,
    Error,
    Disabled,
    /// A push device (Impinj IoT) that has not posted an event since tagsight started.
    Waiting,
    /// A push device whose events arrive.
    Receiving,
    /// A push device that posted once but not within the freshness span: check its webhook.
    Silent,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DeviceStatus {
    pub status: ConnectionState,
    pub last_error: Option<String>,
    pub last_report_at: Option<DateTime<Utc>>,
    pub reads_total: u64,
    pub reads_per_s: f64,
    /// Reads of EPCs that no object of the site carries: a tag registered with a typo, or one
    /// not registered yet, shows up here.
    pub unknown_epc_reads: u64,
}

#[derive(Debug, Default)]
struct Live {
    state: Option<ConnectionState>,
    last_error: Option<String>,
    last_report_ms: Option<i64>,
    reads_total: u64,
    unknown_epc_reads: u64,
    /// (arrival ms, reads) of recent reports, for the rate.
    recent: VecDeque<(i64, u64)>,
}

/// Every device's live counters, keyed by device id.
#[derive(Debug, Default)]
pub struct DeviceRegistry {
    devices: Mutex<HashMap<i64, Live>>,
}

impl DeviceRegistry {
    pub fn set_state(&self, device_id: i64, state: ConnectionState, error: Option<String>) {
        let mut devices = lock(&self.devices);
        let live = devices.entry(device_id).or_default();
        live.state = Some(state);
        if state == ConnectionState::Connected {
            live.last_error = None;
        } else if error.is_some() {
            live.last_error = error;
        }
    }

    /// Counts a report of `reads` tag reads arriving at `now_ms`.
    pub fn report(&self, device_id: i64, reads: u64, now_ms: i64) {
        let mut devices = lock(&self.devices);
        let live = devices.entry(device_id).or_default();
        live.reads_total += reads;
        live.last_report_ms = Some(now_ms);
        live.recent.push_back((now_ms, reads));
        while live
            .recent
            .front()
            .is_some_and(|&(t, _)| t < now_ms - READ_RATE_WINDOW_MS)
        {
            live.recent.pop_front();
        }
    }

    /// Counts reads of EPCs that belong to no object.
    pub fn count_unknown(&self, device_id: i64, reads: u64) {
        lock(&self.devices)
            .entry(device_id)
            .or_default()
            .unknown_epc_reads += reads;
    }

    pub fn forget(&self, device_id: i64) {
        lock(&self.devices).remove(&device_id);
    }

    /// The status as of `now_ms`. Push devices have no connection to report: they are waiting
    /// until their first post, receiving while they keep posting, and silent after.
    pub fn status(&self, device_id: i64, enabled: bool, pushes: bool, now_ms: i64) -> DeviceStatus {
        let devices = lock(&self.devices);
        let live = devices.get(&device_id);
        let recent_reads: u64 = live
            .map(|l| {
                l.recent
                    .iter()
                    .filter(|&&(t, _)| t >= now_ms - READ_RATE_WINDOW_MS)
                    .map(|&(_, n)| n)
                    .sum()
            })
            .unwrap_or(0);
        let last_report_ms = live.and_then(|l| l.last_report_ms);
        let status = if !enabled {
            ConnectionState::Disabled
        } else if pushes {
            match last_report_ms {
                None => ConnectionState::Waiting,
                Some(t) if now_ms - t <= PUSH_FRESHNESS_MS => ConnectionState::Receiving,
                Some(_) => ConnectionState::Silent,
            }
        } else {
            live.and_then(|l| l.state)
                .unwrap_or(ConnectionState::Connecting)
        };
        DeviceStatus {
            status,
            last_error: live.and_then(|l| l.last_error.clone()),
            last_report_at: last_report_ms.map(super::millis_to_datetime),
            reads_total: live.map_or(0, |l| l.reads_total),
            reads_per_s: recent_reads as f64 * 1000.0 / READ_RATE_WINDOW_MS as f64,
            unknown_epc_reads: live.map_or(0, |l| l.unknown_epc_reads),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_rate_over_the_window() {
        let registry = DeviceRegistry::default();
        assert_eq!(
            registry.status(1, true, true, 0).status,
            ConnectionState::Waiting
        );
        registry.report(1, 100, 0);
        registry.report(1, 150, 4_000);
        // 250 reads in the last 5 s = 50 reads/s
        let status = registry.status(1, true, true, 4_500);
        assert_eq!(status.reads_total, 250);
        assert_eq!(status.reads_per_s, 50.0);
        assert_eq!(status.status, ConnectionState::Receiving);
        assert_eq!(status.unknown_epc_reads, 0);
        registry.count_unknown(1, 7);
        registry.count_unknown(1, 3);
        assert_eq!(registry.status(1, true, true, 4_500).unknown_epc_reads, 10);
        // the first report falls out of the window
        assert_eq!(registry.status(1, true, true, 5_500).reads_per_s, 30.0);
        assert_eq!(
            registry.status(1, true, true, 100_000).status,
            ConnectionState::Silent
        );
        assert_eq!(
            registry.status(1, false, true, 4_500).status,
            ConnectionState::Disabled
        );
    }

    #[test]
    fn errors_stay_until_connected_again() {
        let registry = DeviceRegistry::default();
        registry.set_state(2, ConnectionState::Error, Some("connection refused".into()));
        assert_eq!(
            registry.status(2, true, false, 0).last_error.as_deref(),
            Some("connection refused")
        );
        registry.set_state(2, ConnectionState::Connecting, None);
        assert_eq!(
            registry.status(2, true, false, 0).status,
            ConnectionState::Connecting
        );
        assert!(registry.status(2, true, false, 0).last_error.is_some());
        registry.set_state(2, ConnectionState::Connected, None);
        assert_eq!(registry.status(2, true, false, 0).last_error, None);
    }
}
