//! Live object tracking: readings into per-site windows, RFID fixes, survey captures, and each
//! object's location state, persisted and published as events.
//!
//! This is the imperative shell around `rfid` and `fusion::location_state`: it owns the locks,
//! the store and the event bus, and keeps the math in the core.

mod capture;
pub mod devices;
pub mod llrp;
pub mod pool;
mod runtime;
pub mod vision;

use std::collections::{BTreeSet, HashMap};
use std::sync::{Arc, Mutex, MutexGuard};

use chrono::{DateTime, TimeZone, Utc};
use serde::Serialize;

use crate::events::EventBus;
use crate::fusion::{FixSource, LocationFix, location_state};
use crate::geometry::Position;
use crate::rfid::{self, ReadingWindows};
use crate::store::{Store, StoreError, StoredLocation};

pub use capture::CaptureOutcome;
pub use runtime::{SiteRuntime, TrackedObject};

use capture::ActiveCapture;

/// How far ahead of the server's clock a reading or frame may be dated. Reader clocks drift by
/// seconds; anything further ahead is a wrong clock, and a fix dated in the future would never
/// be replaced by the present ones.
pub const MAX_CLOCK_AHEAD_MS: i64 = 5_000;

/// Whether `timestamp_ms` lies further ahead of `now_ms` than a drifting clock explains.
pub fn is_future_dated(timestamp_ms: i64, now_ms: i64) -> bool {
    timestamp_ms > now_ms.saturating_add(MAX_CLOCK_AHEAD_MS)
}

/// One validated live reading as it enters the tracker (from HTTP, LLRP or Impinj), before the
/// rfid windows keep it: the reader is an index into the runtime's readers.
#[derive(Debug, Clone)]
pub struct LiveReading {
    pub epc: String,
    pub reader: usize,
    pub rssi_dbm: f64,
    pub timestamp_ms: i64,
}

/// What became of a batch of readings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IngestSummary {
    /// Readings of known tags that entered the windows.
    pub accepted: usize,
    /// Readings of tags that belong to no object: counted, and recorded only by a capture.
    pub unknown_epc: usize,
    /// Readings not used: dated too far in the future, or older than the tag's kept history.
    pub dropped: usize,
}

/// A `location` event on a site's WebSocket stream (`/api/v1/sites/{site}/stream`), sent when
/// an object's reported location changes.
#[derive(Debug, Clone, Serialize)]
pub struct LocationEvent<'a> {
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub object_id: i64,
    pub name: &'a str,
    /// Flattened: the event's JSON keeps `x`, `y` and `z` at the top level.
    #[serde(flatten)]
    pub position: Position,
    pub error_m: f64,
    pub source: FixSource,
    pub timestamp: DateTime<Utc>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_id: Option<i64>,
}

/// Where a fix came from, beyond its source: the frame and camera of a vision fix.
#[derive(Debug, Clone, Copy, Default)]
pub struct FixOrigin {
    pub frame_id: Option<i64>,
    pub camera_id: Option<i64>,
}

/// Readings, windows and captures of one site, reset when its readers or window change.
struct LiveSite {
    reader_ids: Vec<i64>,
    window_ms: i64,
    windows: ReadingWindows,
    captures: Vec<ActiveCapture>,
}

pub struct Tracker {
    store: Store,
    events: EventBus,
    runtimes: Mutex<HashMap<i64, Arc<SiteRuntime>>>,
    live: Mutex<HashMap<i64, LiveSite>>,
    locations: Mutex<HashMap<i64, (LocationFix, FixOrigin)>>,
    /// The newest RFID fix of each object, whether or not it became the location: frames
    /// search around it.
    rfid_fixes: Mutex<HashMap<i64, LocationFix>>,
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panic while holding one of these locks leaves plain data that is still consistent
    // (every update is a single insert or push), so poisoning is not a reason to stop serving.
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

pub fn millis_to_datetime(timestamp_ms: i64) -> DateTime<Utc> {
    Utc.timestamp_millis_opt(timestamp_ms)
        .single()
        .unwrap_or_else(Utc::now)
}

impl Tracker {
    /// Loads every object's last location, so the first reading after a restart is judged
    /// against what was known before it.
    pub async fn new(store: Store, events: EventBus) -> Result<Self, StoreError> {
        store.fail_interrupted_captures().await?;
        let mut locations = HashMap::new();
        let now_ms = Utc::now().timestamp_millis();
        for site in store.list_sites().await? {
            for stored in store.site_locations(site.id).await? {
                if is_future_dated(stored.timestamp.timestamp_millis(), now_ms) {
                    // Saved before future dates were refused: it would outrank every real fix.
                    tracing::warn!(
                        object = stored.object_id,
                        timestamp = %stored.timestamp,
                        "ignoring a stored location dated in the future"
                    );
                    continue;
                }
                let fix = LocationFix {
                    x: stored.x,
                    y: stored.y,
                    z: stored.z,
                    error_m: stored.error_m,
                    source: stored.source,
                    timestamp_ms: stored.timestamp.timestamp_millis(),
                };
                let origin = FixOrigin {
                    frame_id: stored.frame_id,
                    camera_id: stored.camera_id,
                };
                locations.insert(stored.object_id, (fix, origin));
            }
        }
        Ok(Self {
            store,
            events,
            runtimes: Mutex::default(),
            live: Mutex::default(),
            locations: Mutex::new(locations),
            rfid_fixes: Mutex::default(),
        })
    }

