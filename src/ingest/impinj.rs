//! Impinj IoT Device Interface tag events (R700, R720), as webhook JSON arrays or NDJSON
//! streams (READERS.md). Plain parsing: mapping hostnames and antennas to readers is the
//! caller's.

use base64::Engine;
use chrono::{DateTime, Utc};
use serde::Deserialize;

/// Impinj reports RSSI in hundredths of a dBm.
pub const CENTI_DBM_PER_DBM: f64 = 100.0;

/// A reader's hostname as one spelling: mDNS shows `impinj-13-F8-F5.local` where the reader's
/// events say `impinj-13-f8-f5`, and both name the same reader.
pub fn normalize_hostname(hostname: &str) -> String {
    let host = hostname.trim().trim_end_matches('.').to_ascii_lowercase();
    match host.strip_suffix(".local") {
        Some(bare) if !bare.is_empty() => bare.to_owned(),
        _ => host,
    }
}

/// One tag sighting.
#[derive(Debug, Clone, PartialEq)]
pub struct TagEvent {
    pub hostname: String,
    pub antenna_port: u16,
    /// Upper-case hex.
    pub epc: String,
    pub rssi_dbm: f64,
    pub timestamp: DateTime<Utc>,
    /// `phaseAngle`, converted from degrees to radians in [0, 2π).
    pub phase_rad: Option<f64>,
}

