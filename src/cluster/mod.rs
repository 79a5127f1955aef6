//! The cluster adapter: instances of tagsight sharing sites through NATS JetStream
//! (`--nats-url`).
//!
//! Shell code around the plain decisions of [`lease`] and the wire formats of [`wire`]:
//! - each site is owned by one instance at a time, through a lease in a JetStream KV bucket
//!   (`tagsight_leases`, TTL [`lease::LEASE_TTL_MS`], renewed every [`lease::TICK_MS`]);
//! - the owner runs the site's tracker and frame pipeline. Readings and frames that reach
//!   another instance over REST are published on `tagsight.<site>.readings` / `.frames`, in the
//!   `TAGSIGHT` stream (60 s, bounded), which the owner consumes; the owner also publishes what
//!   it ran itself, marked as such, so that a successor can replay it;
//! - an instance that takes a site over starts from the store (the shared database) and replays
//!   the last [`REPLAY_MS`] of the site's readings and still-queued frames from the stream;
//! - every event an instance publishes goes out on `tagsight.<site>.events`; every instance
//!   puts the others' events on its own WebSocket streams, and serves their locations over REST;
//! - a site changed through one instance (readers, survey, objects) is invalidated on all;
//! - a survey capture listens to its site's readings subject on the instance that started it;
//! - the owner of a site holds its LLRP devices' sessions, since a reader takes one client;
//!   a device added or removed through any instance is announced to all.

mod capture;
mod error;
pub mod lease;
pub mod wire;

use std::collections::{BTreeSet, HashMap, HashSet};
use std::str::FromStr;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use async_nats::HeaderMap;
use async_nats::jetstream::{self, consumer, kv, stream};
use bytes::Bytes;
use chrono::Utc;
use futures_util::StreamExt;
use serde::Deserialize;
use tokio::task::JoinHandle;

pub use capture::CaptureRecording;
pub use error::ClusterError;

use crate::events::EventKey;
use crate::fusion::pipeline::Mode;
use crate::fusion::{FixSource, LocationFix};
use crate::metrics::ReadingSource;
use crate::service::ServiceError;
use crate::service::frames::{self, FrameUpload};
use crate::state::AppState;
use crate::store::{FrameStatus, TextEnum};
use crate::tracking::devices::DeviceStatus;
use crate::tracking::{LiveReading, SiteRuntime, millis_to_datetime};
use lease::{Action, Held, Lease, Memory, Observed};

/// How far back a new owner replays a site's readings and frames.
pub const REPLAY_MS: i64 = 10_000;
/// How long the stream keeps readings and frames, and how much of them at most.
pub const STREAM_MAX_AGE: Duration = Duration::from_secs(60);
pub const STREAM_MAX_BYTES: i64 = 256 * 1024 * 1024;
const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);
/// How long a stopping instance waits to release its leases.
const RELEASE_LIMIT: Duration = Duration::from_secs(2);
/// How long a forwarded frame waits for room in the owner's worker queue between tries.
const BUSY_PAUSE: Duration = Duration::from_millis(20);

/// `--nats-url`: nats://host[:port] or tls://host[:port], with optional user:password@.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NatsUrl(String);

impl FromStr for NatsUrl {
    type Err = ClusterError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let rest = text
            .strip_prefix("nats://")
            .or_else(|| text.strip_prefix("tls://"))
            .ok_or_else(|| ClusterError::BadUrl(text.to_owned()))?;
        let host = rest.rsplit('@').next().unwrap_or(rest);
        if host.is_empty() || host.contains('/') {
            return Err(ClusterError::BadUrl(text.to_owned()));
        }
        Ok(Self(text.to_owned()))
    }
}

impl NatsUrl {
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// A name for this instance, unique in the cluster and valid in a KV key.
fn instance_name() -> String {
    format!("{}-{:08x}", std::process::id(), rand::random::<u32>())
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

struct Inner {
    instance: String,
    client: async_nats::Client,
    jetstream: jetstream::Context,
    leases: kv::Store,
    stream: stream::Stream,
    /// Sites this instance runs now.
    owned: Mutex<HashSet<i64>>,
    /// The lease loop, awaited on a graceful stop so the leases are released.
    lease_task: Mutex<Option<JoinHandle<()>>>,
}

/// This instance's membership of the cluster; cheap to clone.
#[derive(Clone)]
pub struct ClusterHandle {
    inner: Arc<Inner>,
}

impl std::fmt::Debug for ClusterHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClusterHandle")
            .field("instance", &self.inner.instance)
            .finish_non_exhaustive()
    }
}

