//! The event bus behind the WebSocket stream: per site, the latest event of each object and of
//! each camera, flushed to subscribers at a bounded rate.
//!
//! Publishing is an insert under a short lock: it never waits for a client and wakes none, so
//! ingestion costs the same with a thousand clients as with none. A flusher task wakes a site's
//! clients when it changed, at once if the site was not flushed within the stream period (so a
//! lone event is not delayed) and otherwise when the period is up; each client then takes what
//! changed since it last looked. A client that is slow to send misses flushes and skips
//! straight to the latest states, so nothing queues behind it.
//!
//! Every event the stream carries is a state (where an object is, what a camera last saw), so
//! the latest one per key replaces all before it and none needs to be kept.

use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, Weak};
use std::time::{Duration, Instant};

use serde::Serialize;
use tokio::sync::watch;

/// Flushes per second to each client unless configured otherwise.
pub const DEFAULT_STREAM_RATE_HZ: f64 = 10.0;

/// What an event is the state of: a newer event for the same key replaces it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EventKey {
    Object(i64),
    Camera(i64),
}

/// One event as it goes on the wire, pre-serialised so fan-out to many clients costs a clone.
#[derive(Debug)]
pub struct SiteEvent {
    /// The objects it concerns, for subscription filters; empty means every subscriber.
    pub object_ids: Vec<i64>,
    pub json: Arc<str>,
}

impl SiteEvent {
    /// Whether a client subscribed to `filter` (empty: everything) wants it.
    pub fn wanted_by(&self, filter: &std::collections::HashSet<i64>) -> bool {
        filter.is_empty()
            || self.object_ids.is_empty()
            || self.object_ids.iter().any(|id| filter.contains(id))
    }
}

/// An event as an adapter sees it: every site's, in publish order.
#[derive(Debug)]
pub struct TapEvent {
    pub site_id: i64,
    pub key: EventKey,
    pub object_ids: Vec<i64>,
    pub json: Arc<str>,
}

/// Events an adapter may fall behind by before it is told it lagged.
const TAP_CAPACITY: usize = 1024;

/// The latest event per key, numbered in publish order, so a reader that last looked at
/// number `n` can take exactly what changed since, once per key.
#[derive(Debug, Default)]
pub struct Conflator {
    seq: u64,
    latest: HashMap<EventKey, (u64, Arc<SiteEvent>)>,
    order: BTreeMap<u64, EventKey>,
}

/// What a reader takes: the latest events that changed, oldest first, and how many updates
/// newer ones replaced before it looked.
#[derive(Debug, Default)]
pub struct Changes {
    pub events: Vec<Arc<SiteEvent>>,
    pub skipped: u64,
    /// Where the reader should look from next time.
    pub seen: u64,
}

impl Conflator {
    /// The number of the last event put; 0 before any.
    pub fn seq(&self) -> u64 {
        self.seq
    }

    /// Keys held: one per object or camera ever published, so bounded by the store.
    pub fn len(&self) -> usize {
        self.latest.len()
    }

    pub fn is_empty(&self) -> bool {
        self.latest.is_empty()
    }

    pub fn put(&mut self, key: EventKey, event: Arc<SiteEvent>) {
        self.seq += 1;
        if let Some((old, _)) = self.latest.insert(key, (self.seq, event)) {
            self.order.remove(&old);
        }
        self.order.insert(self.seq, key);
    }

    /// The latest event of every key put after number `seen`.
    pub fn since(&self, seen: u64) -> Changes {
        let events: Vec<Arc<SiteEvent>> = self
            .order
            .range(seen.saturating_add(1)..)
            .map(|(_, key)| Arc::clone(&self.latest[key].1))
            .collect();
        let published = self.seq.saturating_sub(seen);
        Changes {
            skipped: published.saturating_sub(events.len() as u64),
            events,
            seen: self.seq,
        }
    }
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    // Every update is one insert, so a panic leaves consistent data behind.
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// One site's latest events and the signal its clients wait on.
#[derive(Debug)]
struct Board {
    latest: Mutex<Conflator>,
    /// Set by a publish, cleared by the flusher when it wakes the clients.
    dirty: AtomicBool,
    /// When the flusher last woke the clients; `None` before it ever did.
    last_flush: Mutex<Option<Instant>>,
    flushed: watch::Sender<()>,
}

impl Board {
    fn new() -> Self {
        Self {
            latest: Mutex::default(),
            dirty: AtomicBool::new(false),
            last_flush: Mutex::new(None),
            flushed: watch::Sender::new(()),
        }
    }

