//! What the cluster puts on NATS: subjects, headers and bodies, as plain functions over plain
//! data so both ends agree and tests can check them without a server.

use serde::{Deserialize, Serialize};

use super::ClusterError;
use crate::events::EventKey;
use crate::tracking::LiveReading;

/// The JetStream stream holding every site's readings and frames.
pub const STREAM: &str = "TAGSIGHT";
/// What the stream captures: readings and frames, never events.
pub const STREAM_SUBJECTS: [&str; 2] = ["tagsight.*.readings", "tagsight.*.frames"];
/// Every site's events, for the relay: plain NATS, not kept.
pub const ALL_EVENTS: &str = "tagsight.*.events";
/// A site whose devices changed (body: its id): plain NATS, for every instance's MQTT
/// subscriptions and the owner's LLRP sessions.
pub const DEVICES_CHANGED: &str = "tagsight.devices";
/// The lease bucket: `site.<id>` leases and `node.<instance>` presence keys.
pub const LEASE_BUCKET: &str = "tagsight_leases";
pub const SITE_KEY_PREFIX: &str = "site.";
pub const NODE_KEY_PREFIX: &str = "node.";
/// `device.<id>`: an LLRP device's status as the owner of its site sees it, for the others.
pub const DEVICE_KEY_PREFIX: &str = "device.";

/// Which instance published a message.
pub const ORIGIN: &str = "Tagsight-Origin";
/// Present when the publisher ran the message itself (it owned the site): only a successor's
/// replay uses it.
pub const PROCESSED: &str = "Tagsight-Processed";
pub const KEY: &str = "Tagsight-Key";
pub const OBJECTS: &str = "Tagsight-Objects";
pub const CAMERA: &str = "Tagsight-Camera";
pub const FRAME: &str = "Tagsight-Frame";
pub const MODE: &str = "Tagsight-Mode";
pub const CAPTURED_MS: &str = "Tagsight-Captured-Ms";
pub const RGB_LEN: &str = "Tagsight-Rgb-Len";

pub fn readings_subject(site_id: i64) -> String {
    format!("tagsight.{site_id}.readings")
}

pub fn frames_subject(site_id: i64) -> String {
    format!("tagsight.{site_id}.frames")
}

pub fn events_subject(site_id: i64) -> String {
    format!("tagsight.{site_id}.events")
}

/// Everything of one site in the stream, for its owner's consumer.
pub fn site_filter(site_id: i64) -> String {
    format!("tagsight.{site_id}.*")
}

pub fn device_key(device_id: i64) -> String {
    format!("{DEVICE_KEY_PREFIX}{device_id}")
}

pub fn site_key(site_id: i64) -> String {
    format!("{SITE_KEY_PREFIX}{site_id}")
}

pub fn node_key(instance: &str) -> String {
    format!("{NODE_KEY_PREFIX}{instance}")
}

/// The site a `site.<id>` key names.
pub fn site_of_key(key: &str) -> Option<i64> {
    key.strip_prefix(SITE_KEY_PREFIX)?.parse().ok()
}

/// The site and kind (`readings`, `frames`, `events`) of a subject of ours.
pub fn parse_subject(subject: &str) -> Option<(i64, &str)> {
    let mut parts = subject.split('.');
    let (Some("tagsight"), Some(site), Some(kind), None) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return None;
    };
    Some((site.parse().ok()?, kind))
}

/// Whether an owner's consumer should run a message: all of them except those it ran itself
/// when it received them.
pub fn should_process(origin: Option<&str>, processed: bool, me: &str) -> bool {
    !(processed && origin == Some(me))
}

/// One reading on the wire: the reader by name, since reader indices are an instance's own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireReading {
    pub epc: String,
    pub reader: String,
    pub rssi_dbm: f64,
    pub timestamp_ms: i64,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub doppler_hz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub channel_index: Option<u16>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub phase_rad: Option<f64>,
}

/// A batch of validated readings as JSON, naming readers through `reader_name`.
pub fn encode_readings<'a>(
    readings: &[LiveReading],
    reader_name: impl Fn(usize) -> &'a str,
) -> Vec<u8> {
    let wire: Vec<WireReading> = readings
        .iter()
        .map(|r| WireReading {
            epc: r.epc.clone(),
            reader: reader_name(r.reader).to_owned(),
            rssi_dbm: r.rssi_dbm,
            timestamp_ms: r.timestamp_ms,
            doppler_hz: r.doppler_hz,
            channel_index: r.channel_index,
            phase_rad: r.phase_rad,
        })
        .collect();
    serde_json::to_vec(&wire).expect("readings are plain data and always serialise")
}