/// A `location` event as another instance sent it: what REST needs to answer for the object.
#[derive(Debug, Deserialize)]
struct RemoteLocation {
    #[serde(rename = "type")]
    kind: String,
    object_id: i64,
    x: f64,
    y: f64,
    z: f64,
    error_m: f64,
    source: FixSource,
    timestamp: chrono::DateTime<Utc>,
    frame_id: Option<i64>,
}

fn header<'a>(headers: Option<&'a HeaderMap>, name: &str) -> Option<&'a str> {
    headers?.get(name).map(|v| v.as_str())
}

fn offset_time(ms: i64) -> time::OffsetDateTime {
    time::OffsetDateTime::from_unix_timestamp_nanos(i128::from(ms) * 1_000_000)
        .unwrap_or(time::OffsetDateTime::UNIX_EPOCH)
}

impl ClusterHandle {
    /// Connects, and makes the stream and the lease bucket if they are not there yet.
    pub async fn connect(url: &NatsUrl) -> Result<Self, ClusterError> {
        let instance = instance_name();
        let client = async_nats::ConnectOptions::new()
            .name(format!("tagsight {instance}"))
            .connection_timeout(CONNECT_TIMEOUT)
            .connect(url.as_str())
            .await
            .map_err(|e| ClusterError::nats("connect", e))?;
        let jetstream = jetstream::new(client.clone());
        let stream = jetstream
            .get_or_create_stream(stream::Config {
                name: wire::STREAM.to_owned(),
                subjects: wire::STREAM_SUBJECTS.map(str::to_owned).to_vec(),
                max_age: STREAM_MAX_AGE,
                max_bytes: STREAM_MAX_BYTES,
                storage: stream::StorageType::Memory,
                discard: stream::DiscardPolicy::Old,
                ..Default::default()
            })
            .await
            .map_err(|e| ClusterError::nats("stream", e))?;
        // The bucket's stream is made as `create_key_value` would make it, without the
        // account query that servers before 2.10 answer in a form the client cannot read.
        jetstream
            .get_or_create_stream(stream::Config {
                name: format!("KV_{}", wire::LEASE_BUCKET),
                subjects: vec![format!("$KV.{}.>", wire::LEASE_BUCKET)],
                max_messages_per_subject: 1,
                max_age: Duration::from_millis(lease::LEASE_TTL_MS as u64),
                storage: stream::StorageType::Memory,
                allow_rollup: true,
                deny_delete: true,
                allow_direct: true,
                num_replicas: 1,
                discard: stream::DiscardPolicy::New,
                ..Default::default()
            })
            .await
            .map_err(|e| ClusterError::nats("lease bucket", e))?;
        let leases = jetstream
            .get_key_value(wire::LEASE_BUCKET)
            .await
            .map_err(|e| ClusterError::nats("lease bucket", e))?;
        tracing::info!(%instance, url = url.as_str(), "joined the cluster");
        Ok(Self {
            inner: Arc::new(Inner {
                instance,
                client,
                jetstream,
                leases,
                stream,
                owned: Mutex::default(),
                lease_task: Mutex::default(),
            }),
        })
    }

    pub fn instance(&self) -> &str {
        &self.inner.instance
    }

    /// Whether this instance runs the site now.
    pub fn owns(&self, site_id: i64) -> bool {
        lock(&self.inner.owned).contains(&site_id)
    }

    pub fn owned_sites(&self) -> Vec<i64> {
        let mut sites: Vec<i64> = lock(&self.inner.owned).iter().copied().collect();
        sites.sort_unstable();
        sites
    }

    fn headers(&self, processed: bool) -> HeaderMap {
        let mut headers = HeaderMap::new();
        headers.insert(wire::ORIGIN, self.inner.instance.as_str());
        if processed {
            headers.insert(wire::PROCESSED, "1");
        }
        headers
    }

