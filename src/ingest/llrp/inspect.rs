//! `tagsight inspect llrp HOST[:PORT]`: connect to a reader and print every tag read for a
//! while, then what each antenna heard, so an installer can check antennas and cabling before
//! mapping them to a site's readers.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::io::Write;
use std::time::Duration;

use chrono::SecondsFormat;
use thiserror::Error;
use tokio::sync::mpsc;
use tokio::time::{Instant, timeout_at};

use super::GeneralDeviceCapabilities;
use super::session::{self, DeviceRead, STOP_LIMIT, SessionConfig, SessionState};

#[derive(Debug, Error)]
pub enum InspectError {
    #[error("{target:?} is not HOST or HOST:PORT (an IPv6 address with a port is [ADDR]:PORT)")]
    Target { target: String },
    #[error("cannot reach the reader: {reason}")]
    Connect { reason: String },
    #[error("writing the reads: {0}")]
    Output(#[from] std::io::Error),
}

/// The session settings for `HOST`, `HOST:PORT`, `[IPV6]:PORT` or a bare IPv6 address; the
/// port defaults to LLRP's 5084.
pub fn target_config(target: &str) -> Result<SessionConfig, InspectError> {
    let invalid = || InspectError::Target {
        target: target.to_owned(),
    };
    let (host, port) = if let Some(rest) = target.strip_prefix('[') {
        let (host, after) = rest.split_once(']').ok_or_else(invalid)?;
        match after {
            "" => (host, None),
            _ => (host, Some(after.strip_prefix(':').ok_or_else(invalid)?)),
        }
    } else {
        match target.split_once(':') {
            // More than one colon and no brackets: a bare IPv6 address.
            Some((_, rest)) if rest.contains(':') => (target, None),
            Some((host, port)) => (host, Some(port)),
            None => (target, None),
        }
    };
    if host.is_empty() || host.chars().any(char::is_whitespace) {
        return Err(invalid());
    }
    let port = match port {
        None => session::LLRP_PORT,
        Some(port) => port.parse().ok().filter(|&p| p > 0).ok_or_else(invalid)?,
    };
    Ok(SessionConfig::new(host, port))
}

/// What one antenna heard.
#[derive(Debug, Clone, PartialEq)]
pub struct AntennaSummary {
    pub antenna_id: u16,
    pub reads: u64,
    pub tags: usize,
    pub mean_rssi_dbm: f64,
    pub min_rssi_dbm: f64,
    pub max_rssi_dbm: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct InspectSummary {
    /// `host:port` as connected to.
    pub address: String,
    pub reader: Option<GeneralDeviceCapabilities>,
    /// From the first connection to the end.
    pub listened: Duration,
    pub reads_total: u64,
    pub distinct_tags: usize,
    /// Ordered by antenna id.
    pub antennas: Vec<AntennaSummary>,
    /// More than one when the link dropped and the session reconnected.
    pub connections: u64,
    /// Why the link last dropped, if it did.
    pub last_error: Option<String>,
}

/// One printed line: EPC, antenna, RSSI and the reader's time (UTC, milliseconds).
pub fn read_line(read: &DeviceRead) -> String {
    format!(
        "{}  antenna {:>2}  {:>7.2} dBm  {}",
        read.epc_hex,
        read.antenna_id,
        read.rssi_dbm,
        read.timestamp.to_rfc3339_opts(SecondsFormat::Millis, true)
    )
}

/// Connects with `config`, prints each tag read as a line to `out` for `listen_for` from the
/// moment the reader accepted, then closes the connection cleanly and sums up. Fails when the
/// first connection attempt fails; a drop afterwards is reconnected and reported in the summary.
pub async fn inspect(
    config: SessionConfig,
    listen_for: Duration,
    out: &mut impl Write,
) -> Result<InspectSummary, InspectError> {
    let address = format!("{}:{}", config.host, config.port);
    let (sender, mut reads) = mpsc::channel(4096);
    let session = session::spawn(config, sender);
    let mut status = session.status.watch();
    let connected = loop {
        let snapshot = status.borrow_and_update().clone();
        match snapshot.state {
            SessionState::Connected => break Ok(()),
            SessionState::Error | SessionState::Stopped => {
                break Err(InspectError::Connect {
                    reason: snapshot
                        .last_error
                        .unwrap_or_else(|| "the session ended".into()),
                });
            }
            SessionState::Connecting => {}
        }
        if status.changed().await.is_err() {
            break Err(InspectError::Connect {
                reason: "the session ended".into(),
            });
        }
    };
    if let Err(error) = connected {
        session.stop_within(STOP_LIMIT).await;
        return Err(error);
    }

    let started = Instant::now();
    let deadline = started + listen_for;
    let mut tally = Tally::default();
    let printed = loop {
        let read = match timeout_at(deadline, reads.recv()).await {
            Ok(Some(read)) => read,
            Ok(None) | Err(_) => break Ok(()),
        };
        if let Err(error) = writeln!(out, "{}", read_line(&read)).and_then(|()| out.flush()) {
            break Err(error);
        }
        tally.add(&read);
    };
    let listened = started.elapsed();
    let status = session.status.clone();
    session.stop_within(STOP_LIMIT).await;
    printed?;
    let status = status.snapshot();
    Ok(tally.summary(
        address,
        status.reader,
        listened,
        status.connections_total,
        status.last_error,
    ))
}

#[derive(Debug, Default)]
struct AntennaTally {
    reads: u64,
    sum_dbm: f64,
    min_dbm: f64,
    max_dbm: f64,
    tags: BTreeSet<String>,
}

#[derive(Debug, Default)]
struct Tally {
    antennas: BTreeMap<u16, AntennaTally>,
    tags: BTreeSet<String>,
    reads: u64,
}

impl Tally {
    fn add(&mut self, read: &DeviceRead) {
        self.reads += 1;
        if !self.tags.contains(&read.epc_hex) {
            self.tags.insert(read.epc_hex.clone());
        }
        let antenna = self
            .antennas
            .entry(read.antenna_id)
            .or_insert_with(|| AntennaTally {
                min_dbm: f64::INFINITY,
                max_dbm: f64::NEG_INFINITY,
                ..AntennaTally::default()
            });
        antenna.reads += 1;
        antenna.sum_dbm += read.rssi_dbm;
        antenna.min_dbm = antenna.min_dbm.min(read.rssi_dbm);
        antenna.max_dbm = antenna.max_dbm.max(read.rssi_dbm);
        if !antenna.tags.contains(&read.epc_hex) {
            antenna.tags.insert(read.epc_hex.clone());
        }
    }

