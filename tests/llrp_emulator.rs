//! The LLRP session against a real peer: llrpkit 0.3.0's reader emulator (`pip install
//! llrpkit==0.3.0`, Python >= 3.11), started as a subprocess on a free 127.0.0.1 port with
//! scripted per-antenna RSSI. See READERS.md for how the emulator behaves.

use std::collections::HashMap;
use std::net::TcpListener;
use std::time::Duration;

use tagsight::ingest::llrp::session::{
    self, DeviceRead, SessionConfig, SessionState, SharedStatus,
};
use tagsight::ingest::llrp::types::IMPINJ_PEN;
use tokio::sync::mpsc;
use tokio::time::{Instant, sleep, timeout};

#[path = "support/llrp_emulator.rs"]
mod llrp_emulator;

use llrp_emulator::{Emulator, require_llrpkit};

const TAG_A: &str = "E2000017010B016210000001";
const TAG_B: &str = "E2000017010B016210000002";

/// (EPC, antenna, scripted RSSI dBm): one entry per pair, all above the emulator's -72 dBm
/// visibility limit at 30 dBm.
const SCRIPT: [(&str, u16, f64); 3] = [(TAG_A, 1, -50.0), (TAG_A, 2, -62.0), (TAG_B, 3, -58.0)];

/// RUST_LOG=tagsight=debug shows the session's steps.
fn log_and_require_llrpkit() {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_test_writer()
        .try_init();
    require_llrpkit();
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn fast_config(port: u16) -> SessionConfig {
    SessionConfig {
        keepalive_period: Duration::from_millis(500),
        response_timeout: Duration::from_secs(3),
        backoff_initial: Duration::from_millis(100),
        backoff_max: Duration::from_millis(500),
        ..SessionConfig::new("127.0.0.1", port)
    }
}

async fn wait_for(
    status: &SharedStatus,
    what: &str,
    within: Duration,
    ok: impl Fn(&session::SessionStatus) -> bool,
) {
    let deadline = Instant::now() + within;
    while !ok(&status.snapshot()) {
        assert!(
            Instant::now() < deadline,
            "{what} within {within:?}: status {:?}",
            status.snapshot()
        );
        sleep(Duration::from_millis(20)).await;
    }
}

async fn collect(
    reads: &mut mpsc::Receiver<DeviceRead>,
    for_how_long: Duration,
) -> Vec<DeviceRead> {
    let mut out = Vec::new();
    let deadline = Instant::now() + for_how_long;
    while let Ok(Some(read)) = timeout(
        deadline.saturating_duration_since(Instant::now()),
        reads.recv(),
    )
    .await
    {
        out.push(read);
    }
    out
}

fn check_reads_match_the_script(reads: &[DeviceRead]) {
    let mut by_pair: HashMap<(String, u16), Vec<f64>> = HashMap::new();
    for read in reads {
        by_pair
            .entry((read.epc_hex.clone(), read.antenna_id))
            .or_default()
            .push(read.rssi_dbm);
    }
    assert_eq!(
        by_pair.len(),
        SCRIPT.len(),
        "pairs seen: {:?}",
        by_pair.keys().collect::<Vec<_>>()
    );
    for (epc, antenna, scripted_dbm) in SCRIPT {
        let rssi = &by_pair[&(epc.to_string(), antenna)];
        assert!(
            rssi.len() >= 20,
            "{epc} on antenna {antenna}: only {} reads",
            rssi.len()
        );
        let mean = rssi.iter().sum::<f64>() / rssi.len() as f64;
        assert!(
            (mean - scripted_dbm).abs() <= 3.0,
            "{epc}/{antenna}: mean {mean} vs {scripted_dbm}"
        );
        // The emulator adds sigma 1.5 dB: 95% of reads lie within 3 dB.
        let near = rssi
            .iter()
            .filter(|r| (*r - scripted_dbm).abs() <= 3.0)
            .count();
        assert!(
            near * 10 >= rssi.len() * 9,
            "{epc}/{antenna}: {near} of {} within 3 dB",
            rssi.len()
        );
    }
    // Impinj's centi-dBm field was asked for and used: PeakRSSI alone is whole dB.
    assert!(
        reads.iter().any(|r| r.rssi_dbm.fract() != 0.0),
        "no sub-dB RSSI arrived"
    );
    // Reader timestamps, close to now.
    let now = chrono::Utc::now();
    assert!(
        reads
            .iter()
            .all(|r| (now - r.timestamp).num_seconds().abs() < 60)
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn session_streams_scripted_reads_and_reconnects_after_the_reader_dies() {
    log_and_require_llrpkit();
    let port = free_port();
    let emulator = Emulator::start(port, &SCRIPT);
    let (sender, mut reads) = mpsc::channel(4096);
    let handle = session::spawn(fast_config(port), sender);
    let status = handle.status.clone();

    wait_for(&status, "connected", Duration::from_secs(10), |s| {
        s.state == SessionState::Connected
    })
    .await;
    let first = collect(&mut reads, Duration::from_secs(2)).await;
    check_reads_match_the_script(&first);
    let snapshot = status.snapshot();
    assert!(snapshot.reads_total >= first.len() as u64);
    assert_eq!(
        snapshot.reader.as_ref().map(|r| r.manufacturer_pen),
        Some(IMPINJ_PEN)
    );
    assert_eq!(snapshot.connections_total, 1);

    // The reader dies: the status says so.
    emulator.kill();
    wait_for(
        &status,
        "error after the kill",
        Duration::from_secs(5),
        |s| s.state == SessionState::Error && s.last_error.is_some(),
    )
    .await;

    // It comes back on the same port: the session reconnects by itself.
    let emulator = Emulator::start(port, &SCRIPT);
    wait_for(&status, "reconnected", Duration::from_secs(10), |s| {
        s.state == SessionState::Connected && s.connections_total == 2
    })
    .await;
    let _stale = collect(&mut reads, Duration::from_millis(100)).await;
    let second = collect(&mut reads, Duration::from_secs(2)).await;
    check_reads_match_the_script(&second);

    handle.stop().await;
    assert_eq!(status.snapshot().state, SessionState::Stopped);
    drop(emulator);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_second_client_is_refused_and_says_why() {
    log_and_require_llrpkit();
    let port = free_port();
    let _emulator = Emulator::start(port, &SCRIPT);
    let (first_sender, _first_reads) = mpsc::channel(4096);
    let first = session::spawn(fast_config(port), first_sender);
    wait_for(
        &first.status,
        "first connected",
        Duration::from_secs(10),
        |s| s.state == SessionState::Connected,
    )
    .await;

    let (second_sender, _second_reads) = mpsc::channel(16);
    let second = session::spawn(fast_config(port), second_sender);
    wait_for(
        &second.status,
        "second refused",
        Duration::from_secs(10),
        |s| {
            s.last_error
                .as_deref()
                .is_some_and(|e| e.contains("another client is already connected"))
        },
    )
    .await;
    assert_ne!(second.status.snapshot().state, SessionState::Connected);
    second.stop().await;

    // The first session kept streaming throughout.
    assert_eq!(first.status.snapshot().state, SessionState::Connected);
    first.stop().await;
}