    fn check_size(&self, what: &str, len: usize) -> Result<(), ClusterError> {
        let max = self.inner.client.server_info().max_payload;
        if max > 0 && len > max {
            return Err(ClusterError::TooLarge(format!(
                "the {what} is {len} bytes; the cluster's NATS server takes at most {max} in \
                 one message (its max_payload)"
            )));
        }
        Ok(())
    }

    /// Publishes readings for the site's owner and waits for JetStream to keep them.
    pub async fn forward_readings(
        &self,
        runtime: &SiteRuntime,
        readings: &[LiveReading],
    ) -> Result<(), ClusterError> {
        let body = wire::encode_readings(readings, |i| runtime.readers[i].name.as_str());
        self.check_size("readings batch", body.len())?;
        self.inner
            .jetstream
            .publish_with_headers(
                wire::readings_subject(runtime.site.id),
                self.headers(false),
                body.into(),
            )
            .await
            .map_err(|e| ClusterError::nats("publish", e))?
            .await
            .map_err(|e| ClusterError::nats("publish", e))?;
        Ok(())
    }

    /// Publishes readings the owner ran itself, for a successor's replay: without waiting,
    /// and only logged if it fails.
    pub async fn record_readings(&self, runtime: &SiteRuntime, readings: &[LiveReading]) {
        let body = wire::encode_readings(readings, |i| runtime.readers[i].name.as_str());
        if let Err(error) = self
            .inner
            .client
            .publish_with_headers(
                wire::readings_subject(runtime.site.id),
                self.headers(true),
                body.into(),
            )
            .await
        {
            tracing::warn!(%error, site = runtime.site.id, "readings not recorded in the stream");
        }
    }

    /// Publishes an accepted frame (its row already made) for the site's owner to process.
    pub async fn forward_frame(
        &self,
        site_id: i64,
        meta: &wire::FrameMeta,
        rgb: &[u8],
        depth: Option<&[u8]>,
    ) -> Result<(), ClusterError> {
        let mut body = Vec::with_capacity(rgb.len() + depth.map_or(0, <[u8]>::len));
        body.extend_from_slice(rgb);
        body.extend_from_slice(depth.unwrap_or_default());
        self.check_size("frame", body.len())?;
        let mut headers = self.headers(false);
        for (name, value) in meta.headers() {
            headers.insert(name, value);
        }
        self.inner
            .jetstream
            .publish_with_headers(wire::frames_subject(site_id), headers, body.into())
            .await
            .map_err(|e| ClusterError::nats("publish", e))?
            .await
            .map_err(|e| ClusterError::nats("publish", e))?;
        Ok(())
    }

    /// Refuses a frame the cluster could not carry, before anything is stored for it.
    pub fn check_frame_size(&self, rgb: usize, depth: usize) -> Result<(), ClusterError> {
        self.check_size("frame", rgb + depth)
    }

    /// Starts the lease loop and the relays; they end when the server stops.
    /// Tells the other instances that the site's devices changed, without waiting.
    pub fn announce_devices_changed(&self, site_id: i64) {
        let client = self.inner.client.clone();
        let headers = self.headers(false);
        tokio::spawn(async move {
            if let Err(error) = client
                .publish_with_headers(wire::DEVICES_CHANGED, headers, site_id.to_string().into())
                .await
            {
                tracing::warn!(%error, site = site_id, "device change not announced to the cluster");
            }
        });
    }

    /// An LLRP device's status as the owner of its site last shared it (within the lease
    /// bucket's TTL), or `None` when nobody runs its session.
    pub async fn shared_device_status(&self, device_id: i64) -> Option<DeviceStatus> {
        let value = self
            .inner
            .leases
            .get(wire::device_key(device_id))
            .await
            .ok()??;
        serde_json::from_slice(&value).ok()
    }

    pub fn start(&self, state: AppState) {
        tokio::spawn(relay_device_changes(self.clone(), state.clone()));
        tokio::spawn(share_device_status(self.clone(), state.clone()));
        tokio::spawn(relay_events_out(self.clone(), state.clone()));
        tokio::spawn(relay_events_in(self.clone(), state.clone()));
        tokio::spawn(relay_invalidations(self.clone(), state.clone()));
        let task = tokio::spawn(run_leases(self.clone(), state));
        *lock(&self.inner.lease_task) = Some(task);
    }

