//! The LLRP client session, the imperative shell around the codec: connect, follow the flow of
//! READERS.md, stream tag reads into a channel, answer keepalives, and reconnect with
//! exponential backoff when the link drops. Progress is visible through a shared status.
//!
//! It copes with llrpkit's emulator: DELETE_ROSPEC(0) refused (then the ROSpec's own id is
//! deleted), ENABLE_EVENTS_AND_REPORTS unsupported (never sent), an Immediate start trigger
//! ignored (START_ROSPEC is always sent, and its refusal tolerated for Immediate).

use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use chrono::{DateTime, Utc};
use rand::Rng;
use serde::Serialize;
use thiserror::Error;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio::sync::{mpsc, oneshot, watch};
use tokio::task::JoinHandle;
use tokio::time::{Instant, sleep, timeout, timeout_at};

use super::types::{CONNECTION_SUCCESS, IMPINJ_PEN};
use super::{
    ClientMessage, FrameSplitter, GeneralDeviceCapabilities, LlrpError, LlrpStatus, MessageHeader,
    ReaderEvent, ReaderMessage, ReportState, RoSpec, StartTrigger, TagReport,
};
use crate::ingest::network::Networks;

/// IANA-registered LLRP port.
pub const LLRP_PORT: u16 = 5084;
/// Longest a stopping session may spend on STOP_ROSPEC/DELETE_ROSPEC/CLOSE_CONNECTION before
/// its socket is dropped (the `limit` callers give [`SessionHandle::stop_within`]).
pub const STOP_LIMIT: Duration = Duration::from_secs(2);
/// A link is declared dead after this many keepalive periods without a byte.
const MISSED_KEEPALIVES: u32 = 3;
const READ_CHUNK: usize = 16 * 1024;

#[derive(Debug, Clone, PartialEq)]
pub struct SessionConfig {
    pub host: String,
    pub port: u16,
    pub rospec: RoSpec,
    /// The reader is asked for a KEEPALIVE this often; `MISSED_KEEPALIVES` silent periods drop
    /// the connection.
    pub keepalive_period: Duration,
    pub connect_timeout: Duration,
    /// How long to wait for each response during set-up and teardown.
    pub response_timeout: Duration,
    pub backoff_initial: Duration,
    pub backoff_max: Duration,
    /// On an Impinj reader, enable its extensions and ask for centi-dBm RSSI.
    pub impinj_extensions: bool,
    pub max_message_len: usize,
    /// When set, the host must resolve to addresses in these ranges; others are never dialled,
    /// so a name that later resolves elsewhere (DNS rebinding) reaches nothing.
    pub allowed: Option<Networks>,
}

impl SessionConfig {
    pub fn new(host: impl Into<String>, port: u16) -> Self {
        Self {
            host: host.into(),
            port,
            rospec: RoSpec::default(),
            keepalive_period: Duration::from_secs(10),
            connect_timeout: Duration::from_secs(5),
            response_timeout: Duration::from_secs(5),
            backoff_initial: Duration::from_millis(500),
            backoff_max: Duration::from_secs(30),
            impinj_extensions: true,
            max_message_len: super::DEFAULT_MAX_MESSAGE_LEN,
            allowed: None,
        }
    }