/// A capture's share of a batch: reader and RSSI of each reading of `epc` (canonical hex).
pub fn capture_reads(body: &[u8], epc: &str) -> Result<Vec<(String, f64)>, ClusterError> {
    let wire: Vec<WireReading> =
        serde_json::from_slice(body).map_err(|e| ClusterError::Malformed(e.to_string()))?;
    Ok(wire
        .into_iter()
        .filter(|w| w.epc == epc)
        .map(|w| (w.reader, w.rssi_dbm))
        .collect())
}

/// The readings of a batch whose reader the site still has, and how many named one it lost.
pub fn decode_readings(
    body: &[u8],
    reader_index: impl Fn(&str) -> Option<usize>,
) -> Result<(Vec<LiveReading>, usize), ClusterError> {
    let wire: Vec<WireReading> =
        serde_json::from_slice(body).map_err(|e| ClusterError::Malformed(e.to_string()))?;
    let mut unknown = 0;
    let readings = wire
        .into_iter()
        .filter_map(|w| {
            let Some(reader) = reader_index(&w.reader) else {
                unknown += 1;
                return None;
            };
            Some(LiveReading {
                epc: w.epc,
                reader,
                rssi_dbm: w.rssi_dbm,
                timestamp_ms: w.timestamp_ms,
                doppler_hz: w.doppler_hz,
                channel_index: w.channel_index,
                phase_rad: w.phase_rad,
            })
        })
        .collect();
    Ok((readings, unknown))
}

/// `object:<id>` or `camera:<id>`.
pub fn encode_key(key: EventKey) -> String {
    match key {
        EventKey::Object(id) => format!("object:{id}"),
        EventKey::Camera(id) => format!("camera:{id}"),
    }
}

pub fn decode_key(text: &str) -> Option<EventKey> {
    let (kind, id) = text.split_once(':')?;
    let id = id.parse().ok()?;
    match kind {
        "object" => Some(EventKey::Object(id)),
        "camera" => Some(EventKey::Camera(id)),
        _ => None,
    }
}

pub fn encode_ids(ids: &[i64]) -> String {
    ids.iter().map(i64::to_string).collect::<Vec<_>>().join(",")
}

pub fn decode_ids(text: &str) -> Option<Vec<i64>> {
    if text.is_empty() {
        return Some(Vec::new());
    }
    text.split(',').map(|id| id.parse().ok()).collect()
}

/// What travels with a forwarded frame besides its images, whose bytes follow one another in
/// the body: the RGB image first, `rgb_len` bytes, then the depth image if any.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameMeta {
    pub camera_id: i64,
    /// The frame's row, made by the instance that received the upload.
    pub frame_id: i64,
    pub mode: String,
    pub captured_ms: i64,
    pub rgb_len: usize,
}

