//! The application's wiring: the state built over a database, the router built from the API
//! and the web pages, and the server's lifecycle.

use std::future::Future;
use std::net::SocketAddr;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use axum::Router;
use axum::extract::{MatchedPath, Request, State};
use axum::middleware::{self, Next};
use axum::response::Response;
use tokio::net::TcpListener;
use tokio::sync::watch;
use tower_http::services::{ServeDir, ServeFile};
use tower_http::trace::TraceLayer;

use crate::api;
use crate::api::access::Peer;
use crate::cluster::{ClusterError, ClusterHandle, NatsUrl};
use crate::events::EventBus;
use crate::ingest::network::{Networks, is_loopback};
use crate::limits::{RateLimit, RateLimiter, StreamCaps, StreamSlots};
use crate::metrics::Metrics;
use crate::mqtt::{self, MqttTarget};
use crate::service::readings::Route;
pub use crate::state::AppState;
use crate::state::{Guard, StreamThreads};
use crate::store::{Database, Store, StoreError};
use crate::tracking::Tracker;
use crate::tracking::devices::DeviceRegistry;
use crate::tracking::llrp::LlrpDevices;
use crate::tracking::vision::{QUEUE_PER_WORKER, VisionWorkers};

/// Where the web pages live: static/ beside the crate, compiled in as a path.
pub fn static_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/static"))
}

/// Counts and times each request by its route template and status.
async fn observe(State(metrics): State<Arc<Metrics>>, request: Request, next: Next) -> Response {
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map(|path| path.as_str().to_owned());
    let method = request.method().clone();
    let started = Instant::now();
    let response = next.run(request).await;
    metrics.http_request(
        method.as_str(),
        route.as_deref().unwrap_or(crate::metrics::UNMATCHED_ROUTE),
        response.status().as_u16(),
        started.elapsed(),
    );
    response
}

/// The whole application: API, web pages, access control, request metrics and tracing.
pub fn router(state: AppState) -> Router {
    let pages = static_dir();
    // An unknown path is a 404 with a page saying so, not the dashboard under another name.
    let static_files =
        ServeDir::new(pages).not_found_service(ServeFile::new(pages.join("404.html")));
    let cors = api::access::cors(&state.guard.cors_origins);
    let app = Router::new()
        .merge(api::routes())
        .route_service("/", ServeFile::new(pages.join("index.html")))
        .route_service("/survey", ServeFile::new(pages.join("survey.html")))
        .route_service("/find", ServeFile::new(pages.join("find.html")))
        .fallback_service(static_files)
        // Inside the trace layer, so refusals are traced too; per route, so it sees the
        // matched path its table is keyed by.
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            api::access::guard,
        ))
        // Outside the guard, so refused requests are counted too.
        .layer(middleware::from_fn_with_state(
            state.metrics.clone(),
            observe,
        ))
        .layer(
            TraceLayer::new_for_http().make_span_with(|request: &Request| {
                let route = request
                    .extensions()
                    .get::<MatchedPath>()
                    .map(MatchedPath::as_str);
                let uri = api::access::redacted_uri(request.uri());
                tracing::info_span!("http", method = %request.method(), route, uri)
            }),
        )
        .with_state(state);
    match cors {
        Some(cors) => app.layer(cors),
        None => app,
    }
}

/// A running server's handle for tests and the demo: its address and a way to stop it.
pub struct Server {
    pub addr: SocketAddr,
    pub state: AppState,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<std::io::Result<()>>,
}

impl Server {
    /// Stops accepting, closes WebSockets and waits for the server to finish.
    pub async fn stop(mut self) -> std::io::Result<()> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        self.task.await.map_err(std::io::Error::other)?
    }
}