    /// Whether a flush now would keep flushes at least `period` apart.
    fn due(&self, now: Instant, period: Duration) -> bool {
        lock(&self.last_flush).is_none_or(|last| now.duration_since(last) >= period)
    }
}

#[derive(Debug)]
struct Inner {
    boards: Mutex<HashMap<i64, Arc<Board>>>,
    /// Every event of every site, for adapters that forward them elsewhere (MQTT): a bounded
    /// broadcast, so a slow adapter lags and resynchronises rather than holding publishers.
    tap: tokio::sync::broadcast::Sender<Arc<TapEvent>>,
    period: Duration,
    flusher_started: AtomicBool,
    /// Tells the flusher a board is dirty and due, so it need not wait for its tick.
    due: Arc<tokio::sync::Notify>,
}

/// Cheap to clone; every clone is the same bus.
#[derive(Clone, Debug)]
pub struct EventBus {
    inner: Arc<Inner>,
}

impl Default for EventBus {
    fn default() -> Self {
        Self::new(DEFAULT_STREAM_RATE_HZ)
    }
}

/// Why a stream rate is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("a stream rate is a number of flushes per second above 0 and at most {MAX_STREAM_RATE_HZ}")]
pub struct BadStreamRate;

/// Above this a flush per client costs more than conflation saves.
pub const MAX_STREAM_RATE_HZ: f64 = 1000.0;

/// Checks a configured rate.
pub fn stream_rate(rate_hz: f64) -> Result<f64, BadStreamRate> {
    if rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= MAX_STREAM_RATE_HZ {
        Ok(rate_hz)
    } else {
        Err(BadStreamRate)
    }
}

impl EventBus {
    /// A bus flushing `rate_hz` times a second; the rate is clamped into what
    /// [`stream_rate`] accepts.
    pub fn new(rate_hz: f64) -> Self {
        let rate = if rate_hz.is_finite() {
            rate_hz.clamp(0.01, MAX_STREAM_RATE_HZ)
        } else {
            DEFAULT_STREAM_RATE_HZ
        };
        Self {
            inner: Arc::new(Inner {
                boards: Mutex::default(),
                tap: tokio::sync::broadcast::channel(TAP_CAPACITY).0,
                period: Duration::from_secs_f64(1.0 / rate),
                flusher_started: AtomicBool::new(false),
                due: Arc::default(),
            }),
        }
    }

    fn board(&self, site_id: i64) -> Arc<Board> {
        Arc::clone(
            lock(&self.inner.boards)
                .entry(site_id)
                .or_insert_with(|| Arc::new(Board::new())),
        )
    }

    /// Serialises `event` and makes it the latest state of `key` on the site's stream.
    pub fn publish(
        &self,
        site_id: i64,
        key: EventKey,
        object_ids: Vec<i64>,
        event: &impl Serialize,
    ) {
        let json: Arc<str> = serde_json::to_string(event)
            .expect("events are plain data and always serialise")
            .into();
        if self.inner.tap.receiver_count() > 0 {
            // Fails only when the last adapter left since the check: nobody to tell.
            let _ = self.inner.tap.send(Arc::new(TapEvent {
                site_id,
                key,
                object_ids: object_ids.clone(),
                json: Arc::clone(&json),
            }));
        }
        self.put(site_id, key, object_ids, json);
    }

    /// Puts an event another instance published (already JSON) on the site's stream for this
    /// instance's clients. Adapters do not see it: its own instance's adapters did.
    pub fn publish_relayed(&self, site_id: i64, key: EventKey, object_ids: Vec<i64>, json: &str) {
        self.put(site_id, key, object_ids, json.into());
    }

    fn put(&self, site_id: i64, key: EventKey, object_ids: Vec<i64>, json: Arc<str>) {
        let board = self.board(site_id);
        lock(&board.latest).put(key, Arc::new(SiteEvent { object_ids, json }));
        board.dirty.store(true, Ordering::Release);
        if board.due(Instant::now(), self.inner.period) {
            self.inner.due.notify_one();
        }
    }

