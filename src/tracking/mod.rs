//! Live object tracking: readings into per-site windows, RFID fixes, survey captures, and each
//! object's location state, persisted and published as events.
//!
//! This is the imperative shell around `rfid` and `fusion::tracker`: it owns the locks, the
//! store and the event bus, and keeps the math in the core.

mod capture;
pub mod checks;
pub mod devices;
pub mod llrp;
pub mod pool;
mod runtime;
mod sink;
pub mod teaching;
mod tracks;
pub mod vision;

use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex, MutexGuard};

use chrono::{DateTime, TimeZone, Utc};
use serde::Serialize;

use crate::events::{EventBus, EventKey};
use crate::fusion::tracker::{MotionState, TagRead, TrackerParams, VisionFix};
use crate::fusion::{FixSource, LocationFix};
use crate::geometry::Position;
use crate::rfid::{DriftEstimator, ReaderOffset};
use crate::store::{Store, StoreError, StoredLocation};

pub use capture::{
    ABANDONED, CaptureOutcome, MAX_CAPTURE_MS, fail_abandoned_captures, is_abandoned,
};
pub use runtime::{SiteRuntime, TrackedObject, build_survey};
pub use sink::ReadingsSink;
pub use tracks::Answer;

use capture::ActiveCapture;
use tracks::{ObjectTrack, SiteClock};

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
    /// The reader's Doppler estimate, where it sends one (Impinj extensions): motion evidence.
    pub doppler_hz: Option<f64>,
    /// The RF channel and backscatter phase, where the reader sends them. Checked and carried
    /// this far; nothing downstream uses them yet (the tracker's motion test uses Doppler).
    pub channel_index: Option<u16>,
    pub phase_rad: Option<f64>,
}

/// What became of a batch of readings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IngestSummary {
    /// Readings of known tags that their object's track used.
    pub accepted: usize,
    /// Readings of tags that belong to no object: counted, and recorded only by a capture.
    pub unknown_epc: usize,
    /// Readings not used: dated too far in the future, late for a moving track's window, or
    /// without a finite RSSI.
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
    pub state: MotionState,
    /// When the object's current state began: for a still object, when it last stopped.
    pub since: DateTime<Utc>,
    /// The probability that the object is within a metre of (x, y).
    pub confidence: f64,
    pub timestamp: DateTime<Utc>,
    /// The floor plan's zone that holds the fix; null without one.
    pub zone: Option<&'a str>,
    /// The nearest landmark within 1.5 m; null without one.
    pub near: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_id: Option<i64>,
}

/// Where a fix came from, beyond its source: the frame and camera of a vision fix.
#[derive(Debug, Clone, Copy, Default)]
pub struct FixOrigin {
    pub frame_id: Option<i64>,
    pub camera_id: Option<i64>,
}

/// The live state of one site: its captures, its clock and its readers' drift.
struct LiveSite {
    captures: Vec<ActiveCapture>,
    clock: SiteClock,
    drift: DriftEstimator,
}

impl LiveSite {
    /// Until a reading or frame sets it, the site's clock reads the server's.
    fn new(reader_count: usize) -> Self {
        Self {
            captures: Vec::new(),
            clock: SiteClock::new(Utc::now().timestamp_millis()),
            drift: DriftEstimator::new(reader_count),
        }
    }
}

/// An object's location as stored before a restart: served until a live track answers.
#[derive(Debug, Clone, Copy)]
struct Restored {
    site_id: i64,
    fix: LocationFix,
    origin: FixOrigin,
}

/// What is known of every object: live tracks, and stored answers not yet replaced by one.
#[derive(Default)]
struct Known {
    tracks: HashMap<i64, ObjectTrack>,
    restored: HashMap<i64, Restored>,
}

pub struct Tracker {
    store: Store,
    events: EventBus,
    params: TrackerParams,
    runtimes: Mutex<HashMap<i64, Arc<SiteRuntime>>>,
    live: Mutex<HashMap<i64, LiveSite>>,
    objects: Mutex<Known>,
    /// Sites whose runtime was invalidated by this instance.
    invalidated: tokio::sync::broadcast::Sender<i64>,
}

