//! Impinj IoT tag events into the tracker, whichever way they came: the site's webhook, a
//! device's webhook or the broker a reader in MQTT mode publishes to.

use std::collections::HashMap;

use chrono::Utc;

use super::readings::Route;
use super::{ServiceError, ServiceResult};
use crate::ingest::impinj::{ParsedEvents, TagEvent};
use crate::metrics::{Metrics, ReadingSource};
use crate::store::Device;
use crate::tracking::checks;
use crate::tracking::devices::DeviceRegistry;
use crate::tracking::{LiveReading, SiteRuntime};

/// What became of a body's events.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ingested {
    pub accepted: usize,
    /// Tag events whose device or antenna maps to no reader of the site.
    pub unknown: usize,
    /// Events that are not tag reads, or lack a field a tag read needs.
    pub ignored: usize,
}

/// Where the events go and who counts them.
pub struct Sink<'a> {
    pub route: &'a Route,
    pub devices: &'a DeviceRegistry,
    pub metrics: &'a Metrics,
    pub source: ReadingSource,
}

/// One device's share of a body.
#[derive(Default)]
struct DeviceCounts {
    reads: u64,
    unknown_epc: u64,
}

/// Validates every tag event (all or nothing: one bad event refuses the body, naming it),
/// feeds the tracker and counts each device's reads. `device_of` names the device an event
/// came from, or none when no device claims it.
pub async fn ingest<'d>(
    sink: &Sink<'_>,
    runtime: &SiteRuntime,
    parsed: &ParsedEvents,
    device_of: impl Fn(&TagEvent) -> Option<&'d Device>,
) -> ServiceResult<Ingested> {
    let now_ms = Utc::now().timestamp_millis();
    let mut readings = Vec::with_capacity(parsed.tags.len());
    let mut per_device: HashMap<i64, DeviceCounts> = HashMap::new();
    let mut unknown = 0;
    for (i, tag) in parsed.tags.iter().enumerate() {
        let reader = device_of(tag).and_then(|device| {
            let name = device.antennas.get(&tag.antenna_port)?;
            Some((device.id, runtime.reader_index(name)?))
        });
        let Some((device_id, reader)) = reader else {
            unknown += 1;
            continue;
        };
        let reading = reading(i, tag, reader, now_ms)?;
        let counts = per_device.entry(device_id).or_default();
        counts.reads += 1;
        if runtime.owner_of(&reading.epc).is_none() {
            counts.unknown_epc += 1;
        }
        readings.push(reading);
    }
    let summary = sink.route.ingest(runtime, &readings).await?;
    for (device_id, counts) in per_device {
        sink.devices.report(device_id, counts.reads, now_ms);
        sink.devices.count_unknown(device_id, counts.unknown_epc);
    }
    sink.metrics
        .readings_from(sink.source, summary.accepted as u64);
    Ok(Ingested {
        accepted: summary.accepted,
        unknown,
        ignored: parsed.ignored,
    })
}

/// The `i`th event as a reading, refused with its field's path when its EPC is not hex, its
/// RSSI is out of range, or it is dated ahead of the server's clock (it would outrank every
/// present fix).
fn reading(i: usize, tag: &TagEvent, reader: usize, now_ms: i64) -> ServiceResult<LiveReading> {
    let epc = checks::epc(&format!("[{i}].epcHex"), &tag.epc).map_err(ServiceError::invalid)?;
    checks::rssi(&format!("[{i}].peakRssiCdbm"), tag.rssi_dbm).map_err(ServiceError::invalid)?;
    let timestamp_ms = checks::not_future(
        &format!("[{i}].timestamp"),
        tag.timestamp.timestamp_millis(),
        now_ms,
    )
    .map_err(ServiceError::invalid)?;
    Ok(LiveReading {
        epc,
        reader,
        rssi_dbm: tag.rssi_dbm,
        timestamp_ms,
        doppler_hz: None,
        channel_index: None,
        phase_rad: tag.phase_rad,
    })
}

#[cfg(test)]
mod tests {
    use chrono::DateTime;

    use super::*;

    fn tag(epc: &str, rssi_dbm: f64, timestamp_ms: i64) -> TagEvent {
        TagEvent {
            hostname: "impinj-13-f8-f5".into(),
            antenna_port: 1,
            epc: epc.into(),
            rssi_dbm,
            timestamp: DateTime::from_timestamp_millis(timestamp_ms).unwrap(),
            phase_rad: Some(1.0),
        }
    }

    #[test]
    fn an_event_becomes_a_reading_in_the_canonical_spelling() {
        let now = 1_700_000_000_000;
        let got = reading(0, &tag("e2801190a5021f80055817ca", -65.5, now), 2, now).unwrap();
        assert_eq!(got.epc, "E2801190A5021F80055817CA");
        assert_eq!(
            (got.reader, got.rssi_dbm, got.timestamp_ms),
            (2, -65.5, now)
        );
        assert_eq!(got.phase_rad, Some(1.0));
    }

    #[test]
    fn bad_events_are_named_by_their_index_and_field() {
        let now = 1_700_000_000_000;
        let message = |tag: TagEvent| reading(3, &tag, 0, now).unwrap_err().to_string();
        assert!(message(tag("not hex", -60.0, now)).starts_with("[3].epcHex:"));
        assert!(message(tag("E280", 5.0, now)).starts_with("[3].peakRssiCdbm must be"));
        let future = message(tag("E280", -60.0, now + 3_600_000));
        assert!(
            future.starts_with("[3].timestamp is 3600 s ahead"),
            "{future}"
        );
        // Within the allowed drift the reading stands.
        assert!(reading(3, &tag("E280", -60.0, now + 1_000), 0, now).is_ok());
    }
}