    fn address(&self) -> String {
        format!("{}:{}", self.host, self.port)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SessionState {
    #[default]
    Connecting,
    Connected,
    Error,
    Stopped,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct SessionStatus {
    pub state: SessionState,
    /// Why the last connection failed; kept after a reconnection for diagnosis.
    pub last_error: Option<String>,
    pub reads_total: u64,
    pub last_report_at: Option<DateTime<Utc>>,
    /// Connections that got as far as streaming.
    pub connections_total: u64,
    pub reader: Option<GeneralDeviceCapabilities>,
}

/// The status, shared between the session task and whoever reports on it. Watchers are woken
/// when the connection state or the last error changes, not on every report.
#[derive(Debug, Clone)]
pub struct SharedStatus(Arc<watch::Sender<SessionStatus>>);

impl Default for SharedStatus {
    fn default() -> Self {
        Self(Arc::new(watch::Sender::new(SessionStatus::default())))
    }
}

impl SharedStatus {
    pub fn snapshot(&self) -> SessionStatus {
        self.0.borrow().clone()
    }

    /// A receiver that sees every change of `state` and `last_error`.
    pub fn watch(&self) -> watch::Receiver<SessionStatus> {
        self.0.subscribe()
    }

    fn update(&self, change: impl FnOnce(&mut SessionStatus)) {
        self.0.send_if_modified(|status| {
            let before = (status.state, status.last_error.clone());
            change(status);
            (status.state, &status.last_error) != (before.0, &before.1)
        });
    }
}

/// One tag read as the rest of tagsight wants it.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceRead {
    pub epc_hex: String,
    pub antenna_id: u16,
    pub rssi_dbm: f64,
    /// The reader's timestamp, or the time of arrival when it sent none.
    pub timestamp: DateTime<Utc>,
    /// The hop channel the tag was seen on (LLRP ChannelIndex), when reported.
    pub channel_index: Option<u16>,
    /// Impinj's RF phase angle and Doppler estimate, when the reader sends them.
    pub phase_rad: Option<f64>,
    pub doppler_hz: Option<f64>,
}

#[derive(Debug, Error)]
pub enum SessionError {
    #[error("connecting to {address}: {source}")]
    Connect {
        address: String,
        source: std::io::Error,
    },
    #[error("{address} resolves to no address in the allowed device networks")]
    NotAllowed { address: String },
    #[error("connecting to {address} timed out after {after_ms} ms")]
    ConnectTimeout { address: String, after_ms: u128 },
    #[error("reader refused the connection: {reason} (ConnectionAttemptEvent status {status})")]
    Refused { status: u16, reason: &'static str },
    #[error("no {awaited} from the reader within {after_ms} ms")]
    Timeout {
        awaited: &'static str,
        after_ms: u128,
    },
    #[error("reader rejected {request}: status {code}: {description}")]
    Rejected {
        request: &'static str,
        code: u16,
        description: String,
    },
    #[error(
        "reader silent for {silent_ms} ms although asked for a keepalive every {keepalive_ms} ms"
    )]
    Silent { silent_ms: u128, keepalive_ms: u128 },
    #[error("reader closed the connection")]
    Closed,
    #[error("connection I/O: {0}")]
    Io(#[from] std::io::Error),
    #[error("LLRP stream: {0}")]
    Llrp(#[from] LlrpError),
}

/// A running session: its status and a way to stop it cleanly.
#[derive(Debug)]
pub struct SessionHandle {
    pub status: SharedStatus,
    stop: Option<oneshot::Sender<()>>,
    task: JoinHandle<()>,
}

impl SessionHandle {
    /// Stops the ROSpec, closes the connection and waits for the task to end.
    pub async fn stop(mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        let _ = (&mut self.task).await;
    }

    /// Like `stop`, but a teardown still running after `limit` (a reader that stopped
    /// answering) is abandoned: the task is aborted, which closes the socket. Returns whether
    /// the teardown finished in time.
    pub async fn stop_within(mut self, limit: Duration) -> bool {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if timeout(limit, &mut self.task).await.is_ok() {
            return true;
        }
        self.task.abort();
        let _ = (&mut self.task).await;
        self.status.update(|s| s.state = SessionState::Stopped);
        false
    }
}

/// Spawns `run` on the current tokio runtime.
pub fn spawn(config: SessionConfig, reads: mpsc::Sender<DeviceRead>) -> SessionHandle {
    let status = SharedStatus::default();
    let (stop, stopped) = oneshot::channel::<()>();
    let task = tokio::spawn(run(config, reads, status.clone(), async move {
        let _ = stopped.await;
    }));
    SessionHandle {
        status,
        stop: Some(stop),
        task,
    }
}

/// Keeps a connection to the reader until `shutdown` completes or `reads` is closed.
pub async fn run(
    config: SessionConfig,
    reads: mpsc::Sender<DeviceRead>,
    status: SharedStatus,
    shutdown: impl Future<Output = ()>,
) {
    tokio::pin!(shutdown);
    let mut backoff = config.backoff_initial;
    loop {
        status.update(|s| s.state = SessionState::Connecting);
        let mut sink = Sink {
            reads: Some(&reads),
            status: &status,
            state: ReportState::default(),
        };
        match session(&config, &mut sink, shutdown.as_mut()).await {
            Outcome::Stopped => break,
            Outcome::Failed { error, streamed } => {
                tracing::warn!(reader = %config.address(), %error, "LLRP connection failed");
                status.update(|s| {
                    s.state = SessionState::Error;
                    s.last_error = Some(error.to_string());
                });
                if streamed {
                    backoff = config.backoff_initial;
                }
            }
        }
        // Jitter keeps many devices from reconnecting in lockstep.
        let delay = backoff.mul_f64(rand::thread_rng().gen_range(0.8..1.2));
        tokio::select! {
            () = sleep(delay) => {}
            () = shutdown.as_mut() => break,
        }
        backoff = (backoff * 2).min(config.backoff_max);
    }
    status.update(|s| s.state = SessionState::Stopped);
}

enum Outcome {
    Stopped,
    Failed { error: SessionError, streamed: bool },
}

/// One connection from connect to failure or shutdown.
async fn session(
    config: &SessionConfig,
    sink: &mut Sink<'_>,
    mut shutdown: std::pin::Pin<&mut impl Future<Output = ()>>,
) -> Outcome {
    let set_up = async {
        let mut connection = Connection::open(config).await?;
        let watchdog = connection.set_up(config, sink).await?;
        Ok::<_, SetupError>((connection, watchdog))
    };
    let (mut connection, watchdog) = tokio::select! {
        set_up = set_up => match set_up {
            Ok(ready) => ready,
            Err(SetupError::Session(error)) => return Outcome::Failed { error, streamed: false },
            Err(SetupError::ReceiverGone) => return Outcome::Stopped,
        },
        // Nothing runs yet that would need tearing down.
        () = shutdown.as_mut() => return Outcome::Stopped,
    };
    sink.status.update(|s| {
        s.state = SessionState::Connected;
        s.connections_total += 1;
    });
    tracing::info!(reader = %config.address(), "LLRP session streaming");
    match connection.stream(sink, watchdog, shutdown).await {
        StreamEnd::Shutdown => {
            connection.tear_down(config).await;
            Outcome::Stopped
        }
        StreamEnd::ReceiverGone => {
            connection.tear_down(config).await;
            Outcome::Stopped
        }
        StreamEnd::Failed(error) => Outcome::Failed {
            error,
            streamed: true,
        },
    }
}

#[derive(Debug)]
enum SetupError {
    Session(SessionError),
    ReceiverGone,
}

impl From<SessionError> for SetupError {
    fn from(error: SessionError) -> Self {
        SetupError::Session(error)
    }
}

enum StreamEnd {
    Shutdown,
    ReceiverGone,
    Failed(SessionError),
}

struct ReceiverGone;

/// Where reads go: the channel (none while tearing down), the status counters, and the
/// connection's absent-field state.
struct Sink<'a> {
    reads: Option<&'a mpsc::Sender<DeviceRead>>,
    status: &'a SharedStatus,
    state: ReportState,
}

impl Sink<'_> {
    async fn deliver(&mut self, tags: Vec<TagReport>) -> Result<(), ReceiverGone> {
        let Some(reads) = self.reads else {
            return Ok(());
        };
        let arrived = Utc::now();
        let mut delivered = 0u64;
        for tag in &tags {
            let read = match self.state.resolve(tag) {
                Ok(read) => read,
                Err(error) => {
                    tracing::debug!(%error, epc = %tag.epc.hex(), "tag report skipped");
                    continue;
                }
            };
            let timestamp = read
                .timestamp_utc_us
                .and_then(|us| i64::try_from(us).ok())
                .and_then(DateTime::from_timestamp_micros)
                .unwrap_or(arrived);
            let device_read = DeviceRead {
                epc_hex: read.epc.hex(),
                antenna_id: read.antenna_id,
                rssi_dbm: read.rssi_dbm,
                timestamp,
                channel_index: read.channel_index,
                phase_rad: read.phase_rad,
                doppler_hz: read.doppler_hz,
            };
            reads.send(device_read).await.map_err(|_| ReceiverGone)?;
            delivered += 1;
        }
        self.status.update(|s| {
            s.reads_total += delivered;
            s.last_report_at = Some(arrived);
        });
        Ok(())
    }
}

/// Silence longer than this ends the connection; `None` when the reader refused keepalives.
type Watchdog = Option<Duration>;

struct Connection {
    stream: TcpStream,
    splitter: FrameSplitter,
    read_buf: Box<[u8]>,
    next_message_id: u32,
    last_heard: Instant,
}

/// Connects to the configured host, only through addresses the allow-list holds.
async fn dial(config: &SessionConfig, address: &str) -> Result<TcpStream, SessionError> {
    let connect_error = |source| SessionError::Connect {
        address: address.to_owned(),
        source,
    };
    let Some(allowed) = &config.allowed else {
        return TcpStream::connect(address).await.map_err(connect_error);
    };
    let resolved: Vec<SocketAddr> = tokio::net::lookup_host(address)
        .await
        .map_err(connect_error)?
        .filter(|a| allowed.allows(a.ip()))
        .collect();
    if resolved.is_empty() {
        return Err(SessionError::NotAllowed {
            address: address.to_owned(),
        });
    }
    TcpStream::connect(resolved.as_slice())
        .await
        .map_err(connect_error)
}

impl Connection {
    async fn open(config: &SessionConfig) -> Result<Self, SessionError> {
        let address = config.address();
        let stream = match timeout(config.connect_timeout, dial(config, &address)).await {
            Ok(Ok(stream)) => stream,
            Ok(Err(error)) => return Err(error),
            Err(_) => {
                let after_ms = config.connect_timeout.as_millis();
                return Err(SessionError::ConnectTimeout { address, after_ms });
            }
        };
        stream.set_nodelay(true)?;
        let mut connection = Self {
            stream,
            splitter: FrameSplitter::new(config.max_message_len),
            read_buf: vec![0; READ_CHUNK].into_boxed_slice(),
            next_message_id: 1,
            last_heard: Instant::now(),
        };
        connection
            .await_connection_event(config.response_timeout)
            .await?;
        Ok(connection)
    }