    /// Waits (bounded) for the lease loop to release this instance's sites once the server
    /// is stopping, so that others take them over at once rather than after the TTL.
    pub async fn stop(&self) {
        let task = lock(&self.inner.lease_task).take();
        if let Some(task) = task {
            if tokio::time::timeout(RELEASE_LIMIT, task).await.is_err() {
                tracing::warn!("leases not released in time; they lapse on their own");
            }
        }
    }

    /// What the bucket and the store hold now.
    async fn observe(&self, state: &AppState) -> Result<Observed, ClusterError> {
        let mut observed = Observed {
            sites: state
                .store
                .list_sites()
                .await?
                .into_iter()
                .map(|s| s.id)
                .collect(),
            instances: BTreeSet::from([self.inner.instance.clone()]),
            ..Observed::default()
        };
        let mut keys = self
            .inner
            .leases
            .keys()
            .await
            .map_err(|e| ClusterError::nats("lease keys", e))?;
        let mut site_keys = Vec::new();
        while let Some(key) = keys.next().await {
            let key = key.map_err(|e| ClusterError::nats("lease keys", e))?;
            if let Some(instance) = key.strip_prefix(wire::NODE_KEY_PREFIX) {
                observed.instances.insert(instance.to_owned());
            } else if let Some(site) = wire::site_of_key(&key) {
                site_keys.push(site);
            }
        }
        for site in site_keys {
            let entry = self
                .inner
                .leases
                .entry(wire::site_key(site))
                .await
                .map_err(|e| ClusterError::nats("lease", e))?;
            if let Some(entry) = entry.filter(|e| e.operation == kv::Operation::Put) {
                observed.leases.insert(
                    site,
                    Lease {
                        owner: String::from_utf8_lossy(&entry.value).into_owned(),
                        revision: entry.revision,
                    },
                );
            }
        }
        Ok(observed)
    }

    async fn ordered(
        &self,
        subject: String,
        from_ms: i64,
    ) -> Result<consumer::pull::Ordered, ClusterError> {
        self.inner
            .stream
            .create_consumer(consumer::pull::OrderedConfig {
                filter_subject: subject,
                deliver_policy: consumer::DeliverPolicy::ByStartTime {
                    start_time: offset_time(from_ms),
                },
                ..Default::default()
            })
            .await
            .map_err(|e| ClusterError::nats("consumer", e))?
            .messages()
            .await
            .map_err(|e| ClusterError::nats("consumer", e))
    }
}

/// The consumers of a site this instance runs.
struct Running {
    tasks: Vec<JoinHandle<()>>,
}

impl Drop for Running {
    fn drop(&mut self) {
        for task in &self.tasks {
            task.abort();
        }
    }
}

/// Milliseconds on a monotonic clock, for lease timing.
struct Clock(Instant);

impl Clock {
    fn now_ms(&self) -> i64 {
        i64::try_from(self.0.elapsed().as_millis()).unwrap_or(i64::MAX)
    }
}

