//! Limits on what one client may take: request rates (token buckets per key) and WebSocket
//! slots (a global and a per-address count). Plain synchronous data behind mutexes; the API
//! decides what to answer when a limit is hit.

use std::collections::HashMap;
use std::hash::Hash;
use std::net::IpAddr;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Most keys one limiter tracks: beyond it, idle keys are dropped first, and if none is idle
/// the new key is refused, so a flood of addresses cannot grow memory.
pub const MAX_TRACKED_KEYS: usize = 100_000;

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    // Counters stay consistent under a panic (each update is one assignment).
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A sustained rate with a burst on top; `per_second` 0 turns the limit off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLimit {
    pub per_second: f64,
    pub burst: f64,
}

impl RateLimit {
    pub const OFF: Self = Self {
        per_second: 0.0,
        burst: 0.0,
    };

    pub fn is_off(&self) -> bool {
        self.per_second <= 0.0
    }
}

#[derive(Debug, Clone, Copy)]
struct Bucket {
    tokens: f64,
    updated: Instant,
}

/// Token buckets per key: each request takes one token; tokens come back at `per_second` up
/// to `burst`.
#[derive(Debug)]
pub struct RateLimiter<K> {
    limit: RateLimit,
    buckets: Mutex<HashMap<K, Bucket>>,
}

impl<K: Eq + Hash + Clone> RateLimiter<K> {
    pub fn new(limit: RateLimit) -> Self {
        Self {
            limit,
            buckets: Mutex::default(),
        }
    }

    /// Takes a token for `key`; `Err(wait)` says how long until one is back.
    pub fn check(&self, key: &K, now: Instant) -> Result<(), Duration> {
        if self.limit.is_off() {
            return Ok(());
        }
        let RateLimit { per_second, burst } = self.limit;
        let mut buckets = lock(&self.buckets);
        if !buckets.contains_key(key) && buckets.len() >= MAX_TRACKED_KEYS {
            // A full bucket is one that has been idle long enough to refill: forgetting it
            // changes nothing for its key.
            buckets.retain(|_, b| {
                b.tokens + now.duration_since(b.updated).as_secs_f64() * per_second < burst
            });
            if buckets.len() >= MAX_TRACKED_KEYS {
                return Err(Duration::from_secs_f64(1.0 / per_second));
            }
        }
        let bucket = buckets.entry(key.clone()).or_insert(Bucket {
            tokens: burst,
            updated: now,
        });
        let refilled = now.duration_since(bucket.updated).as_secs_f64() * per_second;
        bucket.tokens = (bucket.tokens + refilled).min(burst);
        bucket.updated = now;
        if bucket.tokens >= 1.0 {
            bucket.tokens -= 1.0;
            Ok(())
        } else {
            Err(Duration::from_secs_f64((1.0 - bucket.tokens) / per_second))
        }
    }
}

/// How many WebSocket clients may be open at once.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamCaps {
    pub global: usize,
    pub per_address: usize,
}

/// Which cap a new stream hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StreamRefusal {
    Global,
    PerAddress,
}

#[derive(Debug, Default)]
struct SlotCounts {
    total: usize,
    by_address: HashMap<IpAddr, usize>,
}

/// Open WebSocket clients, counted so the caps hold; a [`StreamSlot`] gives its place back
/// when dropped.
#[derive(Debug)]
pub struct StreamSlots {
    caps: StreamCaps,
    counts: Arc<Mutex<SlotCounts>>,
}

impl StreamSlots {
    pub fn new(caps: StreamCaps) -> Self {
        Self {
            caps,
            counts: Arc::default(),
        }
    }

    pub fn acquire(&self, address: IpAddr) -> Result<StreamSlot, StreamRefusal> {
        let mut counts = lock(&self.counts);
        if counts.total >= self.caps.global {
            return Err(StreamRefusal::Global);
        }
        let mine = counts.by_address.get(&address).copied().unwrap_or(0);
        if mine >= self.caps.per_address {
            return Err(StreamRefusal::PerAddress);
        }
        counts.total += 1;
        counts.by_address.insert(address, mine + 1);
        Ok(StreamSlot {
            address,
            counts: self.counts.clone(),
        })
    }

    pub fn open(&self) -> usize {
        lock(&self.counts).total
    }
}

/// One open stream's place under the caps.
#[derive(Debug)]
pub struct StreamSlot {
    address: IpAddr,
    counts: Arc<Mutex<SlotCounts>>,
}

impl Drop for StreamSlot {
    fn drop(&mut self) {
        let mut counts = lock(&self.counts);
        counts.total = counts.total.saturating_sub(1);
        if let Some(n) = counts.by_address.get_mut(&self.address) {
            *n -= 1;
            if *n == 0 {
                counts.by_address.remove(&self.address);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bucket_allows_its_burst_then_refills_at_the_rate() {
        let limiter = RateLimiter::new(RateLimit {
            per_second: 10.0,
            burst: 3.0,
        });
        let start = Instant::now();
        for _ in 0..3 {
            assert!(limiter.check(&"a", start).is_ok());
        }
        let wait = limiter.check(&"a", start).unwrap_err();
        assert!((wait.as_secs_f64() - 0.1).abs() < 1e-9, "{wait:?}");
        assert!(limiter.check(&"b", start).is_ok(), "keys are independent");
        assert!(
            limiter
                .check(&"a", start + Duration::from_millis(100))
                .is_ok()
        );
        assert!(
            limiter
                .check(&"a", start + Duration::from_millis(100))
                .is_err()
        );
    }

    #[test]
    fn an_off_limit_allows_everything() {
        let limiter = RateLimiter::new(RateLimit::OFF);
        let now = Instant::now();
        assert!((0..10_000).all(|_| limiter.check(&1, now).is_ok()));
    }

    #[test]
    fn stream_slots_cap_per_address_and_globally_and_come_back() {
        let slots = StreamSlots::new(StreamCaps {
            global: 3,
            per_address: 2,
        });
        let (a, b, c): (IpAddr, IpAddr, IpAddr) = (
            "10.0.0.1".parse().unwrap(),
            "10.0.0.2".parse().unwrap(),
            "10.0.0.3".parse().unwrap(),
        );
        let first = slots.acquire(a).unwrap();
        let _second = slots.acquire(a).unwrap();
        assert_eq!(slots.acquire(a).unwrap_err(), StreamRefusal::PerAddress);
        let _third = slots.acquire(b).unwrap();
        assert_eq!(slots.acquire(c).unwrap_err(), StreamRefusal::Global);
        drop(first);
        assert_eq!(slots.open(), 2);
        assert!(slots.acquire(a).is_ok());
    }
}