    /// The reader speaks first: READER_EVENT_NOTIFICATION with a ConnectionAttemptEvent.
    async fn await_connection_event(&mut self, wait: Duration) -> Result<(), SessionError> {
        let deadline = Instant::now() + wait;
        loop {
            let (_, message) = self
                .next_message_by(deadline, "ConnectionAttemptEvent")
                .await?;
            match message {
                ReaderMessage::ReaderEventNotification(notification) => {
                    for event in notification.events {
                        if let ReaderEvent::ConnectionAttempt { status } = event {
                            if status == CONNECTION_SUCCESS {
                                return Ok(());
                            }
                            return Err(SessionError::Refused {
                                status,
                                reason: refusal(status),
                            });
                        }
                    }
                }
                ReaderMessage::Keepalive => {
                    self.send(&ClientMessage::KeepaliveAck).await.map(drop)?
                }
                _ => {}
            }
        }
    }

    /// READERS.md steps 2-5. Returns the silence limit for the streaming phase.
    async fn set_up(
        &mut self,
        config: &SessionConfig,
        sink: &mut Sink<'_>,
    ) -> Result<Watchdog, SetupError> {
        let capabilities = self
            .request(config, &ClientMessage::GetReaderCapabilities, sink)
            .await?;
        let general = match capabilities {
            ReaderMessage::GetReaderCapabilitiesResponse { status, general } => {
                check(&status, "GET_READER_CAPABILITIES")?;
                general
            }
            other => return Err(rejected_by(&other, "GET_READER_CAPABILITIES").into()),
        };
        let impinj = general
            .as_ref()
            .is_some_and(|g| g.manufacturer_pen == IMPINJ_PEN);
        sink.status.update(|s| s.reader = general);

        let mut impinj_rssi = false;
        if config.impinj_extensions && impinj {
            let answer = self
                .request(config, &ClientMessage::ImpinjEnableExtensions, sink)
                .await?;
            impinj_rssi = answer.status().is_some_and(LlrpStatus::is_success);
            if !impinj_rssi {
                tracing::warn!(
                    ?answer,
                    "Impinj extensions refused; using whole-dB PeakRSSI"
                );
            }
        }

        let keepalive_ms = u32::try_from(config.keepalive_period.as_millis()).unwrap_or(u32::MAX);
        let set_config = ClientMessage::SetReaderConfig {
            reset_to_factory_default: false,
            keepalive_period_ms: Some(keepalive_ms),
        };
        let answer = self.request(config, &set_config, sink).await?;
        let watchdog = if answer.status().is_some_and(LlrpStatus::is_success) {
            Some(config.keepalive_period * MISSED_KEEPALIVES)
        } else {
            tracing::warn!(
                ?answer,
                "reader refused keepalives; dead links are found by TCP only"
            );
            None
        };

        let rospec_id = config.rospec.rospec_id;
        let all = self
            .request(config, &ClientMessage::DeleteRoSpec { rospec_id: 0 }, sink)
            .await?;
        if !all.status().is_some_and(LlrpStatus::is_success) {
            // llrpkit's emulator refuses 0 = all; an absent ROSpec of ours is fine too.
            self.request(config, &ClientMessage::DeleteRoSpec { rospec_id }, sink)
                .await?;
        }

        let rospec = RoSpec {
            impinj_reports: impinj_rssi,
            ..config.rospec.clone()
        };
        let added = self
            .request(config, &ClientMessage::AddRoSpec(rospec), sink)
            .await?;
        require(&added, "ADD_ROSPEC")?;
        let enabled = self
            .request(config, &ClientMessage::EnableRoSpec { rospec_id }, sink)
            .await?;
        require(&enabled, "ENABLE_ROSPEC")?;
        let started = self
            .request(config, &ClientMessage::StartRoSpec { rospec_id }, sink)
            .await?;
        // With an Immediate trigger the ROSpec may be running already and START is refused.
        if config.rospec.start_trigger == StartTrigger::Null {
            require(&started, "START_ROSPEC")?;
        }
        Ok(watchdog)
    }