async fn run_leases(cluster: ClusterHandle, state: AppState) {
    let me = cluster.inner.instance.clone();
    let clock = Clock(Instant::now());
    let mut memory = Memory::default();
    let mut running: HashMap<i64, Running> = HashMap::new();
    let mut shutdown = state.shutdown.clone();
    let mut ticker = tokio::time::interval(Duration::from_millis(lease::TICK_MS as u64));
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let leases = cluster.inner.leases.clone();
    loop {
        tokio::select! {
            _ = ticker.tick() => {}
            _ = shutdown.changed() => {}
        }
        if *shutdown.borrow() || shutdown.has_changed().is_err() {
            break;
        }
        if let Err(error) = leases.put(wire::node_key(&me), Bytes::new()).await {
            tracing::warn!(%error, "cluster presence not renewed");
        }
        let observed = match cluster.observe(&state).await {
            Ok(observed) => observed,
            Err(error) => {
                tracing::warn!(%error, "cannot read the site leases");
                let now_ms = clock.now_ms();
                let stale: Vec<i64> = memory
                    .held
                    .iter()
                    .filter(|(_, held)| !lease::trusted(held, now_ms))
                    .map(|(&site, _)| site)
                    .collect();
                for site in stale {
                    memory.held.remove(&site);
                    stop_site(&cluster, &state, &mut running, site).await;
                }
                continue;
            }
        };
        let actions = lease::plan(&me, &observed, &mut memory, clock.now_ms());
        for action in actions {
            let started_ms = clock.now_ms();
            match action {
                Action::Acquire(site) => {
                    match leases
                        .create(wire::site_key(site), Bytes::from(me.clone()))
                        .await
                    {
                        Ok(revision) => {
                            memory.held.insert(
                                site,
                                Held {
                                    revision,
                                    since_ms: started_ms,
                                    renewed_ms: started_ms,
                                },
                            );
                            take_over(&cluster, &state, &mut running, site).await;
                        }
                        Err(error) => tracing::debug!(%error, site, "lease not acquired"),
                    }
                }
                Action::Renew { site, revision } => {
                    match leases
                        .update(wire::site_key(site), Bytes::from(me.clone()), revision)
                        .await
                    {
                        Ok(revision) => {
                            if let Some(held) = memory.held.get_mut(&site) {
                                held.revision = revision;
                                held.renewed_ms = started_ms;
                            }
                        }
                        Err(error) => {
                            tracing::warn!(%error, site, "lease not renewed");
                        }
                    }
                }
                Action::Release { site, revision } => {
                    memory.held.remove(&site);
                    stop_site(&cluster, &state, &mut running, site).await;
                    if let Err(error) = leases
                        .delete_expect_revision(wire::site_key(site), Some(revision))
                        .await
                    {
                        tracing::debug!(%error, site, "lease not released; it lapses");
                    }
                    tracing::info!(site, "site handed over");
                }
                Action::GiveUp(site) => {
                    memory.held.remove(&site);
                    stop_site(&cluster, &state, &mut running, site).await;
                    tracing::warn!(site, "site lease lost");
                }
            }
        }
    }
    for (site, held) in std::mem::take(&mut memory.held) {
        stop_site(&cluster, &state, &mut running, site).await;
        let _ = leases
            .delete_expect_revision(wire::site_key(site), Some(held.revision))
            .await;
    }
    let _ = leases.delete(wire::node_key(&me)).await;
}

/// Starts running a site: its state from the store, then its readings and frames from the
/// stream, replayed from [`REPLAY_MS`] ago.
async fn take_over(
    cluster: &ClusterHandle,
    state: &AppState,
    running: &mut HashMap<i64, Running>,
    site: i64,
) {
    let from_ms = Utc::now().timestamp_millis() - REPLAY_MS;
    if let Err(error) = state.tracker.reload_site(site).await {
        tracing::error!(%error, site, "the site's stored state could not be loaded");
    }
    lock(&cluster.inner.owned).insert(site);
    run_devices(state, site).await;
    let tasks = vec![
        tokio::spawn(consume(
            cluster.clone(),
            state.clone(),
            site,
            Kind::Readings,
            from_ms,
        )),
        tokio::spawn(consume(
            cluster.clone(),
            state.clone(),
            site,
            Kind::Frames,
            from_ms,
        )),
    ];
    running.insert(site, Running { tasks });
    tracing::info!(site, "site taken over");
}

/// Stops running a site: what it knew goes back to what the store holds.
async fn stop_site(
    cluster: &ClusterHandle,
    state: &AppState,
    running: &mut HashMap<i64, Running>,
    site: i64,
) {
    lock(&cluster.inner.owned).remove(&site);
    running.remove(&site);
    state.llrp.run_site(site, &[]);
    if let Err(error) = state.tracker.reload_site(site).await {
        tracing::error!(%error, site, "the site's stored state could not be loaded");
    }
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Readings,
    Frames,
}