/// Invalidations a listener may fall behind by; one that lags has missed some and should drop
/// every snapshot.
pub const INVALIDATION_CAPACITY: usize = 256;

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
        let mut restored = HashMap::new();
        for site in store.list_sites().await? {
            restored.extend(Self::stored_answers(&store, site.id).await?);
        }
        Ok(Self {
            store,
            events,
            params: TrackerParams::default(),
            runtimes: Mutex::default(),
            live: Mutex::default(),
            objects: Mutex::new(Known {
                tracks: HashMap::new(),
                restored,
            }),
            invalidated: tokio::sync::broadcast::channel(INVALIDATION_CAPACITY).0,
        })
    }

    /// The site's stored locations, as answers to serve until live tracks replace them.
    async fn stored_answers(
        store: &Store,
        site_id: i64,
    ) -> Result<Vec<(i64, Restored)>, StoreError> {
        let now_ms = Utc::now().timestamp_millis();
        let mut restored = Vec::new();
        for stored in store.site_locations(site_id).await? {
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
            restored.push((
                stored.object_id,
                Restored {
                    site_id,
                    fix,
                    origin,
                },
            ));
        }
        Ok(restored)
    }

    /// Starts the site over from the store: its live tracks are dropped and its stored
    /// locations served until new ones come. For an instance of a cluster that takes a site
    /// over (its tracks, if any, are from an earlier ownership) or hands it on.
    pub async fn reload_site(&self, site_id: i64) -> Result<(), StoreError> {
        let stored = Self::stored_answers(&self.store, site_id).await?;
        self.invalidate_here(site_id);
        let mut objects = lock(&self.objects);
        objects.tracks.retain(|_, track| track.site_id != site_id);
        objects.restored.retain(|_, known| known.site_id != site_id);
        objects.restored.extend(stored);
        Ok(())
    }

    /// Serves a location another instance of the cluster found (the site's owner), in place
    /// of anything this instance knew of the object.
    pub fn adopt_remote(
        &self,
        site_id: i64,
        object_id: i64,
        fix: LocationFix,
        frame_id: Option<i64>,
    ) {
        let mut objects = lock(&self.objects);
        objects.tracks.remove(&object_id);
        objects.restored.insert(
            object_id,
            Restored {
                site_id,
                fix,
                origin: FixOrigin {
                    frame_id,
                    camera_id: None,
                },
            },
        );
    }

    /// Sites whose snapshot was dropped here from now on, for a cluster to tell the others.
    pub fn invalidations(&self) -> tokio::sync::broadcast::Receiver<i64> {
        self.invalidated.subscribe()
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
        // The survey's leave-one-out calibrates every RFID fix: run it here, off the async
        // threads, rather than under the tracker's lock on the first reading.
        let warm = runtime.clone();
        if let Err(error) = tokio::task::spawn_blocking(move || warm.error_scale()).await {
            tracing::error!(%error, site = site_id, "the survey's leave-one-out failed");
        }
        lock(&self.runtimes).insert(site_id, runtime.clone());
        Ok(Some(runtime))
    }

    /// Drops the cached runtime after the site, its readers, fingerprints or objects changed,
    /// and says so to whoever listens (the other instances of a cluster).
    pub fn invalidate(&self, site_id: i64) {
        self.invalidate_here(site_id);
        // Fails only without listeners: nobody to tell.
        let _ = self.invalidated.send(site_id);
    }

    /// Drops the cached runtime without telling anyone: another instance changed the site.
    pub fn invalidate_here(&self, site_id: i64) {
        lock(&self.runtimes).remove(&site_id);
    }

    /// Drops every cached runtime without telling anyone: some change elsewhere was missed.
    pub fn invalidate_all_here(&self) {
        lock(&self.runtimes).clear();
    }

    /// Forgets everything live about a deleted site.
    pub fn forget_site(&self, site_id: i64, object_ids: &[i64]) {
        self.invalidate(site_id);
        lock(&self.live).remove(&site_id);
        let mut objects = lock(&self.objects);
        for id in object_ids {
            objects.tracks.remove(id);
            objects.restored.remove(id);
        }
    }

    pub fn forget_object(&self, site_id: i64, object_id: i64) {
        self.invalidate(site_id);
        let mut objects = lock(&self.objects);
        objects.tracks.remove(&object_id);
        objects.restored.remove(&object_id);
    }

    /// Adds readings to the site's captures and to the tracks of the objects whose tags were
    /// heard, then publishes every answer that changed.
    pub async fn ingest(
        &self,
        runtime: &SiteRuntime,
        readings: &[LiveReading],
    ) -> Result<IngestSummary, StoreError> {
        let mut summary = IngestSummary::default();
        let now_ms = Utc::now().timestamp_millis();
        let mut reads: BTreeMap<i64, Vec<(&str, usize, TagRead)>> = BTreeMap::new();
        let site_now_ms = {
            let mut live = lock(&self.live);
            let site = Self::live_site(&mut live, runtime);
            for reading in readings {
                if is_future_dated(reading.timestamp_ms, now_ms) {
                    summary.dropped += 1;
                    continue;
                }
                site.clock.advance(reading.timestamp_ms);
                for capture in site.captures.iter_mut().filter(|c| c.epc == reading.epc) {
                    capture.record(
                        runtime.readers[reading.reader].name.clone(),
                        reading.rssi_dbm,
                    );
                }
                if let Some(expected) = runtime.reference_rssi(&reading.epc, reading.reader) {
                    site.drift
                        .observe(reading.reader, reading.rssi_dbm, expected);
                }
                let Some(object_id) = runtime.owner_of(&reading.epc) else {
                    // An unknown tag is never located, so its readings are counted but not
                    // kept (captures keep their own): new EPCs must not grow memory.
                    summary.unknown_epc += 1;
                    continue;
                };
                let read = TagRead {
                    channel: 0,
                    rssi_dbm: site.drift.correct(reading.reader, reading.rssi_dbm),
                    timestamp_ms: reading.timestamp_ms,
                    doppler_hz: reading.doppler_hz,
                };
                reads
                    .entry(object_id)
                    .or_default()
                    .push((&reading.epc, reading.reader, read));
            }
            site.clock.now_ms()
        };
        let mut changed = Vec::new();
        {
            let mut objects = lock(&self.objects);
            for (object_id, object_reads) in reads {
                let track = self.track(&mut objects, runtime, object_id);
                let batch: Vec<TagRead> = object_reads
                    .iter()
                    .filter_map(|&(epc, reader, read)| {
                        let channel = track.channel(epc, reader)?;
                        Some(TagRead { channel, ..read })
                    })
                    .collect();
                let used = track.observe(&batch, runtime);
                summary.accepted += used;
                summary.dropped += object_reads.len() - used;
                if let Some(answer) = Self::take_news(track, site_now_ms) {
                    changed.push((object_id, answer));
                }
            }
        }
        for (object_id, answer) in changed {
            self.publish(runtime, object_id, &answer).await?;
        }
        Ok(summary)
    }

    /// Folds a camera's fix of an object into its track; publishes the answer if it changed.
    /// Returns whether it did.
    pub async fn offer_vision(
        &self,
        runtime: &SiteRuntime,
        object_id: i64,
        fix: LocationFix,
        probability: f64,
        origin: FixOrigin,
    ) -> Result<bool, StoreError> {
        let site_now_ms = {
            let mut live = lock(&self.live);
            let site = Self::live_site(&mut live, runtime);
            site.clock.advance(fix.timestamp_ms);
            site.clock.now_ms()
        };
        let news = {
            let mut objects = lock(&self.objects);
            let track = self.track(&mut objects, runtime, object_id);
            track.note_vision_origin(origin.frame_id, origin.camera_id);
            track.tracker.observe_vision(VisionFix {
                estimate: crate::fusion::tracker::Estimate {
                    x: fix.x,
                    y: fix.y,
                    z: fix.z,
                    error_m: fix.error_m,
                },
                source: fix.source,
                probability,
                timestamp_ms: fix.timestamp_ms,
            });
            Self::take_news(track, site_now_ms)
        };
        match news {
            Some(answer) => {
                self.publish(runtime, object_id, &answer).await?;
                Ok(true)
            }
            None => Ok(false),
        }
    }

    /// The object's track, created (or started over after its tags, the readers or the window
    /// changed). A live track replaces a restored answer.
    fn track<'a>(
        &self,
        objects: &'a mut Known,
        runtime: &SiteRuntime,
        object_id: i64,
    ) -> &'a mut ObjectTrack {
        let tags: &[String] = runtime
            .objects
            .get(&object_id)
            .map_or(&[], |o| o.tags.as_slice());
        let readers = runtime.readers.len();
        let params = TrackerParams {
            window_ms: runtime.site.window_ms,
            change_db: runtime.site.change_db.unwrap_or(self.params.change_db),
            ..self.params
        };
        objects.restored.remove(&object_id);
        let track = objects
            .tracks
            .entry(object_id)
            .or_insert_with(|| ObjectTrack::new(runtime.site.id, tags.to_vec(), readers, params));
        if !track.fits(tags, readers, &params) {
            *track = ObjectTrack::new(runtime.site.id, tags.to_vec(), readers, params);
        }
        track
    }

    /// The track's answer if it says something new, remembered as published.
    fn take_news(track: &mut ObjectTrack, now_ms: i64) -> Option<Answer> {
        let answer = track.answer(now_ms)?;
        let news = track
            .published
            .is_none_or(|published| published.differs_from(&answer));
        if news {
            track.published = Some(answer);
        }
        news.then_some(answer)
    }

    /// Persists an answer and sends it to the site's stream.
    async fn publish(
        &self,
        runtime: &SiteRuntime,
        object_id: i64,
        answer: &Answer,
    ) -> Result<(), StoreError> {
        let fix = answer.fix();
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
                frame_id: answer.frame_id,
                camera_id: answer.camera_id,
            })
            .await?;
        let name = runtime
            .objects
            .get(&object_id)
            .map_or("", |o| o.name.as_str());
        let (zone, near) = runtime.place(fix.x, fix.y);
        let event = LocationEvent {
            kind: "location",
            object_id,
            name,
            position: fix.position(),
            error_m: fix.error_m,
            source: fix.source,
            state: answer.location.state,
            since: millis_to_datetime(answer.location.since_ms),
            confidence: answer.location.confidence,
            timestamp,
            zone,
            near: near.map(|(name, _)| name),
            frame_id: answer.frame_id,
        };
        self.events.publish(
            runtime.site.id,
            EventKey::Object(object_id),
            vec![object_id],
            &event,
        );
        Ok(())
    }

    /// Objects with a live track, over every site: only objects' tags are tracked, so this is
    /// bounded by the objects in the store (for tests and measurements).
    pub fn tracked_objects(&self) -> usize {
        lock(&self.objects).tracks.len()
    }

    /// The object's RFID estimate of the moment, whatever its answer's source: where a camera
    /// should look for it.
    pub fn latest_rfid_fix(&self, object_id: i64) -> Option<LocationFix> {
        let objects = lock(&self.objects);
        let track = objects.tracks.get(&object_id)?;
        let e = track.tracker.rfid_estimate()?;
        Some(LocationFix {
            x: e.x,
            y: e.y,
            z: e.z,
            error_m: e.error_m,
            source: FixSource::Rfid,
            timestamp_ms: track.tracker.last_heard_ms()?,
        })
    }

    /// The object's current answer, dated by its site's clock, with its age in ms.
    pub fn location(&self, object_id: i64) -> Option<(Answer, i64)> {
        let objects = lock(&self.objects);
        let track = objects.tracks.get(&object_id);
        let restored = objects.restored.get(&object_id);
        let site_id = track.map(|t| t.site_id).or(restored.map(|r| r.site_id))?;
        let now_ms = lock(&self.live)
            .get(&site_id)
            .map_or_else(|| Utc::now().timestamp_millis(), |site| site.clock.now_ms());
        let answer = match (track, restored) {
            (Some(track), _) => track.answer(now_ms)?,
            (None, Some(r)) => tracks::restored_answer(
                &r.fix,
                r.origin.frame_id,
                r.origin.camera_id,
                now_ms,
                &self.params,
            ),
            (None, None) => return None,
        };
        Some((answer, (now_ms - answer.location.timestamp_ms).max(0)))
    }

    /// The site's live state, created on first use.
    fn live_site<'a>(
        live: &'a mut HashMap<i64, LiveSite>,
        runtime: &SiteRuntime,
    ) -> &'a mut LiveSite {
        let site = live
            .entry(runtime.site.id)
            .or_insert_with(|| LiveSite::new(runtime.readers.len()));
        if site.drift.reader_count() != runtime.readers.len() {
            // Readers came or went: the residuals' indices no longer name the same readers.
            site.drift = DriftEstimator::new(runtime.readers.len());
        }
        site
    }

    /// Each reader's drift as the site's reference tags measure it (empty without them).
    pub fn reader_offsets(&self, site_id: i64) -> Vec<ReaderOffset> {
        lock(&self.live)
            .get(&site_id)
            .map(|site| site.drift.offsets())
            .unwrap_or_default()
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
            state: MotionState::Stationary,
            since: millis_to_datetime(0),
            confidence: 0.5,
            timestamp: millis_to_datetime(0),
            zone: Some("living room"),
            near: None,
            frame_id: Some(3),
        };
        assert_eq!(
            serde_json::to_string(&event).unwrap(),
            r#"{"type":"location","object_id":7,"name":"guitar","x":1.5,"y":2.0,"z":0.25,"error_m":0.1,"source":"depth","state":"stationary","since":"1970-01-01T00:00:00Z","confidence":0.5,"timestamp":"1970-01-01T00:00:00Z","zone":"living room","near":null,"frame_id":3}"#
        );
    }

    async fn site_with_an_object(store: &Store) -> (i64, i64) {
        use crate::store::{NewObject, NewSite};
        let site = store
            .create_site(&NewSite {
                k: 1,
                weighting: crate::rfid::Weighting::Idw,
                missing: crate::store::MissingMode::Penalty,
                fill_from_survey: false,
                ..crate::store::test_backends::new_site("ward")
            })
            .await
            .unwrap();
        let object = store
            .create_object(
                site.id,
                &NewObject {
                    name: "cart".into(),
                    tags: vec!["E1".into()],
                    width_m: 0.4,
                    height_m: 1.0,
                    window: crate::store::Window {
                        width: 32,
                        height: 80,
                    },
                },
            )
            .await
            .unwrap();
        (site.id, object.id)
    }

    fn fix(x: f64, timestamp_ms: i64) -> LocationFix {
        LocationFix {
            x,
            y: 1.0,
            z: 0.0,
            error_m: 0.5,
            source: FixSource::Rfid,
            timestamp_ms,
        }
    }

    #[tokio::test]
    async fn remote_fixes_are_served_until_a_reload_brings_back_what_the_store_holds() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("t.db").into()).await.unwrap();
        let (site, object) = site_with_an_object(&store).await;
        let now_ms = Utc::now().timestamp_millis();
        store
            .save_location(&StoredLocation {
                object_id: object,
                x: 3.0,
                y: 1.0,
                z: 0.0,
                error_m: 0.5,
                source: FixSource::Rfid,
                timestamp: millis_to_datetime(now_ms - 1_000),
                frame_id: None,
                camera_id: None,
            })
            .await
            .unwrap();
        let tracker = Tracker::new(store.clone(), EventBus::default())
            .await
            .unwrap();
        assert_eq!(tracker.location(object).unwrap().0.fix().x, 3.0);
        tracker.adopt_remote(site, object, fix(1.5, now_ms), Some(9));
        let (answer, _) = tracker.location(object).expect("the remote fix");
        assert_eq!((answer.fix().x, answer.frame_id), (1.5, Some(9)));
        tracker.reload_site(site).await.unwrap();
        assert_eq!(tracker.location(object).unwrap().0.fix().x, 3.0);
        // Another site's reload leaves this one's answers alone.
        tracker.adopt_remote(site, object, fix(2.5, now_ms), None);
        tracker.reload_site(site + 1).await.unwrap();
        assert_eq!(tracker.location(object).unwrap().0.fix().x, 2.5);
    }

    #[tokio::test]
    async fn only_changes_made_here_are_announced() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("t.db").into()).await.unwrap();
        let tracker = Tracker::new(store, EventBus::default()).await.unwrap();
        let mut changed = tracker.invalidations();
        tracker.invalidate_here(4);
        tracker.invalidate_all_here();
        tracker.invalidate(7);
        assert_eq!(changed.try_recv(), Ok(7));
        assert!(changed.try_recv().is_err());
    }
}