    /// READERS.md step 6: reports in, keepalives answered.
    async fn stream(
        &mut self,
        sink: &mut Sink<'_>,
        watchdog: Watchdog,
        mut shutdown: std::pin::Pin<&mut impl Future<Output = ()>>,
    ) -> StreamEnd {
        loop {
            let next = async {
                match watchdog {
                    Some(limit) => self
                        .next_message_by(self.last_heard + limit, "keepalive")
                        .await
                        .map_err(|error| match error {
                            SessionError::Timeout { .. } => SessionError::Silent {
                                silent_ms: limit.as_millis(),
                                keepalive_ms: (limit / MISSED_KEEPALIVES).as_millis(),
                            },
                            other => other,
                        }),
                    None => self.next_message().await,
                }
            };
            let message = tokio::select! {
                message = next => message,
                () = shutdown.as_mut() => return StreamEnd::Shutdown,
            };
            let message = match message {
                Ok((_, message)) => message,
                Err(error) => return StreamEnd::Failed(error),
            };
            match self.handle_unsolicited(message, sink).await {
                Ok(Some(error)) => return StreamEnd::Failed(error),
                Ok(None) => {}
                Err(ReceiverGone) => return StreamEnd::ReceiverGone,
            }
        }
    }

    /// READERS.md step 7; failures only get logged, the connection closes either way.
    async fn tear_down(&mut self, config: &SessionConfig) {
        let rospec_id = config.rospec.rospec_id;
        let status = SharedStatus::default();
        let mut discard = Sink {
            reads: None,
            status: &status,
            state: ReportState::default(),
        };
        for message in [
            ClientMessage::StopRoSpec { rospec_id },
            ClientMessage::DeleteRoSpec { rospec_id },
            ClientMessage::CloseConnection,
        ] {
            match self.request(config, &message, &mut discard).await {
                Ok(answer) => {
                    tracing::debug!(?message, status = ?answer.status(), "LLRP teardown step")
                }
                Err(error) => {
                    tracing::debug!(?error, ?message, "LLRP teardown step failed");
                    break;
                }
            }
        }
        let _ = self.stream.shutdown().await;
    }

