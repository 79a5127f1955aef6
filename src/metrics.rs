//! Counters exported at /metrics in the Prometheus text format.

use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering};

#[derive(Debug, Default)]
pub struct Metrics {
    readings_total: AtomicU64,
    stream_clients: AtomicU64,
    stream_lagged_total: AtomicU64,
}

impl Metrics {
    pub fn readings(&self, count: u64) {
        self.readings_total.fetch_add(count, Ordering::Relaxed);
    }

    pub fn stream_opened(&self) {
        self.stream_clients.fetch_add(1, Ordering::Relaxed);
    }

    pub fn stream_closed(&self) {
        self.stream_clients.fetch_sub(1, Ordering::Relaxed);
    }

    pub fn stream_lagged(&self, skipped: u64) {
        self.stream_lagged_total
            .fetch_add(skipped, Ordering::Relaxed);
    }

    /// The Prometheus exposition text of every counter.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let mut metric = |name: &str, kind: &str, help: &str, value: u64| {
            let _ = writeln!(
                out,
                "# HELP {name} {help}\n# TYPE {name} {kind}\n{name} {value}"
            );
        };
        metric(
            "tagsight_readings_total",
            "counter",
            "RSSI readings accepted.",
            self.readings_total.load(Ordering::Relaxed),
        );
        metric(
            "tagsight_stream_clients",
            "gauge",
            "Open WebSocket streams.",
            self.stream_clients.load(Ordering::Relaxed),
        );
        metric(
            "tagsight_stream_lagged_events_total",
            "counter",
            "Events skipped for slow WebSocket clients.",
            self.stream_lagged_total.load(Ordering::Relaxed),
        );
        out
    }
}