    /// Every event of every site from now on, for an adapter; a receiver that falls
    /// [`TAP_CAPACITY`] events behind gets `Lagged` and should resynchronise.
    pub fn tap(&self) -> tokio::sync::broadcast::Receiver<Arc<TapEvent>> {
        self.inner.tap.subscribe()
    }

    /// A subscription to what the site publishes from now on. Starts the flusher on first use,
    /// so it must be called inside a tokio runtime.
    pub fn subscribe(&self, site_id: i64) -> Subscription {
        if !self.inner.flusher_started.swap(true, Ordering::AcqRel) {
            tokio::spawn(flush(Arc::downgrade(&self.inner)));
        }
        let board = self.board(site_id);
        let seen = lock(&board.latest).seq();
        let mut flushed = board.flushed.subscribe();
        flushed.mark_unchanged();
        Subscription {
            board: Arc::downgrade(&board),
            seen,
            flushed,
        }
    }
}

/// How often the flusher looks for boards that were dirty but not yet due, in periods: a
/// delayed update waits at most a period and this much.
const LOOKS_PER_PERIOD: u32 = 4;

/// Wakes each changed site's clients at most once per period; ends when the bus is dropped.
async fn flush(inner: Weak<Inner>) {
    let Some((period, due)) = inner.upgrade().map(|i| (i.period, Arc::clone(&i.due))) else {
        return;
    };
    let mut ticker = tokio::time::interval(period / LOOKS_PER_PERIOD);
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    loop {
        {
            let Some(inner) = inner.upgrade() else {
                return;
            };
            let boards: Vec<Arc<Board>> = lock(&inner.boards).values().cloned().collect();
            let now = Instant::now();
            for board in boards {
                if board.due(now, period) && board.dirty.swap(false, Ordering::AcqRel) {
                    *lock(&board.last_flush) = Some(now);
                    board.flushed.send_replace(());
                }
            }
        }
        // Only the weak reference is held while waiting, so a dropped bus ends the task on
        // its next tick.
        tokio::select! {
            _ = ticker.tick() => {}
            () = due.notified() => {}
        }
    }
}

/// One client's view of a site's stream.
#[derive(Debug)]
pub struct Subscription {
    /// Weak, so the signal's sender goes with the bus and the wait ends.
    board: Weak<Board>,
    seen: u64,
    flushed: watch::Receiver<()>,
}

impl Subscription {
    /// Waits for the next flush that brings something `filter` wants; `None` once the bus is
    /// gone. Cancel-safe: nothing is taken until a flush has come.
    pub async fn next(&mut self, filter: &std::collections::HashSet<i64>) -> Option<Changes> {
        loop {
            self.flushed.changed().await.ok()?;
            let board = self.board.upgrade()?;
            let mut changes = lock(&board.latest).since(self.seen);
            self.seen = changes.seen;
            changes.events.retain(|event| event.wanted_by(filter));
            if !changes.events.is_empty() {
                return Some(changes);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use super::*;

    fn event(object_ids: Vec<i64>, json: &str) -> Arc<SiteEvent> {
        Arc::new(SiteEvent {
            object_ids,
            json: json.into(),
        })
    }

    fn texts(changes: &Changes) -> Vec<&str> {
        changes.events.iter().map(|e| e.json.as_ref()).collect()
    }

    #[test]
    fn a_reader_behind_gets_only_the_latest_of_each_key_in_publish_order() {
        let mut board = Conflator::default();
        for i in 0..100 {
            board.put(EventKey::Object(1), event(vec![1], &format!("a{i}")));
        }
        board.put(EventKey::Camera(1), event(vec![], "frame"));
        board.put(EventKey::Object(2), event(vec![2], "b"));
        board.put(EventKey::Object(1), event(vec![1], "a-last"));
        let changes = board.since(0);
        assert_eq!(texts(&changes), ["frame", "b", "a-last"]);
        assert_eq!(changes.skipped, 100);
        assert_eq!(changes.seen, 103);
        assert_eq!(board.len(), 3);
    }

    #[test]
    fn a_reader_takes_only_what_changed_since_it_looked() {
        let mut board = Conflator::default();
        board.put(EventKey::Object(1), event(vec![1], "a"));
        board.put(EventKey::Object(2), event(vec![2], "b"));
        let first = board.since(0);
        board.put(EventKey::Object(2), event(vec![2], "b2"));
        let second = board.since(first.seen);
        assert_eq!(texts(&second), ["b2"]);
        assert_eq!(second.skipped, 0);
        assert!(board.since(second.seen).events.is_empty());
    }

    #[test]
    fn a_reader_from_before_the_start_sees_everything_once() {
        let mut board = Conflator::default();
        assert!(board.since(0).events.is_empty() && board.is_empty());
        board.put(EventKey::Camera(7), event(vec![], "f1"));
        board.put(EventKey::Camera(8), event(vec![], "g1"));
        board.put(EventKey::Camera(7), event(vec![], "f2"));
        assert_eq!(texts(&board.since(0)), ["g1", "f2"]);
        assert_eq!(texts(&board.since(2)), ["f2"]);
    }

    #[test]
    fn filters_keep_events_of_subscribed_objects_and_events_for_everyone() {
        let chair: HashSet<i64> = [2].into();
        assert!(event(vec![2], "").wanted_by(&chair));
        assert!(!event(vec![1], "").wanted_by(&chair));
        assert!(event(vec![], "frame").wanted_by(&chair));
        assert!(event(vec![1], "").wanted_by(&HashSet::new()));
    }

    #[test]
    fn only_positive_bounded_rates_are_accepted() {
        assert_eq!(stream_rate(10.0), Ok(10.0));
        assert_eq!(stream_rate(MAX_STREAM_RATE_HZ), Ok(MAX_STREAM_RATE_HZ));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, MAX_STREAM_RATE_HZ * 2.0] {
            assert_eq!(stream_rate(bad), Err(BadStreamRate), "{bad}");
        }
    }

    #[tokio::test]
    async fn a_subscriber_that_was_not_scheduled_skips_to_the_latest_state() {
        let bus = EventBus::new(100.0);
        let mut client = bus.subscribe(1);
        // The test's single-threaded runtime cannot run the flusher inside this loop.
        for i in 0..500 {
            bus.publish(1, EventKey::Object(9), vec![9], &i);
        }
        bus.publish(2, EventKey::Object(10), vec![10], &"other site");
        let changes = client.next(&HashSet::new()).await.expect("the bus lives");
        assert_eq!(texts(&changes), ["499"]);
        assert_eq!(changes.skipped, 499);
    }

    #[tokio::test]
    async fn relayed_events_reach_subscribers_but_not_adapters() {
        let bus = EventBus::new(100.0);
        let mut tap = bus.tap();
        let mut client = bus.subscribe(1);
        bus.publish_relayed(1, EventKey::Object(4), vec![4], r#"{"from":"elsewhere"}"#);
        let changes = client.next(&HashSet::new()).await.expect("the bus lives");
        assert_eq!(texts(&changes), [r#"{"from":"elsewhere"}"#]);
        assert!(tap.try_recv().is_err(), "an adapter saw a relayed event");
        bus.publish(1, EventKey::Object(4), vec![4], &"here");
        let tapped = tap.try_recv().expect("the adapter sees local events");
        assert_eq!(
            (tapped.site_id, tapped.key, tapped.object_ids.as_slice()),
            (1, EventKey::Object(4), &[4][..])
        );
        assert_eq!(tapped.json.as_ref(), r#""here""#);
    }

    #[tokio::test]
    async fn a_subscriber_sees_nothing_from_before_it_subscribed() {
        let bus = EventBus::new(100.0);
        bus.publish(1, EventKey::Object(1), vec![1], &"old");
        let mut client = bus.subscribe(1);
        bus.publish(1, EventKey::Object(2), vec![2], &"new");
        let changes = client.next(&HashSet::new()).await.expect("the bus lives");
        assert_eq!(texts(&changes), ["\"new\""]);
    }

    #[tokio::test]
    async fn a_subscription_ends_with_the_bus() {
        let bus = EventBus::new(100.0);
        let mut client = bus.subscribe(1);
        drop(bus);
        assert!(client.next(&HashSet::new()).await.is_none());
    }
}
