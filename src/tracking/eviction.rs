//! Eviction of silent tags from the live windows, run on a timer by the server.
//!
//! Windows run on the readings' own clock, so a replay behaves as live: a tag is dropped once
//! its site's newest reading is `EVICT_GRACE_MS` past the tag's window. A site that stops
//! hearing anything has no clock to age by, so its windows are cleared once nothing new arrived
//! for `SILENT_SITE_AFTER` of server time.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use super::{Tracker, lock};

/// How often the server runs the eviction.
pub const EVICT_EVERY: Duration = Duration::from_secs(10);
/// How long past its window a silent tag's readings stay: a minute covers a reader's reconnect.
pub const EVICT_GRACE_MS: i64 = 60_000;
/// Server time after which a site that heard nothing new loses its windows.
pub const SILENT_SITE_AFTER: Duration = Duration::from_secs(15 * 60);

/// What the eviction remembers between runs: each site's newest reading and when it changed.
#[derive(Debug, Default)]
pub struct Evictor {
    seen: HashMap<i64, (i64, Instant)>,
}

impl Evictor {
    /// One eviction pass over every site's windows.
    pub fn run(&mut self, tracker: &Tracker, now: Instant) {
        let mut live = lock(&tracker.live);
        self.seen.retain(|site_id, _| live.contains_key(site_id));
        for (&site_id, site) in live.iter_mut() {
            let Some(newest_ms) = site.windows.newest_ms() else {
                self.seen.remove(&site_id);
                continue;
            };
            let entry = self.seen.entry(site_id).or_insert((newest_ms, now));
            if entry.0 != newest_ms {
                *entry = (newest_ms, now);
            }
            if now.duration_since(entry.1) >= SILENT_SITE_AFTER {
                site.windows.forget_before(i64::MAX);
                self.seen.remove(&site_id);
                continue;
            }
            let cutoff = newest_ms
                .saturating_sub(site.windows.window_ms())
                .saturating_sub(EVICT_GRACE_MS);
            site.windows.forget_before(cutoff);
        }
    }
}

impl Tracker {
    /// Tags with readings kept, over every site (for tests and measurements).
    pub fn windowed_tags(&self) -> usize {
        lock(&self.live).values().map(|s| s.windows.len()).sum()
    }
}
