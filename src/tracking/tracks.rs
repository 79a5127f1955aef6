//! Each object's live track, and the site clock its answers are dated by.
//!
//! The tracker itself (`fusion::tracker`) is plain data over the readings' own timestamps; this
//! file lays an object's tags and readers out as its channels, supplies the site's locator, and
//! remembers what was last published so an unchanged answer is not sent again.

use std::time::Instant;

use super::SiteRuntime;
use crate::fusion::tracker::{
    Estimate, MotionState, ObjectTracker, TagRead, TrackedLocation, TrackerParams,
};
use crate::fusion::{FixSource, LocationFix};
use crate::rfid;

/// A published answer is sent again only when it moved this far, m: a tenth of a depth fix's
/// typical error, so a still object's stream stays quiet.
pub const REPUBLISH_MOVE_M: f64 = 0.01;
/// ...or when its claimed error changed by this fraction.
pub const REPUBLISH_ERROR_RATIO: f64 = 0.1;

/// A site's clock: the newest reading timestamp seen, advanced by the real time since it was
/// seen. Replayed data therefore ages as live data does, and a silent site still ages.
#[derive(Debug, Clone, Copy)]
pub struct SiteClock {
    newest_ms: i64,
    seen_at: Instant,
}

impl SiteClock {
    pub fn new(newest_ms: i64) -> Self {
        Self {
            newest_ms,
            seen_at: Instant::now(),
        }
    }

    /// Moves the clock to `timestamp_ms` when that is ahead of it.
    pub fn advance(&mut self, timestamp_ms: i64) {
        if timestamp_ms > self.now_ms() {
            *self = Self::new(timestamp_ms);
        }
    }

    pub fn now_ms(&self) -> i64 {
        let elapsed = i64::try_from(self.seen_at.elapsed().as_millis()).unwrap_or(i64::MAX);
        self.newest_ms.saturating_add(elapsed)
    }
}

/// What the service last said about an object, with where its vision fix came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Answer {
    pub location: TrackedLocation,
    pub frame_id: Option<i64>,
    pub camera_id: Option<i64>,
}

impl Answer {
    pub fn fix(&self) -> LocationFix {
        let e = self.location.estimate;
        LocationFix {
            x: e.x,
            y: e.y,
            z: e.z,
            error_m: e.error_m,
            source: self.location.source,
            timestamp_ms: self.location.timestamp_ms,
        }
    }

    /// Whether `next` says something this answer does not.
    pub fn differs_from(&self, next: &Answer) -> bool {
        let (a, b) = (self.location, next.location);
        let moved = (a.estimate.x - b.estimate.x).hypot(a.estimate.y - b.estimate.y);
        let error_change = (a.estimate.error_m - b.estimate.error_m).abs();
        moved > REPUBLISH_MOVE_M
            || error_change > REPUBLISH_ERROR_RATIO * a.estimate.error_m
            || a.source != b.source
            || a.state != b.state
            || self.frame_id != next.frame_id
    }
}

/// One object's track: its tracker over (tag, reader) channels, in the order the runtime lists
/// the object's tags and the site's readers.
#[derive(Debug, Clone)]
pub struct ObjectTrack {
    pub site_id: i64,
    tags: Vec<String>,
    readers: usize,
    pub tracker: ObjectTracker,
    /// The frame and camera of the newest vision fix taken.
    vision_origin: (Option<i64>, Option<i64>),
    pub published: Option<Answer>,
}

impl ObjectTrack {
    pub fn new(site_id: i64, tags: Vec<String>, readers: usize, params: TrackerParams) -> Self {
        Self {
            site_id,
            tracker: ObjectTracker::new(tags.len() * readers, params),
            tags,
            readers,
            vision_origin: (None, None),
            published: None,
        }
    }

    /// Whether the track was laid out for these tags, this many readers and these parameters.
    pub fn fits(&self, tags: &[String], readers: usize, params: &TrackerParams) -> bool {
        self.tags == tags && self.readers == readers && self.tracker.params() == params
    }

    /// The channel of a read of `epc` by reader `reader`, if the object has that tag.
    pub fn channel(&self, epc: &str, reader: usize) -> Option<usize> {
        let tag = self.tags.iter().position(|t| t == epc)?;
        (reader < self.readers).then_some(tag * self.readers + reader)
    }