impl FrameMeta {
    pub fn headers(&self) -> [(&'static str, String); 5] {
        [
            (CAMERA, self.camera_id.to_string()),
            (FRAME, self.frame_id.to_string()),
            (MODE, self.mode.clone()),
            (CAPTURED_MS, self.captured_ms.to_string()),
            (RGB_LEN, self.rgb_len.to_string()),
        ]
    }

    /// Reads the headers through `get`; a missing or unparsable one is malformed.
    pub fn from_headers<'a>(get: impl Fn(&str) -> Option<&'a str>) -> Result<Self, ClusterError> {
        fn field<'a, T: std::str::FromStr>(
            get: &impl Fn(&str) -> Option<&'a str>,
            name: &str,
        ) -> Result<T, ClusterError> {
            get(name)
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| ClusterError::Malformed(format!("frame header {name}")))
        }
        Ok(Self {
            camera_id: field(&get, CAMERA)?,
            frame_id: field(&get, FRAME)?,
            mode: field(&get, MODE)?,
            captured_ms: field(&get, CAPTURED_MS)?,
            rgb_len: field(&get, RGB_LEN)?,
        })
    }

    /// Splits a body into the RGB image and the depth image, if any.
    pub fn split<'b>(&self, body: &'b [u8]) -> Result<(&'b [u8], Option<&'b [u8]>), ClusterError> {
        if self.rgb_len > body.len() {
            return Err(ClusterError::Malformed(format!(
                "a frame body of {} bytes cannot hold {} bytes of RGB",
                body.len(),
                self.rgb_len
            )));
        }
        let (rgb, depth) = body.split_at(self.rgb_len);
        Ok((rgb, (!depth.is_empty()).then_some(depth)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reading(epc: &str, reader: usize) -> LiveReading {
        LiveReading {
            epc: epc.into(),
            reader,
            rssi_dbm: -55.5,
            timestamp_ms: 1_700_000_000_123,
            doppler_hz: Some(1.5),
            channel_index: None,
            phase_rad: Some(0.25),
        }
    }

    #[test]
    fn subjects_and_keys_round_trip() {
        assert_eq!(readings_subject(3), "tagsight.3.readings");
        assert_eq!(parse_subject(&frames_subject(12)), Some((12, "frames")));
        assert_eq!(parse_subject(&events_subject(1)), Some((1, "events")));
        assert_eq!(parse_subject("tagsight.x.events"), None);
        assert_eq!(parse_subject("tagsight.1.events.more"), None);
        assert_eq!(parse_subject("other.1.events"), None);
        assert_eq!(site_of_key(&site_key(42)), Some(42));
        assert_eq!(site_of_key(&node_key("n1")), None);
        assert_eq!(site_of_key(&device_key(42)), None);
        assert_eq!(device_key(7), "device.7");
        assert_eq!(site_filter(5), "tagsight.5.*");
    }

    #[test]
    fn readings_travel_by_reader_name() {
        let names = ["r1", "r2"];
        let body = encode_readings(&[reading("E1", 1), reading("E2", 0)], |i| names[i]);
        // The receiving instance lists its readers in another order and lost none.
        let (back, unknown) = decode_readings(&body, |name| match name {
            "r2" => Some(0),
            "r1" => Some(1),
            _ => None,
        })
        .unwrap();
        assert_eq!(unknown, 0);
        assert_eq!((back[0].epc.as_str(), back[0].reader), ("E1", 0));
        assert_eq!((back[1].epc.as_str(), back[1].reader), ("E2", 1));
        assert_eq!(back[0].timestamp_ms, 1_700_000_000_123);
        assert_eq!(back[0].doppler_hz, Some(1.5));
        assert_eq!(back[0].phase_rad, Some(0.25));
        let (kept, unknown) = decode_readings(&body, |name| (name == "r1").then_some(0)).unwrap();
        assert_eq!((kept.len(), unknown), (1, 1));
        assert!(matches!(
            decode_readings(b"{not json", |_| Some(0)),
            Err(ClusterError::Malformed(_))
        ));
    }

    #[test]
    fn a_capture_takes_its_tags_reads_by_reader_name() {
        let names = ["r1", "r2"];
        let body = encode_readings(
            &[reading("E1", 1), reading("E2", 0), reading("E1", 0)],
            |i| names[i],
        );
        assert_eq!(
            capture_reads(&body, "E1").unwrap(),
            [("r2".to_owned(), -55.5), ("r1".to_owned(), -55.5)]
        );
        assert!(capture_reads(&body, "E3").unwrap().is_empty());
        assert!(capture_reads(b"[{", "E1").is_err());
    }

    #[test]
    fn an_owner_skips_only_what_it_ran_itself() {
        assert!(should_process(Some("b"), false, "a"));
        assert!(should_process(Some("b"), true, "a"));
        assert!(should_process(Some("a"), false, "a"));
        assert!(!should_process(Some("a"), true, "a"));
        assert!(should_process(None, true, "a"));
    }

    #[test]
    fn event_keys_and_ids_round_trip() {
        for key in [EventKey::Object(7), EventKey::Camera(3)] {
            assert_eq!(decode_key(&encode_key(key)), Some(key));
        }
        assert_eq!(decode_key("tag:1"), None);
        assert_eq!(decode_key("object:x"), None);
        assert_eq!(decode_ids(&encode_ids(&[1, 22, 3])), Some(vec![1, 22, 3]));
        assert_eq!(decode_ids(""), Some(vec![]));
        assert_eq!(decode_ids("1,,2"), None);
    }

    #[test]
    fn frame_metadata_round_trips_and_splits_the_body() {
        let meta = FrameMeta {
            camera_id: 4,
            frame_id: 99,
            mode: "fused".into(),
            captured_ms: 1_700_000_000_000,
            rgb_len: 3,
        };
        let headers = meta.headers();
        let get = |name: &str| {
            headers
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v.as_str())
        };
        assert_eq!(FrameMeta::from_headers(get).unwrap(), meta);
        assert_eq!(
            meta.split(b"rgbDEPTH").unwrap(),
            (&b"rgb"[..], Some(&b"DEPTH"[..]))
        );
        assert_eq!(meta.split(b"rgb").unwrap(), (&b"rgb"[..], None));
        assert!(meta.split(b"rg").is_err());
        assert!(FrameMeta::from_headers(|name| (name != FRAME).then_some("1")).is_err());
    }
}