    pub fn store(&self) -> &Store {
        &self.store
    }

    pub fn events(&self) -> &EventBus {
        &self.events
    }

    /// The site's readers, survey, objects and parameters; `None` if the site does not exist.
    pub async fn runtime(&self, site_id: i64) -> Result<Option<Arc<SiteRuntime>>, StoreError> {
        if let Some(runtime) = lock(&self.runtimes).get(&site_id) {
            return Ok(Some(runtime.clone()));
        }
        let Some(runtime) = SiteRuntime::load(&self.store, site_id).await? else {
            return Ok(None);
        };
        let runtime = Arc::new(runtime);
        lock(&self.runtimes).insert(site_id, runtime.clone());
        Ok(Some(runtime))
    }

    /// Drops the cached runtime after the site, its readers, fingerprints or objects changed.
    pub fn invalidate(&self, site_id: i64) {
        lock(&self.runtimes).remove(&site_id);
    }

    /// Forgets everything live about a deleted site.
    pub fn forget_site(&self, site_id: i64, object_ids: &[i64]) {
        self.invalidate(site_id);
        lock(&self.live).remove(&site_id);
        let mut locations = lock(&self.locations);
        for id in object_ids {
            locations.remove(id);
        }
    }

    pub fn forget_object(&self, site_id: i64, object_id: i64) {
        self.invalidate(site_id);
        lock(&self.locations).remove(&object_id);
        lock(&self.rfid_fixes).remove(&object_id);
    }

    /// Adds readings to the site's windows and captures, then re-locates every object whose
    /// tags were heard.
    pub async fn ingest(
        &self,
        runtime: &SiteRuntime,
        readings: &[LiveReading],
    ) -> Result<IngestSummary, StoreError> {
        let mut summary = IngestSummary::default();
        let now_ms = Utc::now().timestamp_millis();
        let mut touched = BTreeSet::new();
        let fixes = {
            let mut live = lock(&self.live);
            let site = Self::live_site(&mut live, runtime);
            for reading in readings {
                if is_future_dated(reading.timestamp_ms, now_ms) {
                    summary.dropped += 1;
                    continue;
                }
                for capture in site.captures.iter_mut().filter(|c| c.epc == reading.epc) {
                    capture.record(
                        runtime.readers[reading.reader].name.clone(),
                        reading.rssi_dbm,
                    );
                }
                let Some(object_id) = runtime.owner_of(&reading.epc) else {
                    // An unknown tag is never located, so its readings are counted but not
                    // windowed (captures keep their own): new EPCs must not grow memory.
                    summary.unknown_epc += 1;
                    continue;
                };
                let kept = site.windows.push(
                    &reading.epc,
                    reading.reader,
                    reading.rssi_dbm,
                    reading.timestamp_ms,
                );
                if kept {
                    summary.accepted += 1;
                    touched.insert(object_id);
                } else {
                    summary.dropped += 1;
                }
            }
            touched
                .iter()
                .filter_map(|&object_id| {
                    let object = runtime.objects.get(&object_id)?;
                    Some((object_id, Self::rfid_fix(runtime, &site.windows, object)?))
                })
                .collect::<Vec<_>>()
        };
        {
            let mut rfid_fixes = lock(&self.rfid_fixes);
            for (object_id, fix) in &fixes {
                rfid_fixes.insert(*object_id, *fix);
            }
        }
        for (object_id, fix) in fixes {
            self.offer(runtime, object_id, fix, FixOrigin::default())
                .await?;
        }
        Ok(summary)
    }

