//! The LLRP session against a scripted fake reader built from the codec: the exact flow of
//! READERS.md, batched reports with absent fields (which llrpkit's emulator never sends), a
//! reader that goes silent, and one that announces it is closing.

use std::time::Duration;

use tagsight::ingest::llrp::session::{self, SessionConfig, SessionState, SharedStatus};
use tagsight::ingest::llrp::{
    ClientMessage, Epc, EventTimestamp, FrameSplitter, GeneralDeviceCapabilities, LlrpStatus,
    ReaderEvent, ReaderEventNotification, ReaderMessage, RoSpec, TagReport,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::mpsc;
use tokio::time::{Instant, sleep, timeout};

/// What the fake reader does once the ROSpec is started.
#[derive(Clone, Copy)]
enum AfterStart {
    /// Sends a batched report, then nothing at all (no keepalives either).
    ReportThenSilence,
    /// Sends a batched report, then READER_EVENT_NOTIFICATION with ConnectionCloseEvent.
    ReportThenClose,
}

struct FakeReader {
    stream: TcpStream,
    splitter: FrameSplitter,
}

impl FakeReader {
    async fn send(&mut self, message: &ReaderMessage, id: u32) {
        self.stream.write_all(&message.encode(id)).await.unwrap();
    }

    async fn receive(&mut self) -> Option<(u32, ClientMessage)> {
        let mut buf = [0u8; 4096];
        loop {
            if let Some(frame) = self.splitter.next_frame().unwrap() {
                let (header, message) = ClientMessage::decode(&frame.bytes).unwrap();
                return Some((header.message_id, message));
            }
            let n = self.stream.read(&mut buf).await.ok()?;
            if n == 0 {
                return None;
            }
            self.splitter.push(&buf[..n]);
        }
    }
}

fn batched_report() -> ReaderMessage {
    let tag = |last: u8| Epc::from_bytes(&[0xE2, 0, 0, 0x17, 1, 0x0B, 1, 0x62, 0x10, 0, 0, last]);
    ReaderMessage::RoAccessReport {
        tags: vec![
            TagReport {
                antenna_id: Some(3),
                peak_rssi_dbm: Some(-64),
                first_seen_utc_us: Some(1_700_000_000_000_000),
                ..TagReport::new(tag(1))
            },
            // Absent AntennaID, PeakRSSI and timestamp: the same as the last (LLRP 13.2.3).
            TagReport::new(tag(2)),
            TagReport {
                antenna_id: Some(4),
                ..TagReport::new(tag(3))
            },
        ],
    }
}

/// Serves one connection and returns the client messages it received, in order.
async fn serve_one(listener: &TcpListener, after_start: AfterStart) -> Vec<ClientMessage> {
    let (stream, _) = listener.accept().await.unwrap();
    let mut reader = FakeReader {
        stream,
        splitter: FrameSplitter::default(),
    };
    let hello = ReaderMessage::ReaderEventNotification(ReaderEventNotification {
        timestamp: EventTimestamp::UtcUs(1),
        events: vec![ReaderEvent::ConnectionAttempt { status: 0 }],
    });
    reader.send(&hello, 0).await;
    let mut received = Vec::new();
    while let Some((id, message)) = reader.receive().await {
        received.push(message.clone());
        let ok = LlrpStatus::success();
        let answer = match &message {
            ClientMessage::GetReaderCapabilities => ReaderMessage::GetReaderCapabilitiesResponse {
                status: ok,
                general: Some(GeneralDeviceCapabilities {
                    max_antennas: 4,
                    can_set_antenna_properties: false,
                    has_utc_clock: true,
                    manufacturer_pen: 1, // not Impinj: no extensions asked for
                    model: 1,
                    firmware_version: "fake".into(),
                }),
            },
            other => ReaderMessage::Response {
                message_type: other.response_type().expect("the flow only sends requests"),
                status: ok,
            },
        };
        reader.send(&answer, id).await;
        if matches!(message, ClientMessage::StartRoSpec { .. }) {
            reader.send(&batched_report(), 1000).await;
            match after_start {
                AfterStart::ReportThenSilence => {
                    // Keep the socket open and say nothing until the client gives up.
                    while reader.receive().await.is_some() {}
                }
                AfterStart::ReportThenClose => {
                    let bye = ReaderMessage::ReaderEventNotification(ReaderEventNotification {
                        timestamp: EventTimestamp::UtcUs(2),
                        events: vec![ReaderEvent::ConnectionClose],
                    });
                    reader.send(&bye, 1001).await;
                }
            }
            break;
        }
    }
    received
}

async fn wait_for(status: &SharedStatus, what: &str, ok: impl Fn(&session::SessionStatus) -> bool) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while !ok(&status.snapshot()) {
        assert!(
            Instant::now() < deadline,
            "{what}: status {:?}",
            status.snapshot()
        );
        sleep(Duration::from_millis(10)).await;
    }
}

