//! Per-tag reading windows: the live RSSI vector of a tag is each reader's mean over the last
//! `window_ms` of that tag's own reading timestamps, so a recorded session replays identically
//! (docs/ARCHITECTURE.md).

use std::collections::{BTreeMap, HashMap, VecDeque};

use serde::Serialize;

/// Most readings kept per (tag, reader). Real readers manage about 130 reads/s in total, so a
/// 1 s window never comes near it; it bounds memory when a client sends many readings with one
/// timestamp (a replay, a clock stuck at zero), which time-based pruning cannot.
pub const MAX_READINGS_PER_READER: usize = 2048;

/// Most tags one site's windows hold. Only tags that objects carry are windowed, so a real site
/// stays far below it; past it the tag heard least recently is dropped for the new one.
pub const MAX_TAGS: usize = 10_000;
/// Most readers a tag's window keeps, whatever reader indexes a caller passes.
pub const MAX_READERS: usize = 256;
/// Most readings one site's windows hold in all (16 bytes each: 16 MB). Past it the tag heard
/// least recently is dropped, so neither many tags nor many readers per tag exhaust memory.
pub const MAX_KEPT_READINGS: usize = 1_000_000;

/// One reading of a tag, as kept in a window.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Reading {
    pub reader: usize,
    pub rssi_dbm: f64,
    pub timestamp_ms: i64,
}

/// A tag's readings over a capture interval, averaged per reader: the makings of a fingerprint.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaptureSummary {
    /// Mean per reader; NaN = not heard in the interval.
    pub rssi_dbm: Vec<f32>,
    /// Population standard deviation per reader; NaN = not heard.
    pub rssi_std_db: Vec<f32>,
    /// Readings per reader.
    pub samples: Vec<usize>,
    /// All readings in the interval (of readers below the requested count).
    pub reads: usize,
}

#[derive(Clone, Debug, Default)]
struct TagReadings {
    newest_ms: i64,
    /// Per reader index, (timestamp_ms, rssi_dbm) in timestamp order.
    by_reader: BTreeMap<usize, VecDeque<(i64, f64)>>,
}

/// Recent readings per (tag EPC, reader index). Memory stays bounded: a push drops that reader's
/// readings older than `retention_ms` before the tag's newest one, so each (tag, reader) holds at
/// most `retention_ms` of readings, and the caps below bound the tags and readers.
#[derive(Clone, Debug)]
pub struct ReadingWindows {
    window_ms: i64,
    retention_ms: i64,
    tags: HashMap<String, TagReadings>,
    /// Readings held over all tags and readers, against `MAX_KEPT_READINGS`.
    kept: usize,
}

impl ReadingWindows {
    /// Keeps just what the window needs.
    pub fn new(window_ms: i64) -> Self {
        Self::with_retention(window_ms, window_ms)
    }

    /// Keeps `retention_ms` (at least `window_ms`) of history per tag, for survey captures longer
    /// than the locate window: a capture over [start, end] must be read before the tag's newest
    /// reading passes start + retention_ms.
    pub fn with_retention(window_ms: i64, retention_ms: i64) -> Self {
        let window_ms = window_ms.max(0);
        ReadingWindows {
            window_ms,
            retention_ms: retention_ms.max(window_ms),
            tags: HashMap::new(),
            kept: 0,
        }
    }

    /// Number of tags with readings kept.
    pub fn len(&self) -> usize {
        self.tags.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tags.is_empty()
    }

    /// Readings kept over every tag and reader.
    pub fn kept_readings(&self) -> usize {
        self.kept
    }

    /// Drops the tag heard least recently; false if there is none.
    fn evict_stalest(&mut self) -> bool {
        let Some(stalest) = self
            .tags
            .iter()
            .min_by_key(|(_, t)| t.newest_ms)
            .map(|(epc, _)| epc.clone())
        else {
            return false;
        };
        if let Some(tag) = self.tags.remove(&stalest) {
            self.kept -= tag.by_reader.values().map(VecDeque::len).sum::<usize>();
        }
        true
    }