/// Why the server could not start.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    #[error(
        "refusing to serve {addr} without authentication: the database holds no token. Create \
         one with `tagsight token create --database DB --role admin --name NAME`, or bind to \
         127.0.0.1"
    )]
    NoTokens { addr: SocketAddr },
    #[error("cannot open the database")]
    Store(#[from] StoreError),
    #[error("cannot use the listening socket")]
    Io(#[from] std::io::Error),
    #[error("cannot join the cluster")]
    Cluster(#[from] ClusterError),
}

/// How the server runs, beyond where it listens and keeps its data.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Frame and training worker threads.
    pub workers: usize,
    /// Frames that may wait per worker before uploads get 503.
    pub queue_per_worker: usize,
    /// Host names clients use to reach the server, beyond loopback names and its addresses.
    pub allowed_hosts: Vec<String>,
    /// Origins whose pages may call the API (CORS); empty = none.
    pub cors_origins: Vec<String>,
    /// Where LLRP devices may be.
    pub device_networks: Networks,
    pub rate_per_address: RateLimit,
    pub rate_per_token: RateLimit,
    pub streams: StreamCaps,
    /// Flushes per second to each WebSocket client: the most location updates per object and
    /// frame updates per camera a client gets.
    pub stream_rate_hz: f64,
    /// Threads of their own for WebSocket clients; 0 runs them on the server's runtime.
    pub stream_threads: usize,
    /// The broker locations are published to (Home Assistant discovery); none by default.
    pub mqtt: Option<MqttTarget>,
    /// The NATS server (with JetStream) of a cluster of instances; none by default.
    pub nats: Option<NatsUrl>,
}

/// One thread of their own for WebSocket clients: fan-out then takes at most that core's worth
/// and never delays a request in the server's run queue.
pub const STREAM_THREADS: usize = 1;

/// Requests per second one address may sustain, and its burst: a page load is a few dozen
/// requests, a reader posts a few batches a second; a flood is cut to this.
pub const RATE_PER_ADDRESS: RateLimit = RateLimit {
    per_second: 200.0,
    burst: 400.0,
};
/// Requests per second one token may sustain, and its burst, whichever address it comes from.
pub const RATE_PER_TOKEN: RateLimit = RateLimit {
    per_second: 200.0,
    burst: 400.0,
};
/// Open WebSocket clients: each costs a task and a socket; conflation keeps its share of the
/// fan-out to at most one flush per stream period.
pub const STREAM_CAPS: StreamCaps = StreamCaps {
    global: 256,
    per_address: 16,
};

impl Default for Settings {
    /// One worker per core, or `TAGSIGHT_WORKERS`: frames are CPU-bound, so more workers than
    /// cores only queue inside the OS instead of in the bounded queue.
    fn default() -> Self {
        let workers = std::env::var("TAGSIGHT_WORKERS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        Self {
            workers,
            queue_per_worker: QUEUE_PER_WORKER,
            allowed_hosts: Vec::new(),
            cors_origins: Vec::new(),
            device_networks: Networks::default(),
            rate_per_address: RATE_PER_ADDRESS,
            rate_per_token: RATE_PER_TOKEN,
            streams: STREAM_CAPS,
            stream_rate_hz: crate::events::DEFAULT_STREAM_RATE_HZ,
            stream_threads: STREAM_THREADS,
            mqtt: None,
            nats: None,
        }
    }
}

/// Builds the state over `database`.
pub async fn state(database: &Database) -> Result<(AppState, watch::Sender<bool>), StartError> {
    state_with(database, Settings::default()).await
}

/// Builds the state; with `settings.nats`, joins the cluster and starts taking part in it.
pub async fn state_with(
    database: &Database,
    settings: Settings,
) -> Result<(AppState, watch::Sender<bool>), StartError> {
    let cluster = match &settings.nats {
        Some(url) => Some(ClusterHandle::connect(url).await?),
        None => None,
    };
    let store = Store::open(database).await?;
    // A lone server's start fails every capture left recording; in a cluster another instance
    // may be recording one, so only the abandoned ones.
    crate::tracking::fail_abandoned_captures(&store, cluster.is_none()).await?;
    let tracker =
        Arc::new(Tracker::new(store.clone(), EventBus::new(settings.stream_rate_hz)).await?);
    let metrics = Arc::<Metrics>::default();
    let devices = Arc::<DeviceRegistry>::default();
    let route = Route::new(tracker.clone(), cluster.clone());
    let llrp = Arc::new(LlrpDevices::new(
        tracker.clone(),
        Arc::new(route.clone()),
        devices.clone(),
        metrics.clone(),
        settings.device_networks.clone(),
    ));
    let guard = Arc::new(Guard::new(
        settings.allowed_hosts,
        settings.cors_origins,
        settings.device_networks,
        RateLimiter::new(settings.rate_per_address),
        RateLimiter::new(settings.rate_per_token),
        StreamSlots::new(settings.streams),
    ));
    let (stopping, shutdown) = watch::channel(false);
    let mqtt = settings.mqtt.map(|target| {
        let shared = mqtt::Shared {
            tracker: tracker.clone(),
            route,
            devices: devices.clone(),
            metrics: metrics.clone(),
            clustered: cluster.is_some(),
        };
        mqtt::start(target, shared, shutdown.clone())
    });
    let state = AppState {
        store,
        tracker,
        metrics,
        devices,
        llrp,
        vision: Arc::new(VisionWorkers::new(
            settings.workers,
            settings.queue_per_worker,
        )),
        shutdown,
        guard,
        streams: Arc::new(StreamThreads::new(settings.stream_threads)),
        mqtt,
        teaching: Arc::default(),
        cluster,
    };
    if let Some(cluster) = &state.cluster {
        cluster.start(state.clone());
    }
    Ok((state, stopping))
}

/// Connects to every enabled LLRP device, then serves on an already-bound listener until
/// `shutdown` resolves; then closes WebSockets, waits for in-flight requests and closes the
/// LLRP sessions (bounded, see `tracking::llrp::STOP_LIMIT`) before the database.
pub async fn serve(
    listener: TcpListener,
    state: AppState,
    stopping: watch::Sender<bool>,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let store = state.store.clone();
    let llrp = state.llrp.clone();
    let cluster = state.cluster.clone();
    // In a cluster a device's session starts when its site's lease is taken.
    match store.list_devices(None).await {
        Ok(devices) if cluster.is_none() => llrp.start_all(&devices),
        Ok(_) => {}
        Err(error) => {
            store.close().await;
            return Err(std::io::Error::other(error));
        }
    }
    let app = router(state).into_make_service_with_connect_info::<Peer>();
    let result = axum::serve(listener, app)
        .with_graceful_shutdown(async move {
            shutdown.await;
            let _ = stopping.send(true);
        })
        .await;
    llrp.shutdown().await;
    if let Some(cluster) = cluster {
        cluster.stop().await;
    }
    store.close().await;
    result
}

/// Refuses to expose a database without tokens beyond this machine: with no token every route
/// is open, which only a loopback bind makes acceptable (and then it is logged).
pub async fn check_exposure(store: &Store, addr: SocketAddr) -> Result<(), StartError> {
    if store.has_tokens().await? {
        return Ok(());
    }
    if !is_loopback(addr.ip()) {
        return Err(StartError::NoTokens { addr });
    }
    tracing::warn!(
        %addr,
        "no API token exists: serving without authentication on loopback only; \
         create one with `tagsight token create`"
    );
    Ok(())
}

/// Starts a server on `listener` in the background (tests, the demo).
/// Binds the server's address; an address in use is named, with what to do about it, rather
/// than the bare "Address already in use".
pub async fn bind(addr: std::net::SocketAddr) -> std::io::Result<TcpListener> {
    TcpListener::bind(addr).await.map_err(|error| {
        if error.kind() == std::io::ErrorKind::AddrInUse {
            std::io::Error::new(
                error.kind(),
                format!(
                    "{addr} is already in use (another tagsight, or another server): stop it, \
                     or choose another address with --bind, e.g. --bind 127.0.0.1:8081"
                ),
            )
        } else {
            std::io::Error::new(error.kind(), format!("cannot listen on {addr}: {error}"))
        }
    })
}

pub async fn spawn(listener: TcpListener, database: &Database) -> Result<Server, StartError> {
    spawn_with(listener, database, Settings::default()).await
}

pub async fn spawn_with(
    listener: TcpListener,
    database: &Database,
    settings: Settings,
) -> Result<Server, StartError> {
    let addr = listener.local_addr()?;
    let (state, stopping) = self::state_with(database, settings).await?;
    if let Err(refused) = check_exposure(&state.store, addr).await {
        state.store.close().await;
        return Err(refused);
    }
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let task = tokio::spawn(serve(listener, state.clone(), stopping, async move {
        let _ = stopped.await;
    }));
    Ok(Server {
        addr,
        state,
        stop: Some(stop),
        task,
    })
}

/// Resolves on SIGINT or SIGTERM. The handlers are installed when this is called, not when the
/// future is first polled, so a signal sent as soon as the server says it listens still shuts
/// it down gracefully.
pub fn shutdown_signal() -> impl std::future::Future<Output = ()> {
    #[cfg(unix)]
    let (mut interrupt, mut terminate) = {
        use tokio::signal::unix::{SignalKind, signal};
        (
            signal(SignalKind::interrupt()).ok(),
            signal(SignalKind::terminate()).ok(),
        )
    };
    async move {
        #[cfg(unix)]
        tokio::select! {
            () = received(interrupt.as_mut()) => {},
            () = received(terminate.as_mut()) => {},
        }
        #[cfg(not(unix))]
        let _ = tokio::signal::ctrl_c().await;
        tracing::info!("shutting down");
    }
}

/// The next delivery of `signal`; never, when its handler could not be installed.
#[cfg(unix)]
async fn received(signal: Option<&mut tokio::signal::unix::Signal>) {
    match signal {
        Some(signal) => {
            signal.recv().await;
        }
        None => std::future::pending().await,
    }
}

#[cfg(all(test, unix))]
mod tests {
    /// The server prints that it listens before its shutdown future is first polled: a SIGTERM
    /// sent in between (a supervisor, a test) once killed it without a graceful shutdown.
    #[tokio::test]
    async fn a_signal_before_the_first_poll_still_shuts_down_gracefully() {
        let signal = super::shutdown_signal();
        // SAFETY: raise only sends a signal to this process, whose handler tokio now holds.
        assert_eq!(unsafe { libc::raise(libc::SIGTERM) }, 0);
        tokio::time::timeout(std::time::Duration::from_secs(5), signal)
            .await
            .expect("the signal is delivered to the future, not lost");
    }
}