/// What a body held.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParsedEvents {
    pub tags: Vec<TagEvent>,
    /// Events that are not tag inventory events (status, antenna, …) or lack a needed field.
    pub ignored: usize,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ImpinjError {
    #[error("line {line}: not JSON: {message}")]
    NotJson { line: usize, message: String },
    #[error("a webhook body must be a JSON array of events")]
    NotAnArray,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Event {
    timestamp: Option<DateTime<Utc>>,
    hostname: Option<String>,
    tag_inventory_event: Option<TagInventory>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct TagInventory {
    epc_hex: Option<String>,
    epc: Option<String>,
    antenna_port: Option<u16>,
    peak_rssi_cdbm: Option<i32>,
    last_seen_time: Option<DateTime<Utc>>,
    phase_angle: Option<f64>,
}

fn tag_event(value: serde_json::Value) -> Option<TagEvent> {
    let event: Event = serde_json::from_value(value).ok()?;
    let tag = event.tag_inventory_event?;
    let epc = match (tag.epc_hex, tag.epc) {
        (Some(hex), _) => hex.to_ascii_uppercase(),
        (None, Some(b64)) => {
            let bytes = base64::engine::general_purpose::STANDARD.decode(b64).ok()?;
            bytes.iter().map(|b| format!("{b:02X}")).collect()
        }
        (None, None) => return None,
    };
    Some(TagEvent {
        hostname: event.hostname?,
        antenna_port: tag.antenna_port?,
        epc,
        rssi_dbm: f64::from(tag.peak_rssi_cdbm?) / CENTI_DBM_PER_DBM,
        timestamp: tag.last_seen_time.or(event.timestamp)?,
        phase_rad: tag
            .phase_angle
            .filter(|degrees| degrees.is_finite())
            .map(|degrees| degrees.to_radians().rem_euclid(std::f64::consts::TAU)),
    })
}

fn collect(values: impl IntoIterator<Item = serde_json::Value>) -> ParsedEvents {
    let mut parsed = ParsedEvents::default();
    for value in values {
        match tag_event(value) {
            Some(tag) => parsed.tags.push(tag),
            None => parsed.ignored += 1,
        }
    }
    parsed
}

/// A webhook body (a JSON array of events).
pub fn parse_webhook(body: &[u8]) -> Result<ParsedEvents, ImpinjError> {
    let value: serde_json::Value =
        serde_json::from_slice(body).map_err(|e| ImpinjError::NotJson {
            line: e.line(),
            message: e.to_string(),
        })?;
    match value {
        serde_json::Value::Array(events) => Ok(collect(events)),
        _ => Err(ImpinjError::NotAnArray),
    }
}

/// An HTTP-stream body: one event per line; blank lines (the stream's CR-LF keepalives) skipped.
pub fn parse_ndjson(body: &[u8]) -> Result<ParsedEvents, ImpinjError> {
    let text = String::from_utf8_lossy(body);
    let mut values = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let value = serde_json::from_str(line).map_err(|e| ImpinjError::NotJson {
            line: index + 1,
            message: e.to_string(),
        })?;
        values.push(value);
    }
    Ok(collect(values))
}

/// Either form, told apart by the first non-blank byte.
pub fn parse_body(body: &[u8]) -> Result<ParsedEvents, ImpinjError> {
    match body.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'[') => parse_webhook(body),
        _ => parse_ndjson(body),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hostnames_match_whatever_their_case_and_mdns_suffix() {
        for spelling in [
            "impinj-13-F8-F5.local",
            "impinj-13-f8-f5",
            "IMPINJ-13-F8-F5.LOCAL.",
            " impinj-13-f8-f5.local ",
        ] {
            assert_eq!(
                normalize_hostname(spelling),
                "impinj-13-f8-f5",
                "{spelling:?}"
            );
        }
        assert_eq!(normalize_hostname("10.0.0.5"), "10.0.0.5");
        assert_eq!(normalize_hostname(".local"), ".local");
    }

    /// The event of READERS.md, from Impinj's documentation.
    const DOC_EVENT: &str = r#"{"timestamp":"2021-07-09T23:35:59.278427551Z","hostname":"impinj-13-f8-f5",
 "tagInventoryEvent":{"epcHex":"E2801190A5021F80055817CA","antennaPort":1,
  "peakRssiCdbm":-2650,"transmitPowerCdbm":3000}}"#;

    #[test]
    fn webhook_array_of_the_documented_event() {
        let parsed = parse_webhook(format!("[{DOC_EVENT}]").as_bytes()).unwrap();
        assert_eq!(parsed.ignored, 0);
        let tag = &parsed.tags[0];
        assert_eq!(tag.hostname, "impinj-13-f8-f5");
        assert_eq!(tag.antenna_port, 1);
        assert_eq!(tag.epc, "E2801190A5021F80055817CA");
        assert_eq!(tag.rssi_dbm, -26.5);
        assert_eq!(
            tag.timestamp.to_rfc3339(),
            "2021-07-09T23:35:59.278427551+00:00"
        );
    }

    #[test]
    fn ndjson_with_keepalives_base64_epc_and_last_seen() {
        let body = format!(
            "{}\r\n\r\n{}\r\n{}\n",
            DOC_EVENT.replace('\n', ""),
            r#"{"timestamp":"2021-07-09T23:36:00Z","hostname":"h","tagInventoryEvent":{"epc":"4oARkA==","antennaPort":2,"peakRssiCdbm":-7012,"lastSeenTime":"2021-07-09T23:35:59.9Z"}}"#,
            r#"{"timestamp":"2021-07-09T23:36:00Z","hostname":"h","inventoryStatusEvent":{"inventoryStatus":"running"}}"#,
        );
        let parsed = parse_body(body.as_bytes()).unwrap();
        assert_eq!(parsed.tags.len(), 2);
        assert_eq!(parsed.ignored, 1, "the status event");
        let second = &parsed.tags[1];
        assert_eq!(second.epc, "E2801190", "base64 4oARkA== is E2 80 11 90");
        assert_eq!(second.rssi_dbm, -70.12);
        assert_eq!(
            second.timestamp.to_rfc3339(),
            "2021-07-09T23:35:59.900+00:00",
            "lastSeenTime wins"
        );
    }

    #[test]
    fn malformed_bodies_are_errors() {
        assert!(matches!(
            parse_body(b"[{"),
            Err(ImpinjError::NotJson { .. })
        ));
        assert_eq!(parse_webhook(b"{}"), Err(ImpinjError::NotAnArray));
        assert!(matches!(
            parse_ndjson(b"{}\nnot json\n"),
            Err(ImpinjError::NotJson { line: 2, .. })
        ));
    }

    #[test]
    fn events_missing_fields_are_ignored() {
        let body = r#"[{"hostname":"h","tagInventoryEvent":{"epcHex":"AA","antennaPort":1}}]"#;
        let parsed = parse_webhook(body.as_bytes()).unwrap();
        assert_eq!((parsed.tags.len(), parsed.ignored), (0, 1));
    }
}