    /// The mean of the fixes of the object's tags heard in the current window (the paper's
    /// case 3 for several tags), or `None` when no tag can be located.
    fn rfid_fix(
        runtime: &SiteRuntime,
        windows: &ReadingWindows,
        object: &TrackedObject,
    ) -> Option<LocationFix> {
        let mut newest_ms = i64::MIN;
        let fixes: Vec<rfid::Fix> = object
            .tags
            .iter()
            .filter_map(|epc| {
                let (rssi, newest) = windows.mean_rssi(epc, runtime.readers.len())?;
                let fix = rfid::locate(&runtime.survey, &rssi, &runtime.params).ok()?;
                newest_ms = newest_ms.max(newest);
                Some(fix)
            })
            .collect();
        let fix = rfid::mean_fix(&fixes)?;
        Some(LocationFix {
            x: fix.x,
            y: fix.y,
            z: fix.z,
            error_m: fix.error_m,
            source: FixSource::Rfid,
            timestamp_ms: newest_ms,
        })
    }

    /// Applies the location-state rule to a new fix; when it wins, persists and publishes it.
    /// Returns whether the object's location changed.
    pub async fn offer(
        &self,
        runtime: &SiteRuntime,
        object_id: i64,
        fix: LocationFix,
        origin: FixOrigin,
    ) -> Result<bool, StoreError> {
        let delta_m = runtime.delta_m_or_default();
        {
            let mut locations = lock(&self.locations);
            let current = locations.get(&object_id).map(|(fix, _)| fix);
            if !location_state::replaces(current, &fix, delta_m) {
                return Ok(false);
            }
            locations.insert(object_id, (fix, origin));
        }
        let timestamp = millis_to_datetime(fix.timestamp_ms);
        self.store
            .save_location(&StoredLocation {
                object_id,
                x: fix.x,
                y: fix.y,
                z: fix.z,
                error_m: fix.error_m,
                source: fix.source,
                timestamp,
                frame_id: origin.frame_id,
                camera_id: origin.camera_id,
            })
            .await?;
        let name = runtime
            .objects
            .get(&object_id)
            .map_or("", |o| o.name.as_str());
        let event = LocationEvent {
            kind: "location",
            object_id,
            name,
            position: fix.position(),
            error_m: fix.error_m,
            source: fix.source,
            timestamp,
            frame_id: origin.frame_id,
        };
        self.events
            .publish(runtime.site.id, vec![object_id], &event);
        Ok(true)
    }

    /// The newest RFID estimate of the object.
    pub fn latest_rfid_fix(&self, object_id: i64) -> Option<LocationFix> {
        lock(&self.rfid_fixes).get(&object_id).copied()
    }

    /// The object's current location as the tracker holds it.
    pub fn location(&self, object_id: i64) -> Option<(LocationFix, FixOrigin)> {
        lock(&self.locations).get(&object_id).copied()
    }

    /// The site's live state, created or reset to match the runtime's readers and window.
    fn live_site<'a>(
        live: &'a mut HashMap<i64, LiveSite>,
        runtime: &SiteRuntime,
    ) -> &'a mut LiveSite {
        let reader_ids: Vec<i64> = runtime.readers.iter().map(|r| r.id).collect();
        let window_ms = runtime.site.window_ms;
        let site = live.entry(runtime.site.id).or_insert_with(|| LiveSite {
            reader_ids: reader_ids.clone(),
            window_ms,
            windows: ReadingWindows::new(window_ms),
            captures: Vec::new(),
        });
        if site.reader_ids != reader_ids || site.window_ms != window_ms {
            // Window vectors are indexed by reader position, which a reader change shifts.
            site.reader_ids = reader_ids;
            site.window_ms = window_ms;
            site.windows = ReadingWindows::new(window_ms);
        }
        site
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn location_events_serialise_flat_in_field_order() {
        let event = LocationEvent {
            kind: "location",
            object_id: 7,
            name: "guitar",
            position: Position::new(1.5, 2.0, 0.25),
            error_m: 0.1,
            source: FixSource::Depth,
            timestamp: millis_to_datetime(0),
            frame_id: Some(3),
        };
        assert_eq!(
            serde_json::to_string(&event).unwrap(),
            r#"{"type":"location","object_id":7,"name":"guitar","x":1.5,"y":2.0,"z":0.25,"error_m":0.1,"source":"depth","timestamp":"1970-01-01T00:00:00Z","frame_id":3}"#
        );
    }
}