    /// Adds a reading; timestamps may arrive out of order. Returns false if it was dropped: older
    /// than the tag's retained history, or not a finite RSSI.
    pub fn push(&mut self, epc: &str, reader: usize, rssi_dbm: f64, timestamp_ms: i64) -> bool {
        if !rssi_dbm.is_finite() || reader >= MAX_READERS {
            return false;
        }
        if !self.tags.contains_key(epc) {
            while self.tags.len() >= MAX_TAGS && self.evict_stalest() {}
        }
        while self.kept >= MAX_KEPT_READINGS && self.evict_stalest() {}
        let tag = match self.tags.get_mut(epc) {
            Some(tag) => tag,
            None => self.tags.entry(epc.to_owned()).or_insert(TagReadings {
                newest_ms: timestamp_ms,
                by_reader: BTreeMap::new(),
            }),
        };
        if timestamp_ms < tag.newest_ms.saturating_sub(self.retention_ms) {
            return false;
        }
        tag.newest_ms = tag.newest_ms.max(timestamp_ms);
        let horizon_ms = tag.newest_ms.saturating_sub(self.retention_ms);
        let readings = tag.by_reader.entry(reader).or_default();
        match readings.back() {
            Some(&(last_ms, _)) if last_ms > timestamp_ms => {
                let at = readings.partition_point(|&(t, _)| t <= timestamp_ms);
                readings.insert(at, (timestamp_ms, rssi_dbm));
            }
            _ => readings.push_back((timestamp_ms, rssi_dbm)),
        }
        self.kept += 1;
        while readings.front().is_some_and(|&(t, _)| t < horizon_ms)
            || readings.len() > MAX_READINGS_PER_READER
        {
            readings.pop_front();
            self.kept -= 1;
        }
        true
    }

    /// The tag's live RSSI vector for readers 0..n_readers: per reader, the mean over
    /// [newest - window_ms, newest] (both ends included), where newest is the tag's newest reading
    /// from any reader; NaN = not heard in the window. None if the tag has no such reading.
    pub fn mean_rssi(&self, epc: &str, n_readers: usize) -> Option<(Vec<f32>, i64)> {
        let tag = self.tags.get(epc)?;
        let summary = summarize(
            tag,
            n_readers,
            tag.newest_ms.saturating_sub(self.window_ms),
            tag.newest_ms,
        )?;
        Some((summary.rssi_dbm, tag.newest_ms))
    }

    /// The tag's readings with timestamps in [start_ms, end_ms], by time then reader.
    pub fn readings_between(&self, epc: &str, start_ms: i64, end_ms: i64) -> Vec<Reading> {
        let Some(tag) = self.tags.get(epc) else {
            return Vec::new();
        };
        let mut readings: Vec<Reading> = tag
            .by_reader
            .iter()
            .flat_map(|(&reader, kept)| {
                in_range(kept, start_ms, end_ms).map(move |&(timestamp_ms, rssi_dbm)| Reading {
                    reader,
                    rssi_dbm,
                    timestamp_ms,
                })
            })
            .collect();
        readings.sort_by_key(|r| (r.timestamp_ms, r.reader));
        readings
    }

    /// Per-reader statistics of the tag's readings in [start_ms, end_ms], for a survey capture.
    /// None if no reader below `n_readers` heard the tag then.
    pub fn capture(
        &self,
        epc: &str,
        n_readers: usize,
        start_ms: i64,
        end_ms: i64,
    ) -> Option<CaptureSummary> {
        summarize(self.tags.get(epc)?, n_readers, start_ms, end_ms)
    }
}

/// The readings of one reader with timestamps in [start_ms, end_ms].
fn in_range(
    readings: &VecDeque<(i64, f64)>,
    start_ms: i64,
    end_ms: i64,
) -> impl Iterator<Item = &(i64, f64)> {
    let first = readings.partition_point(|&(t, _)| t < start_ms);
    readings
        .range(first..)
        .take_while(move |&&(t, _)| t <= end_ms)
}