    pub fn observe(&mut self, reads: &[TagRead], runtime: &SiteRuntime) -> usize {
        let readers = self.readers;
        self.tracker
            .observe(reads, &|rssi: &[f64]| locate_tags(runtime, rssi, readers))
    }

    pub fn note_vision_origin(&mut self, frame_id: Option<i64>, camera_id: Option<i64>) {
        self.vision_origin = (frame_id, camera_id);
    }

    /// The track's answer as of `now_ms`.
    pub fn answer(&self, now_ms: i64) -> Option<Answer> {
        let location = self.tracker.location(now_ms)?;
        let (frame_id, camera_id) = if location.source.is_vision() {
            self.vision_origin
        } else {
            (None, None)
        };
        Some(Answer {
            location,
            frame_id,
            camera_id,
        })
    }
}

/// The mean of the fixes of every tag heard in `rssi` (one run of `readers` values per tag,
/// NaN where not heard): the paper's rule for an object with several tags.
fn locate_tags(runtime: &SiteRuntime, rssi: &[f64], readers: usize) -> Option<Estimate> {
    let fixes: Vec<rfid::Fix> = rssi
        .chunks(readers.max(1))
        .filter(|tag| tag.iter().any(|v| v.is_finite()))
        .filter_map(|tag| {
            let rssi: Vec<f32> = tag.iter().map(|&v| v as f32).collect();
            runtime.locate(&rssi)
        })
        .collect();
    let fix = rfid::mean_fix(&fixes)?;
    Some(Estimate {
        x: fix.x,
        y: fix.y,
        z: fix.z,
        error_m: fix.error_m * runtime.error_scale(),
    })
}

/// An answer restored from the store after a restart: its age is all the tracker knows.
pub fn restored_answer(
    fix: &LocationFix,
    frame_id: Option<i64>,
    camera_id: Option<i64>,
    now_ms: i64,
    params: &TrackerParams,
) -> Answer {
    let estimate = Estimate {
        x: fix.x,
        y: fix.y,
        z: fix.z,
        error_m: fix.error_m,
    };
    let identity = if fix.source == FixSource::Rfid {
        1.0
    } else {
        params.min_vision_probability
    };
    Answer {
        location: TrackedLocation {
            estimate,
            source: fix.source,
            state: MotionState::Unknown,
            since_ms: fix.timestamp_ms,
            timestamp_ms: fix.timestamp_ms,
            confidence: crate::fusion::tracker::confidence(
                fix.error_m,
                now_ms - fix.timestamp_ms,
                identity,
                params,
            ),
        },
        frame_id,
        camera_id,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_site_clock_only_moves_forward() {
        let mut clock = SiteClock::new(10_000);
        clock.advance(5_000);
        assert!(clock.now_ms() >= 10_000);
        clock.advance(20_000);
        assert!(clock.now_ms() >= 20_000 && clock.now_ms() < 21_000);
    }

    #[test]
    fn channels_lay_tags_out_by_reader() {
        let track = ObjectTrack::new(
            1,
            vec!["AA".into(), "BB".into()],
            3,
            TrackerParams::default(),
        );
        assert_eq!(track.channel("AA", 0), Some(0));
        assert_eq!(track.channel("BB", 2), Some(5));
        assert_eq!(track.channel("BB", 3), None);
        assert_eq!(track.channel("CC", 0), None);
    }

    #[test]
    fn a_restored_answer_fades_with_its_age() {
        let fix = LocationFix {
            x: 1.0,
            y: 2.0,
            z: 0.0,
            error_m: 0.3,
            source: FixSource::Depth,
            timestamp_ms: 0,
        };
        let params = TrackerParams::default();
        let fresh = restored_answer(&fix, Some(4), Some(2), 0, &params);
        let old = restored_answer(&fix, Some(4), Some(2), 3_600_000, &params);
        assert_eq!(fresh.location.state, MotionState::Unknown);
        assert!(fresh.location.confidence > old.location.confidence);
        assert!((0.0..=1.0).contains(&old.location.confidence));
    }
}