    fn summary(
        self,
        address: String,
        reader: Option<GeneralDeviceCapabilities>,
        listened: Duration,
        connections: u64,
        last_error: Option<String>,
    ) -> InspectSummary {
        InspectSummary {
            address,
            reader,
            listened,
            reads_total: self.reads,
            distinct_tags: self.tags.len(),
            antennas: self
                .antennas
                .into_iter()
                .map(|(antenna_id, a)| AntennaSummary {
                    antenna_id,
                    reads: a.reads,
                    tags: a.tags.len(),
                    mean_rssi_dbm: a.sum_dbm / a.reads as f64,
                    min_rssi_dbm: a.min_dbm,
                    max_rssi_dbm: a.max_dbm,
                })
                .collect(),
            connections,
            last_error,
        }
    }
}

impl fmt::Display for InspectSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.address)?;
        if let Some(reader) = &self.reader {
            write!(
                f,
                ": manufacturer PEN {}, model {}, firmware {:?}, {} antennas",
                reader.manufacturer_pen, reader.model, reader.firmware_version, reader.max_antennas
            )?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "{} reads of {} tags in {:.1} s",
            self.reads_total,
            self.distinct_tags,
            self.listened.as_secs_f64()
        )?;
        if !self.antennas.is_empty() {
            writeln!(f, "antenna    reads  tags  mean dBm  min dBm  max dBm")?;
            for a in &self.antennas {
                writeln!(
                    f,
                    "{:>7}  {:>7}  {:>4}  {:>8.2}  {:>7.2}  {:>7.2}",
                    a.antenna_id, a.reads, a.tags, a.mean_rssi_dbm, a.min_rssi_dbm, a.max_rssi_dbm
                )?;
            }
        }
        if self.connections > 1 {
            writeln!(
                f,
                "the connection dropped and was re-established {} times; last error: {}",
                self.connections - 1,
                self.last_error.as_deref().unwrap_or("none")
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use chrono::DateTime;

    use super::*;

    #[test]
    fn targets_parse_with_the_llrp_port_by_default() {
        // (target, expected host and port); 5084 is IANA's LLRP port.
        let cases = [
            ("speedway-1", Some(("speedway-1", 5084))),
            ("10.0.0.7:5085", Some(("10.0.0.7", 5085))),
            ("[::1]:5084", Some(("::1", 5084))),
            ("[fe80::2]", Some(("fe80::2", 5084))),
            ("fe80::2", Some(("fe80::2", 5084))),
            ("host:", None),
            ("host:0", None),
            ("host:70000", None),
            (":5084", None),
            ("", None),
            ("[::1]5084", None),
            ("two words", None),
        ];
        for (target, expected) in cases {
            let got = target_config(target).ok().map(|c| (c.host, c.port));
            let expected = expected.map(|(h, p)| (h.to_owned(), p));
            assert_eq!(got, expected, "{target:?}");
        }
    }

    #[test]
    fn a_read_prints_epc_antenna_rssi_and_time() {
        let read = DeviceRead {
            epc_hex: "E2000017010B016210000001".into(),
            antenna_id: 2,
            rssi_dbm: -61.25,
            timestamp: DateTime::from_timestamp_millis(1_700_000_000_123).unwrap(),
            channel_index: None,
            phase_rad: None,
            doppler_hz: None,
        };
        // 1_700_000_000 s is 2023-11-14T22:13:20Z.
        assert_eq!(
            read_line(&read),
            "E2000017010B016210000001  antenna  2   -61.25 dBm  2023-11-14T22:13:20.123Z"
        );
    }

    #[test]
    fn the_tally_sums_up_per_antenna() {
        let read = |epc: &str, antenna_id, rssi_dbm| DeviceRead {
            epc_hex: epc.into(),
            antenna_id,
            rssi_dbm,
            timestamp: DateTime::from_timestamp_millis(0).unwrap(),
            channel_index: None,
            phase_rad: None,
            doppler_hz: None,
        };
        let mut tally = Tally::default();
        for r in [
            read("A1", 1, -50.0),
            read("A1", 1, -54.0),
            read("B2", 1, -58.0),
            read("B2", 3, -70.5),
        ] {
            tally.add(&r);
        }
        let summary = tally.summary("r:5084".into(), None, Duration::from_secs(1), 1, None);
        assert_eq!((summary.reads_total, summary.distinct_tags), (4, 2));
        assert_eq!(
            summary.antennas,
            vec![
                // (-50 - 54 - 58) / 3 = -54
                AntennaSummary {
                    antenna_id: 1,
                    reads: 3,
                    tags: 2,
                    mean_rssi_dbm: -54.0,
                    min_rssi_dbm: -58.0,
                    max_rssi_dbm: -50.0
                },
                AntennaSummary {
                    antenna_id: 3,
                    reads: 1,
                    tags: 1,
                    mean_rssi_dbm: -70.5,
                    min_rssi_dbm: -70.5,
                    max_rssi_dbm: -70.5
                },
            ]
        );
        let text = summary.to_string();
        assert!(text.contains("4 reads of 2 tags in 1.0 s"), "{text}");
        assert!(
            text.contains("      1        3     2    -54.00   -58.00   -50.00"),
            "{text}"
        );
    }

    #[tokio::test]
    async fn an_unreachable_reader_fails_with_the_reason() {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let mut out = Vec::new();
        let error = inspect(
            SessionConfig::new("127.0.0.1", port),
            Duration::from_secs(1),
            &mut out,
        )
        .await
        .unwrap_err();
        assert!(
            matches!(&error, InspectError::Connect { reason } if reason.contains("refused")),
            "{error}"
        );
        assert!(out.is_empty());
    }
}
