//! Counters, gauges and histograms exported at /metrics in the Prometheus text format.
//!
//! Labels are bounded by construction: routes are the router's path templates (never raw
//! URIs), methods and sources are fixed sets, and causes are derived from status codes.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Upper bounds (seconds) of the HTTP latency buckets: from a cached GET to a frame waited for.
const HTTP_BUCKETS_S: &[f64] = &[
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0,
];
/// Upper bounds (seconds) of a frame stage's buckets: a stage takes 0.01 ms to a few seconds.
const STAGE_BUCKETS_S: &[f64] = &[
    0.0001, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5,
];
/// The route label of requests no route matched (static pages and unknown paths).
pub const UNMATCHED_ROUTE: &str = "unmatched";
const MILLIS_PER_SECOND: f64 = 1000.0;

/// Where readings came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ReadingSource {
    /// tagsight's own JSON (`POST …/readings`).
    Json,
    /// Impinj IoT webhooks and streams.
    Impinj,
    /// LLRP reader sessions.
    Llrp,
    /// Impinj IoT readers in MQTT mode, through the broker.
    Mqtt,
}

impl ReadingSource {
    const ALL: [ReadingSource; 4] = [Self::Json, Self::Impinj, Self::Llrp, Self::Mqtt];

    fn label(self) -> &'static str {
        match self {
            Self::Json => "json",
            Self::Impinj => "impinj",
            Self::Llrp => "llrp",
            Self::Mqtt => "mqtt",
        }
    }
}

/// The stages of a frame, as `FrameResult::timings_ms` reports them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum FrameStage {
    Decode,
    Rfid,
    Depth,
    Hog,
    Total,
}

impl FrameStage {
    pub const ALL: [FrameStage; 5] = [
        Self::Decode,
        Self::Rfid,
        Self::Depth,
        Self::Hog,
        Self::Total,
    ];

    fn label(self) -> &'static str {
        match self {
            Self::Decode => "decode",
            Self::Rfid => "rfid",
            Self::Depth => "depth",
            Self::Hog => "hog",
            Self::Total => "total",
        }
    }
}

/// A cumulative histogram over fixed buckets.
#[derive(Debug, Clone)]
struct Histogram {
    bounds: &'static [f64],
    counts: Vec<u64>,
    sum: f64,
    count: u64,
}

impl Histogram {
    fn new(bounds: &'static [f64]) -> Self {
        Self {
            bounds,
            counts: vec![0; bounds.len()],
            sum: 0.0,
            count: 0,
        }
    }

    fn observe(&mut self, value: f64) {
        if let Some(bucket) = self.bounds.iter().position(|&bound| value <= bound) {
            self.counts[bucket] += 1;
        }
        self.sum += value;
        self.count += 1;
    }

    /// Writes the `_bucket`, `_sum` and `_count` lines; `labels` is `a="b",` or empty.
    fn render(&self, out: &mut String, name: &str, labels: &str) {
        let mut cumulative = 0;
        for (bound, count) in self.bounds.iter().zip(&self.counts) {
            cumulative += count;
            let _ = writeln!(out, "{name}_bucket{{{labels}le=\"{bound}\"}} {cumulative}");
        }
        let _ = writeln!(out, "{name}_bucket{{{labels}le=\"+Inf\"}} {}", self.count);
        let bare = labels.trim_end_matches(',');
        let _ = writeln!(out, "{name}_sum{{{bare}}} {}", self.sum);
        let _ = writeln!(out, "{name}_count{{{bare}}} {}", self.count);
    }
}

/// An HTTP request's labels.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct HttpKey {
    method: &'static str,
    route: String,
    status: u16,
}

/// The method label: the standard methods by name, anything else as `other`.
fn method_label(method: &str) -> &'static str {
    const KNOWN: [&str; 7] = ["GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"];
    KNOWN
        .into_iter()
        .find(|known| *known == method)
        .unwrap_or("other")
}