/// Runs one kind of the site's messages from the stream until the site is stopped; a broken
/// consumer starts again after the last message it ran.
async fn consume(cluster: ClusterHandle, state: AppState, site: i64, kind: Kind, from_ms: i64) {
    let mut from_ms = from_ms;
    loop {
        let subject = match kind {
            Kind::Readings => wire::readings_subject(site),
            Kind::Frames => wire::frames_subject(site),
        };
        let result = async {
            let mut messages = cluster.ordered(subject, from_ms).await?;
            while let Some(message) = messages.next().await {
                let message = message.map_err(|e| ClusterError::nats("consumer", e))?;
                if let Ok(info) = message.info() {
                    let published_ms = (info.published.unix_timestamp_nanos() / 1_000_000) as i64;
                    from_ms = published_ms + 1;
                }
                let headers = message.headers.as_ref();
                let processed = header(headers, wire::PROCESSED).is_some();
                let origin = header(headers, wire::ORIGIN);
                if !wire::should_process(origin, processed, &cluster.inner.instance) {
                    continue;
                }
                let outcome = match kind {
                    Kind::Readings => run_readings(&state, site, &message.payload).await,
                    Kind::Frames => run_frame(&state, headers, &message.payload).await,
                };
                if let Err(error) = outcome {
                    tracing::warn!(%error, site, ?kind, "a cluster message was not run");
                }
            }
            Ok::<(), ClusterError>(())
        }
        .await;
        if let Err(error) = result {
            tracing::warn!(%error, site, ?kind, "the site's consumer stopped; starting again");
        }
        tokio::time::sleep(Duration::from_millis(lease::TICK_MS as u64)).await;
    }
}

async fn run_readings(state: &AppState, site: i64, body: &[u8]) -> Result<(), ClusterError> {
    let Some(runtime) = state.tracker.runtime(site).await? else {
        return Ok(());
    };
    let (readings, _) = wire::decode_readings(body, |name| runtime.reader_index(name))?;
    let summary = state.tracker.ingest(&runtime, &readings).await?;
    state
        .metrics
        .readings_from(ReadingSource::Json, summary.accepted as u64);
    Ok(())
}

/// Processes a forwarded frame unless it is no longer queued (a predecessor did it); waits
/// while the worker queue is full rather than dropping it.
async fn run_frame(
    state: &AppState,
    headers: Option<&HeaderMap>,
    body: &Bytes,
) -> Result<(), ClusterError> {
    let meta = wire::FrameMeta::from_headers(|name| header(headers, name))?;
    let Some(stored) = state.store.frame(meta.camera_id, meta.frame_id).await? else {
        return Ok(());
    };
    if stored.status != FrameStatus::Queued {
        return Ok(());
    }
    let Some(camera) = state.store.camera(meta.camera_id).await? else {
        return Ok(());
    };
    let mode = Mode::from_text(&meta.mode)
        .ok_or_else(|| ClusterError::Malformed(format!("frame mode {:?}", meta.mode)))?;
    let (rgb, depth) = meta.split(body)?;
    let rgb = body.slice_ref(rgb);
    let depth = depth.map(|d| body.slice_ref(d));
    let captured_at = millis_to_datetime(meta.captured_ms);
    loop {
        let upload = FrameUpload {
            rgb: rgb.clone(),
            depth: depth.clone(),
            captured_at,
        };
        match frames::submit_as(state, camera.clone(), mode, upload, Some(meta.frame_id)).await {
            Ok(pending) => {
                pending.finish_in_background();
                return Ok(());
            }
            Err(ServiceError::Busy { .. }) => tokio::time::sleep(BUSY_PAUSE).await,
            Err(error) => {
                tracing::warn!(%error, frame = meta.frame_id, "a forwarded frame failed");
                if let Err(error) =
                    frames::record_failure(state, &camera, meta.frame_id, mode, captured_at, &error)
                        .await
                {
                    tracing::error!(%error, frame = meta.frame_id, "its failure was not recorded");
                }
                return Ok(());
            }
        }
    }
}