#[tokio::test]
async fn follows_the_flow_resolves_absent_fields_and_drops_a_silent_reader() {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = listener.local_addr().unwrap().port();
    let config = SessionConfig {
        keepalive_period: Duration::from_millis(200),
        backoff_initial: Duration::from_millis(50),
        backoff_max: Duration::from_millis(100),
        ..SessionConfig::new("127.0.0.1", port)
    };
    let (sender, mut reads) = mpsc::channel(64);
    let handle = session::spawn(config, sender);

    let flow = serve_one(&listener, AfterStart::ReportThenSilence).await;
    // READERS.md steps 2-5; DELETE_ROSPEC(0) succeeded so the ROSpec's own id is not deleted.
    assert_eq!(
        flow[..6],
        [
            ClientMessage::GetReaderCapabilities,
            ClientMessage::SetReaderConfig {
                reset_to_factory_default: false,
                keepalive_period_ms: Some(200)
            },
            ClientMessage::DeleteRoSpec { rospec_id: 0 },
            ClientMessage::AddRoSpec(RoSpec::default()),
            ClientMessage::EnableRoSpec { rospec_id: 1 },
            ClientMessage::StartRoSpec { rospec_id: 1 },
        ]
    );

    let mut got = Vec::new();
    for _ in 0..3 {
        let read = timeout(Duration::from_secs(5), reads.recv())
            .await
            .unwrap()
            .unwrap();
        got.push((
            read.epc_hex,
            read.antenna_id,
            read.rssi_dbm,
            read.timestamp.timestamp_micros(),
        ));
    }
    let t = 1_700_000_000_000_000;
    assert_eq!(
        got,
        vec![
            ("E2000017010B016210000001".to_string(), 3, -64.0, t),
            ("E2000017010B016210000002".to_string(), 3, -64.0, t),
            ("E2000017010B016210000003".to_string(), 4, -64.0, t),
        ]
    );

    // 3 x 200 ms without a byte: the link is declared dead and the session reconnects.
    let status = handle.status.clone();
    wait_for(&status, "silence detected", |s| {
        s.state == SessionState::Error
            && s.last_error
                .as_deref()
                .is_some_and(|e| e.contains("silent"))
    })
    .await;
    assert_eq!(status.snapshot().reads_total, 3);

    let second = serve_one(&listener, AfterStart::ReportThenClose).await;
    assert_eq!(second.len(), 6, "{second:?}");
    wait_for(&status, "reconnected and closed", |s| {
        s.connections_total == 2 && s.last_error.as_deref() == Some("reader closed the connection")
    })
    .await;
    assert_eq!(status.snapshot().reads_total, 6);
    handle.stop().await;
    assert_eq!(status.snapshot().state, SessionState::Stopped);
}

#[tokio::test]
async fn an_unreachable_reader_is_an_error_with_the_reason() {
    // A port nobody listens on: bind, note it, close.
    let port = TcpListener::bind("127.0.0.1:0")
        .await
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let (sender, _reads) = mpsc::channel(1);
    let handle = session::spawn(SessionConfig::new("127.0.0.1", port), sender);
    let status = handle.status.clone();
    wait_for(&status, "connection refused", |s| {
        s.state == SessionState::Error
            && s.last_error
                .as_deref()
                .is_some_and(|e| e.contains("refused"))
    })
    .await;
    handle.stop().await;
    assert_eq!(status.snapshot().state, SessionState::Stopped);
}

#[tokio::test]
async fn a_host_outside_the_allowed_networks_is_never_dialled() {
    use tagsight::ingest::network::Networks;
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = listener.local_addr().unwrap().port();
    let config = SessionConfig {
        allowed: Some(Networks::new(vec!["10.0.0.0/8".parse().unwrap()])),
        ..SessionConfig::new("127.0.0.1", port)
    };
    let (sender, _reads) = mpsc::channel(1);
    let handle = session::spawn(config, sender);
    let status = handle.status.clone();
    wait_for(&status, "a refusal before dialling", |s| {
        s.state == SessionState::Error
            && s.last_error
                .as_deref()
                .is_some_and(|e| e.contains("allowed device networks"))
    })
    .await;
    assert!(
        timeout(Duration::from_millis(200), listener.accept())
            .await
            .is_err(),
        "nothing connected"
    );
    handle.stop().await;
}