fn summarize(
    tag: &TagReadings,
    n_readers: usize,
    start_ms: i64,
    end_ms: i64,
) -> Option<CaptureSummary> {
    let mut summary = CaptureSummary {
        rssi_dbm: vec![f32::NAN; n_readers],
        rssi_std_db: vec![f32::NAN; n_readers],
        samples: vec![0; n_readers],
        reads: 0,
    };
    for (&reader, readings) in tag.by_reader.range(..n_readers) {
        let (count, sum, sum_sq) = in_range(readings, start_ms, end_ms)
            .fold((0usize, 0.0f64, 0.0f64), |(n, s, s2), &(_, v)| {
                (n + 1, s + v, s2 + v * v)
            });
        if count == 0 {
            continue;
        }
        let mean = sum / count as f64;
        let variance = (sum_sq / count as f64 - mean * mean).max(0.0);
        summary.rssi_dbm[reader] = mean as f32;
        summary.rssi_std_db[reader] = variance.sqrt() as f32;
        summary.samples[reader] = count;
        summary.reads += count;
    }
    (summary.reads > 0).then_some(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tags_beyond_the_cap_push_out_the_stalest() {
        let mut windows = ReadingWindows::new(1000);
        for i in 0..MAX_TAGS {
            assert!(windows.push(&format!("{i:024X}"), 0, -50.0, i as i64));
        }
        assert_eq!(windows.len(), MAX_TAGS);
        assert!(windows.push("NEW", 0, -50.0, MAX_TAGS as i64));
        assert_eq!(windows.len(), MAX_TAGS);
        assert!(
            windows.mean_rssi(&format!("{:024X}", 0), 1).is_none(),
            "the stalest went"
        );
        assert!(windows.mean_rssi("NEW", 1).is_some());
        assert!(windows.mean_rssi(&format!("{:024X}", 1), 1).is_some());
        assert_eq!(windows.kept_readings(), MAX_TAGS);
    }

    #[test]
    fn reader_indexes_beyond_the_cap_are_refused() {
        let mut windows = ReadingWindows::new(1000);
        assert!(!windows.push("A", MAX_READERS, -50.0, 0));
        assert!(windows.push("A", MAX_READERS - 1, -50.0, 0));
    }

    #[test]
    fn readings_with_one_timestamp_stay_bounded() {
        let mut windows = ReadingWindows::new(1000);
        for i in 0..(3 * MAX_READINGS_PER_READER) {
            windows.push("E1", 0, -50.0 - (i % 2) as f64, 42);
        }
        assert_eq!(
            windows.readings_between("E1", 0, 100).len(),
            MAX_READINGS_PER_READER
        );
    }

    const EPC: &str = "300833b2ddd9014000000001";

    fn is_nan_or(v: f32, expected: Option<f32>) -> bool {
        match expected {
            None => v.is_nan(),
            Some(e) => (v - e).abs() < 1e-6,
        }
    }

    #[test]
    fn mean_over_the_window_by_hand() {
        // (pushes, expected per reader, expected newest): a 1000 ms window.
        type Case = (&'static [(usize, f64, i64)], [Option<f32>; 3], i64);
        let cases: [Case; 5] = [
            // Two reads of reader 0 and one of reader 2: means -50 and -70, reader 1 unheard.
            (
                &[(0, -48.0, 100), (0, -52.0, 600), (2, -70.0, 900)],
                [Some(-50.0), None, Some(-70.0)],
                900,
            ),
            // Window edges: newest 2000 -> [1000, 2000]; the read at exactly 1000 counts, 999 not.
            (
                &[(0, -40.0, 999), (1, -60.0, 1000), (0, -50.0, 2000)],
                [Some(-50.0), Some(-60.0), None],
                2000,
            ),
            // Out of order: the late-arriving read at 500 is inside [0, 1000] and averaged in.
            (
                &[(0, -40.0, 1000), (0, -60.0, 500), (1, -70.0, 800)],
                [Some(-50.0), Some(-70.0), None],
                1000,
            ),
            // Newest comes from another reader: reader 0's read at 100 is outside [1500, 2500].
            (
                &[(0, -40.0, 100), (1, -60.0, 2500)],
                [None, Some(-60.0), None],
                2500,
            ),
            // Reader 5 is beyond the 3 readers asked for and is ignored.
            (
                &[(5, -40.0, 100), (1, -66.0, 100)],
                [None, Some(-66.0), None],
                100,
            ),
        ];
        for (pushes, expected, newest) in cases {
            let mut windows = ReadingWindows::new(1000);
            for &(reader, rssi, t) in pushes {
                assert!(windows.push(EPC, reader, rssi, t));
            }
            let (rssi, got_newest) = windows.mean_rssi(EPC, 3).unwrap();
            assert_eq!(got_newest, newest, "{pushes:?}");
            assert!(
                rssi.iter().zip(expected).all(|(&v, e)| is_nan_or(v, e)),
                "{pushes:?}: {rssi:?}"
            );
        }
    }

    #[test]
    fn tags_are_independent_and_unknown_tags_have_no_window() {
        let mut windows = ReadingWindows::new(1000);
        windows.push("a", 0, -40.0, 10_000);
        windows.push("b", 0, -60.0, 0);
        // Tag b's window is its own [-1000, 0], not tag a's.
        assert_eq!(windows.mean_rssi("b", 1).unwrap(), (vec![-60.0], 0));
        assert_eq!(windows.mean_rssi("c", 1), None);
        // Only a reader beyond n_readers heard tag a.
        assert_eq!(windows.mean_rssi("a", 0), None);
    }

    #[test]
    fn old_readings_are_pruned_and_late_ones_dropped() {
        let mut windows = ReadingWindows::new(1000);
        for t in (0..10_000).step_by(100) {
            assert!(windows.push(EPC, 0, -50.0, t));
        }
        // Newest 9900: retention 1000 keeps [8900, 9900], 11 readings.
        assert_eq!(windows.readings_between(EPC, i64::MIN, i64::MAX).len(), 11);
        // A reading older than the horizon is refused; one at the horizon is kept.
        assert!(!windows.push(EPC, 0, -50.0, 8899));
        assert!(windows.push(EPC, 1, -50.0, 8900));
        assert!(!windows.push(EPC, 0, f64::NAN, 9950));
    }

    #[test]
    fn capture_summarises_an_interval() {
        let mut windows = ReadingWindows::with_retention(1000, 5000);
        // Reader 0: -50 and -54 inside [1000, 3000] (mean -52, population std 2); reader 1 once
        // at -70; the reads at 500 and 3001 fall outside.
        for &(reader, rssi, t) in &[
            (0, -10.0, 500),
            (0, -50.0, 1000),
            (1, -70.0, 2000),
            (0, -54.0, 3000),
            (0, -10.0, 3001),
        ] {
            windows.push(EPC, reader, rssi, t);
        }
        let summary = windows.capture(EPC, 3, 1000, 3000).unwrap();
        assert_eq!(summary.samples, vec![2, 1, 0]);
        assert_eq!(summary.reads, 3);
        assert!(
            is_nan_or(summary.rssi_dbm[0], Some(-52.0))
                && is_nan_or(summary.rssi_std_db[0], Some(2.0))
        );
        assert!(
            is_nan_or(summary.rssi_dbm[1], Some(-70.0))
                && is_nan_or(summary.rssi_std_db[1], Some(0.0))
        );
        assert!(summary.rssi_dbm[2].is_nan() && summary.rssi_std_db[2].is_nan());
        assert_eq!(windows.capture(EPC, 3, 4000, 5000), None);
        let readers: Vec<(usize, i64)> = windows
            .readings_between(EPC, 1000, 3000)
            .iter()
            .map(|r| (r.reader, r.timestamp_ms))
            .collect();
        assert_eq!(readers, vec![(0, 1000), (1, 2000), (0, 3000)]);
    }
}