    /// Sends `message` and waits for its answer: the response type with the same message id,
    /// or an ERROR_MESSAGE. Reports and keepalives arriving meanwhile are handled.
    async fn request(
        &mut self,
        config: &SessionConfig,
        message: &ClientMessage,
        sink: &mut Sink<'_>,
    ) -> Result<ReaderMessage, SetupError> {
        let id = self.send(message).await?;
        tracing::debug!(?message, id, "LLRP request");
        let Some(response_type) = message.response_type() else {
            return Ok(ReaderMessage::Other { message_type: 0 });
        };
        let deadline = Instant::now() + config.response_timeout;
        loop {
            let (header, answer) = self
                .next_message_by(deadline, response_name(message))
                .await?;
            let is_answer = header.message_id == id
                && (header.message_type == response_type
                    || matches!(answer, ReaderMessage::ErrorMessage { .. }));
            if is_answer {
                tracing::debug!(status = ?answer.status(), "LLRP response");
                return Ok(answer);
            }
            if let Some(error) = self
                .handle_unsolicited(answer, sink)
                .await
                .map_err(|_| SetupError::ReceiverGone)?
            {
                return Err(error.into());
            }
        }
    }

    /// Messages the reader sends on its own. `Ok(Some(error))` ends the connection.
    async fn handle_unsolicited(
        &mut self,
        message: ReaderMessage,
        sink: &mut Sink<'_>,
    ) -> Result<Option<SessionError>, ReceiverGone> {
        match message {
            ReaderMessage::RoAccessReport { tags } => sink.deliver(tags).await?,
            ReaderMessage::Keepalive => {
                if let Err(error) = self.send(&ClientMessage::KeepaliveAck).await {
                    return Ok(Some(error));
                }
            }
            ReaderMessage::ReaderEventNotification(notification) => {
                if notification.events.contains(&ReaderEvent::ConnectionClose) {
                    return Ok(Some(SessionError::Closed));
                }
                tracing::debug!(?notification, "reader event");
            }
            ReaderMessage::ErrorMessage { status } => {
                tracing::warn!(code = status.code, description = %status.description, "reader error message");
            }
            other => tracing::debug!(?other, "unsolicited LLRP message ignored"),
        }
        Ok(None)
    }