/// Sends every event this instance publishes to the others.
async fn relay_events_out(cluster: ClusterHandle, state: AppState) {
    let mut tap = state.tracker.events().tap();
    let mut shutdown = state.shutdown.clone();
    loop {
        let event = tokio::select! {
            event = tap.recv() => event,
            _ = shutdown.changed() => return,
        };
        let event = match event {
            Ok(event) => event,
            Err(tokio::sync::broadcast::error::RecvError::Lagged(missed)) => {
                tracing::warn!(missed, "events not relayed to the cluster: it fell behind");
                continue;
            }
            Err(tokio::sync::broadcast::error::RecvError::Closed) => return,
        };
        let mut headers = cluster.headers(false);
        headers.insert(wire::KEY, wire::encode_key(event.key));
        headers.insert(wire::OBJECTS, wire::encode_ids(&event.object_ids));
        let payload = Bytes::copy_from_slice(event.json.as_bytes());
        if let Err(error) = cluster
            .inner
            .client
            .publish_with_headers(wire::events_subject(event.site_id), headers, payload)
            .await
        {
            tracing::warn!(%error, "an event was not relayed to the cluster");
        }
    }
}

/// Puts the others' events on this instance's streams, and their locations in its answers.
async fn relay_events_in(cluster: ClusterHandle, state: AppState) {
    let mut shutdown = state.shutdown.clone();
    let mut events = match cluster.inner.client.subscribe(wire::ALL_EVENTS).await {
        Ok(events) => events,
        Err(error) => {
            tracing::error!(%error, "cannot subscribe to the cluster's events");
            return;
        }
    };
    loop {
        let message = tokio::select! {
            message = events.next() => message,
            _ = shutdown.changed() => return,
        };
        let Some(message) = message else { return };
        let headers = message.headers.as_ref();
        if header(headers, wire::ORIGIN) == Some(cluster.instance()) {
            continue;
        }
        let Some((site, _)) = wire::parse_subject(message.subject.as_str()) else {
            continue;
        };
        let (Some(key), Some(ids), Ok(json)) = (
            header(headers, wire::KEY).and_then(wire::decode_key),
            wire::decode_ids(header(headers, wire::OBJECTS).unwrap_or("")),
            std::str::from_utf8(&message.payload),
        ) else {
            tracing::warn!(subject = %message.subject, "a malformed cluster event was ignored");
            continue;
        };
        let remote_location = match (key, cluster.owns(site)) {
            (EventKey::Object(_), false) => serde_json::from_str::<RemoteLocation>(json)
                .ok()
                .filter(|location| location.kind == "location"),
            _ => None,
        };
        if let Some(location) = remote_location {
            let fix = LocationFix {
                x: location.x,
                y: location.y,
                z: location.z,
                error_m: location.error_m,
                source: location.source,
                timestamp_ms: location.timestamp.timestamp_millis(),
            };
            state
                .tracker
                .adopt_remote(site, location.object_id, fix, location.frame_id);
        }
        state.tracker.events().publish_relayed(site, key, ids, json);
    }
}

/// Tells the others which sites changed here, and drops the snapshots of those that changed
/// there.
async fn relay_invalidations(cluster: ClusterHandle, state: AppState) {
    const SUBJECT: &str = "tagsight.changed";
    let mut shutdown = state.shutdown.clone();
    let mut local = state.tracker.invalidations();
    let mut remote = match cluster.inner.client.subscribe(SUBJECT).await {
        Ok(remote) => remote,
        Err(error) => {
            tracing::error!(%error, "cannot subscribe to the cluster's site changes");
            return;
        }
    };
    loop {
        tokio::select! {
            changed = local.recv() => match changed {
                Ok(site) => {
                    let _ = cluster
                        .inner
                        .client
                        .publish_with_headers(SUBJECT, cluster.headers(false), site.to_string().into())
                        .await;
                }
                Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => {
                    // Which sites changed is lost: have every instance drop every snapshot.
                    let _ = cluster
                        .inner
                        .client
                        .publish_with_headers(SUBJECT, cluster.headers(false), "*".into())
                        .await;
                }
                Err(tokio::sync::broadcast::error::RecvError::Closed) => return,
            },
            message = remote.next() => {
                let Some(message) = message else { return };
                if header(message.headers.as_ref(), wire::ORIGIN) == Some(cluster.instance()) {
                    continue;
                }
                match std::str::from_utf8(&message.payload).map(str::parse::<i64>) {
                    Ok(Ok(site)) => state.tracker.invalidate_here(site),
                    _ => state.tracker.invalidate_all_here(),
                }
            }
            _ = shutdown.changed() => return,
        }
    }
}