/// Why a request was refused, from its status; `None` for answers that are not refusals.
pub fn rejection_cause(status: u16) -> Option<&'static str> {
    Some(match status {
        400 => "malformed",
        401 => "unauthenticated",
        403 => "forbidden",
        404 => "not_found",
        405 => "method_not_allowed",
        409 => "conflict",
        413 => "too_large",
        415 => "media_type",
        422 => "invalid",
        429 => "rate_limited",
        503 => "busy",
        402 | 406..=408 | 410..=412 | 414 | 416..=421 | 423..=428 | 430..=499 => {
            "other_client_error"
        }
        _ => return None,
    })
}

/// Escapes a label value for the text format.
fn escape(value: &str) -> String {
    value
        .replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

#[derive(Debug)]
pub struct Metrics {
    readings: [AtomicU64; ReadingSource::ALL.len()],
    stream_clients: AtomicI64,
    stream_sent_total: AtomicU64,
    stream_skipped_total: AtomicU64,
    worker_queue: AtomicI64,
    http: Mutex<BTreeMap<HttpKey, Histogram>>,
    rejected: Mutex<BTreeMap<&'static str, u64>>,
    frames: Mutex<BTreeMap<&'static str, u64>>,
    stages: Mutex<Vec<Histogram>>,
}

impl Default for Metrics {
    fn default() -> Self {
        Self {
            readings: Default::default(),
            stream_clients: AtomicI64::new(0),
            stream_sent_total: AtomicU64::new(0),
            stream_skipped_total: AtomicU64::new(0),
            worker_queue: AtomicI64::new(0),
            http: Mutex::default(),
            rejected: Mutex::default(),
            frames: Mutex::default(),
            stages: Mutex::new(vec![Histogram::new(STAGE_BUCKETS_S); FrameStage::ALL.len()]),
        }
    }
}

/// Holds one place in the worker queue gauge until dropped (the job started, or was given up).
#[derive(Debug)]
pub struct QueuedJob {
    metrics: Arc<Metrics>,
}

impl Drop for QueuedJob {
    fn drop(&mut self) {
        self.metrics.worker_queue.fetch_sub(1, Ordering::Relaxed);
    }
}

/// Locks a metrics map; a panic elsewhere must not stop the counting.
fn lock<T>(mutex: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl Metrics {
    /// Readings accepted from an LLRP session (the one counter `tracking::llrp` calls).
    pub fn readings(&self, count: u64) {
        self.readings_from(ReadingSource::Llrp, count);
    }

    pub fn readings_from(&self, source: ReadingSource, count: u64) {
        let index = ReadingSource::ALL
            .iter()
            .position(|s| *s == source)
            .expect("every source is listed");
        self.readings[index].fetch_add(count, Ordering::Relaxed);
    }

    pub fn stream_opened(&self) {
        self.stream_clients.fetch_add(1, Ordering::Relaxed);
    }

    pub fn stream_closed(&self) {
        self.stream_clients.fetch_sub(1, Ordering::Relaxed);
    }

    /// One flush to one client: the events it was sent, and the updates newer ones replaced.
    pub fn stream_flushed(&self, sent: u64, skipped: u64) {
        self.stream_sent_total.fetch_add(sent, Ordering::Relaxed);
        self.stream_skipped_total
            .fetch_add(skipped, Ordering::Relaxed);
    }

    /// Counts a job into the worker queue; it leaves when the guard drops.
    pub fn job_queued(self: &Arc<Self>) -> QueuedJob {
        self.worker_queue.fetch_add(1, Ordering::Relaxed);
        QueuedJob {
            metrics: Arc::clone(self),
        }
    }

    /// One answered HTTP request; `route` is the matched path template.
    pub fn http_request(&self, method: &str, route: &str, status: u16, elapsed: Duration) {
        let key = HttpKey {
            method: method_label(method),
            route: route.to_owned(),
            status,
        };
        lock(&self.http)
            .entry(key)
            .or_insert_with(|| Histogram::new(HTTP_BUCKETS_S))
            .observe(elapsed.as_secs_f64());
        if let Some(cause) = rejection_cause(status) {
            *lock(&self.rejected).entry(cause).or_default() += 1;
        }
    }

    /// One processed frame: its outcome (`done`, `failed`) and, when done, each stage's time.
    pub fn frame(&self, status: &'static str, stages_ms: Option<[(FrameStage, f64); 5]>) {
        *lock(&self.frames).entry(status).or_default() += 1;
        if let Some(stages) = stages_ms {
            let mut histograms = lock(&self.stages);
            for (stage, ms) in stages {
                let index = FrameStage::ALL
                    .iter()
                    .position(|s| *s == stage)
                    .expect("every stage is listed");
                histograms[index].observe(ms / MILLIS_PER_SECOND);
            }
        }
    }

    /// The Prometheus exposition text of every metric.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let header = |out: &mut String, name: &str, kind: &str, help: &str| {
            let _ = writeln!(out, "# HELP {name} {help}\n# TYPE {name} {kind}");
        };

        header(
            &mut out,
            "tagsight_http_requests_total",
            "counter",
            "HTTP requests answered, by method, route template and status.",
        );
        let http = lock(&self.http).clone();
        for (key, histogram) in &http {
            let _ = writeln!(
                out,
                "tagsight_http_requests_total{{method=\"{}\",route=\"{}\",status=\"{}\"}} {}",
                key.method,
                escape(&key.route),
                key.status,
                histogram.count
            );
        }
        header(
            &mut out,
            "tagsight_http_request_duration_seconds",
            "histogram",
            "HTTP request latency, by method, route template and status.",
        );
        for (key, histogram) in &http {
            let labels = format!(
                "method=\"{}\",route=\"{}\",status=\"{}\",",
                key.method,
                escape(&key.route),
                key.status
            );
            histogram.render(&mut out, "tagsight_http_request_duration_seconds", &labels);
        }

        header(
            &mut out,
            "tagsight_rejected_requests_total",
            "counter",
            "Requests refused, by cause.",
        );
        for (cause, count) in lock(&self.rejected).iter() {
            let _ = writeln!(
                out,
                "tagsight_rejected_requests_total{{cause=\"{cause}\"}} {count}"
            );
        }

        header(
            &mut out,
            "tagsight_readings_total",
            "counter",
            "RSSI readings accepted, by source.",
        );
        for (source, count) in ReadingSource::ALL.iter().zip(&self.readings) {
            let _ = writeln!(
                out,
                "tagsight_readings_total{{source=\"{}\"}} {}",
                source.label(),
                count.load(Ordering::Relaxed)
            );
        }

        header(
            &mut out,
            "tagsight_frames_total",
            "counter",
            "Frames processed, by outcome.",
        );
        for (status, count) in lock(&self.frames).iter() {
            let _ = writeln!(out, "tagsight_frames_total{{status=\"{status}\"}} {count}");
        }
        header(
            &mut out,
            "tagsight_frame_stage_seconds",
            "histogram",
            "Time of each stage of a processed frame.",
        );
        for (stage, histogram) in FrameStage::ALL.iter().zip(lock(&self.stages).iter()) {
            let labels = format!("stage=\"{}\",", stage.label());
            histogram.render(&mut out, "tagsight_frame_stage_seconds", &labels);
        }

        let gauges = [
            (
                "tagsight_worker_queue_depth",
                "gauge",
                "Frame and training jobs waiting for a worker.",
                self.worker_queue.load(Ordering::Relaxed),
            ),
            (
                "tagsight_stream_clients",
                "gauge",
                "Open WebSocket streams.",
                self.stream_clients.load(Ordering::Relaxed),
            ),
            (
                "tagsight_stream_sent_events_total",
                "counter",
                "Events sent to WebSocket clients.",
                self.stream_sent_total.load(Ordering::Relaxed) as i64,
            ),
            (
                "tagsight_stream_skipped_events_total",
                "counter",
                "Updates WebSocket clients never got because a newer state of the same object or \
                 camera replaced them first.",
                self.stream_skipped_total.load(Ordering::Relaxed) as i64,
            ),
        ];
        for (name, kind, help, value) in gauges {
            header(&mut out, name, kind, help);
            let _ = writeln!(out, "{name} {value}");
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histograms_are_cumulative_with_sum_and_count() {
        let metrics = Metrics::default();
        metrics.http_request("GET", "/api/v1/sites/{site}", 200, Duration::from_millis(2));
        metrics.http_request(
            "GET",
            "/api/v1/sites/{site}",
            200,
            Duration::from_millis(40),
        );
        let text = metrics.render();
        let route = r#"method="GET",route="/api/v1/sites/{site}",status="200""#;
        assert!(
            text.contains(&format!("tagsight_http_requests_total{{{route}}} 2")),
            "{text}"
        );
        assert!(text.contains(&format!(
            "tagsight_http_request_duration_seconds_bucket{{{route},le=\"0.001\"}} 0"
        )));
        assert!(text.contains(&format!(
            "tagsight_http_request_duration_seconds_bucket{{{route},le=\"0.0025\"}} 1"
        )));
        assert!(text.contains(&format!(
            "tagsight_http_request_duration_seconds_bucket{{{route},le=\"+Inf\"}} 2"
        )));
        assert!(text.contains(&format!(
            "tagsight_http_request_duration_seconds_count{{{route}}} 2"
        )));
    }

    #[test]
    fn refusals_are_counted_by_cause_and_successes_are_not() {
        let metrics = Metrics::default();
        for status in [200, 201, 422, 422, 404, 503, 429] {
            metrics.http_request("POST", "/x", status, Duration::ZERO);
        }
        let text = metrics.render();
        assert!(text.contains("tagsight_rejected_requests_total{cause=\"invalid\"} 2"));
        assert!(text.contains("tagsight_rejected_requests_total{cause=\"not_found\"} 1"));
        assert!(text.contains("tagsight_rejected_requests_total{cause=\"busy\"} 1"));
        assert!(text.contains("tagsight_rejected_requests_total{cause=\"rate_limited\"} 1"));
        assert_eq!(text.matches("tagsight_rejected_requests_total{").count(), 4);
    }

    #[test]
    fn unknown_methods_share_one_label() {
        let metrics = Metrics::default();
        metrics.http_request("BREW", "/x", 405, Duration::ZERO);
        metrics.http_request("PROPFIND", "/x", 405, Duration::ZERO);
        let text = metrics.render();
        assert!(text.contains(
            "tagsight_http_requests_total{method=\"other\",route=\"/x\",status=\"405\"} 2"
        ));
    }

    #[test]
    fn queue_gauge_follows_its_guards() {
        let metrics = Arc::new(Metrics::default());
        let first = metrics.job_queued();
        let second = metrics.job_queued();
        assert!(metrics.render().contains("tagsight_worker_queue_depth 2"));
        drop(first);
        drop(second);
        assert!(metrics.render().contains("tagsight_worker_queue_depth 0"));
    }

    #[test]
    fn readings_and_frame_stages_by_label() {
        let metrics = Metrics::default();
        metrics.readings_from(ReadingSource::Json, 3);
        metrics.readings(2);
        let stages = FrameStage::ALL.map(|stage| (stage, 4.0));
        metrics.frame("done", Some(stages));
        metrics.frame("failed", None);
        let text = metrics.render();
        assert!(text.contains("tagsight_readings_total{source=\"json\"} 3"));
        assert!(text.contains("tagsight_readings_total{source=\"llrp\"} 2"));
        assert!(text.contains("tagsight_readings_total{source=\"impinj\"} 0"));
        assert!(text.contains("tagsight_frames_total{status=\"done\"} 1"));
        assert!(text.contains("tagsight_frames_total{status=\"failed\"} 1"));
        assert!(text.contains("tagsight_frame_stage_seconds_bucket{stage=\"hog\",le=\"0.005\"} 1"));
        assert!(
            text.contains("tagsight_frame_stage_seconds_bucket{stage=\"hog\",le=\"0.0025\"} 0")
        );
    }
}