    async fn send(&mut self, message: &ClientMessage) -> Result<u32, SessionError> {
        let id = self.next_message_id;
        self.next_message_id = self.next_message_id.wrapping_add(1);
        self.stream.write_all(&message.encode(id)).await?;
        Ok(id)
    }

    async fn next_message_by(
        &mut self,
        deadline: Instant,
        awaited: &'static str,
    ) -> Result<(MessageHeader, ReaderMessage), SessionError> {
        let started = Instant::now();
        match timeout_at(deadline, self.next_message()).await {
            Ok(result) => result,
            Err(_) => Err(SessionError::Timeout {
                awaited,
                after_ms: (Instant::now() - started).as_millis(),
            }),
        }
    }

    /// The next decodable message. A frame whose body does not decode is logged and skipped;
    /// a framing error or EOF ends the connection.
    async fn next_message(&mut self) -> Result<(MessageHeader, ReaderMessage), SessionError> {
        loop {
            while let Some(frame) = self.splitter.next_frame()? {
                match ReaderMessage::decode(&frame.bytes) {
                    Ok(decoded) => return Ok(decoded),
                    Err(error) => {
                        tracing::warn!(%error, message_type = frame.header.message_type, "undecodable LLRP message skipped")
                    }
                }
            }
            let n = self.stream.read(&mut self.read_buf).await?;
            if n == 0 {
                return Err(SessionError::Closed);
            }
            self.last_heard = Instant::now();
            self.splitter.push(&self.read_buf[..n]);
        }
    }
}

fn check(status: &LlrpStatus, request: &'static str) -> Result<(), SessionError> {
    if status.is_success() {
        Ok(())
    } else {
        Err(SessionError::Rejected {
            request,
            code: status.code,
            description: status.description.clone(),
        })
    }
}

fn require(answer: &ReaderMessage, request: &'static str) -> Result<(), SessionError> {
    match answer.status() {
        Some(status) => check(status, request),
        None => Err(rejected_by(answer, request)),
    }
}

fn rejected_by(answer: &ReaderMessage, request: &'static str) -> SessionError {
    let description = format!("unexpected answer of type {}", answer.message_type());
    SessionError::Rejected {
        request,
        code: 0,
        description,
    }
}

fn response_name(message: &ClientMessage) -> &'static str {
    match message {
        ClientMessage::GetReaderCapabilities => "GET_READER_CAPABILITIES_RESPONSE",
        ClientMessage::SetReaderConfig { .. } => "SET_READER_CONFIG_RESPONSE",
        ClientMessage::AddRoSpec(_) => "ADD_ROSPEC_RESPONSE",
        ClientMessage::DeleteRoSpec { .. } => "DELETE_ROSPEC_RESPONSE",
        ClientMessage::EnableRoSpec { .. } => "ENABLE_ROSPEC_RESPONSE",
        ClientMessage::StartRoSpec { .. } => "START_ROSPEC_RESPONSE",
        ClientMessage::StopRoSpec { .. } => "STOP_ROSPEC_RESPONSE",
        ClientMessage::CloseConnection => "CLOSE_CONNECTION_RESPONSE",
        ClientMessage::ImpinjEnableExtensions => "IMPINJ_ENABLE_EXTENSIONS_RESPONSE",
        ClientMessage::KeepaliveAck | ClientMessage::EnableEventsAndReports => "response",
    }
}

/// ConnectionAttemptEvent statuses (LLRP 1.0.1 ConnectionAttemptStatusType).
fn refusal(status: u16) -> &'static str {
    match status {
        1 => "a reader-initiated connection already exists",
        2 => "another client is already connected",
        3 => "the reader gave a reason other than an existing connection",
        4 => "another connection was attempted",
        _ => "unknown status",
    }
}