/// Starts (or keeps) the sessions of the site's LLRP devices, which its owner holds.
async fn run_devices(state: &AppState, site: i64) {
    match state.store.list_devices(Some(site)).await {
        Ok(devices) => state.llrp.run_site(site, &devices),
        Err(error) => tracing::error!(%error, site, "the site's devices could not be listed"),
    }
}

/// Shares the status of the LLRP sessions this instance holds (those of the sites it runs),
/// every tick, so that any instance answers for them; entries lapse with the bucket's TTL once
/// nobody renews them. The sessions are known here, so no tick reads the store.
async fn share_device_status(cluster: ClusterHandle, state: AppState) {
    let mut shutdown = state.shutdown.clone();
    let mut ticker = tokio::time::interval(Duration::from_millis(lease::TICK_MS as u64));
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tokio::select! {
            _ = ticker.tick() => {}
            _ = shutdown.changed() => return,
        }
        let now_ms = Utc::now().timestamp_millis();
        for device_id in state.llrp.running_devices() {
            // A session runs only for an enabled device.
            let status = state.devices.status(device_id, true, false, now_ms);
            let body = serde_json::to_vec(&status).expect("a status is plain data");
            if let Err(error) = cluster
                .inner
                .leases
                .put(wire::device_key(device_id), body.into())
                .await
            {
                tracing::debug!(%error, device = device_id, "device status not shared");
            }
        }
    }
}

/// Follows device changes made through the other instances: every instance's MQTT adapter
/// subscribes again, and the site's owner starts or ends LLRP sessions to match.
async fn relay_device_changes(cluster: ClusterHandle, state: AppState) {
    let mut shutdown = state.shutdown.clone();
    let mut changes = match cluster.inner.client.subscribe(wire::DEVICES_CHANGED).await {
        Ok(changes) => changes,
        Err(error) => {
            tracing::error!(%error, "cannot subscribe to the cluster's device changes");
            return;
        }
    };
    loop {
        tokio::select! {
            message = changes.next() => {
                let Some(message) = message else { return };
                if header(message.headers.as_ref(), wire::ORIGIN) == Some(cluster.instance()) {
                    continue;
                }
                if let Some(mqtt) = &state.mqtt {
                    mqtt.devices_changed();
                }
                let site = std::str::from_utf8(&message.payload).map(str::parse::<i64>);
                if let Ok(Ok(site)) = site {
                    if cluster.owns(site) {
                        run_devices(&state, site).await;
                    }
                }
            }
            _ = shutdown.changed() => return,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nats_urls_are_checked() {
        for good in [
            "nats://127.0.0.1:4222",
            "nats://nats",
            "tls://user:secret@nats.example:4443",
        ] {
            assert_eq!(good.parse::<NatsUrl>().unwrap().as_str(), good);
        }
        for bad in [
            "http://nats:4222",
            "nats://",
            "127.0.0.1:4222",
            "nats://host/path",
        ] {
            assert!(
                matches!(bad.parse::<NatsUrl>(), Err(ClusterError::BadUrl(_))),
                "{bad}"
            );
        }
    }

    #[test]
    fn instance_names_are_valid_kv_keys_and_differ() {
        let (a, b) = (instance_name(), instance_name());
        assert_ne!(a, b);
        let key = wire::node_key(&a);
        assert!(
            key.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_./=".contains(c)),
            "{key}"
        );
    }

    #[test]
    fn remote_locations_read_what_the_tracker_publishes() {
        let json = r#"{"type":"location","object_id":7,"name":"guitar","x":1.5,"y":2.0,"z":0.25,"error_m":0.1,"source":"depth","state":"stationary","since":"1970-01-01T00:00:00Z","confidence":0.5,"timestamp":"1970-01-01T00:00:01Z","zone":null,"near":null,"frame_id":3}"#;
        let location: RemoteLocation = serde_json::from_str(json).unwrap();
        assert_eq!(location.object_id, 7);
        assert_eq!(location.source, FixSource::Depth);
        assert_eq!(location.timestamp.timestamp_millis(), 1_000);
        assert_eq!(location.frame_id, Some(3));
    }
}
