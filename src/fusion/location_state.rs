//! The location-state rule: an object's reported location is its freshest fix, except that a
//! coarse RFID estimate never replaces a fresh vision fix it agrees with.

use serde::{Deserialize, Serialize};

use crate::geometry::Position;

/// How long a vision fix outranks an RFID estimate that agrees with it. RFID windows are 1 s,
/// and a camera at 5 fps refreshes vision fixes five times in that span; a few seconds keeps a
/// still object at its precise position between frames without hiding a real move for long.
pub const VISION_PRECEDENCE_MS: i64 = 3_000;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FixSource {
    /// WKNN over RSSI fingerprints (about 1 m).
    Rfid,
    /// A detection back-projected with its depth pixels (about 0.1 m).
    Depth,
    /// A detection without depth, its foot point intersected with the floor.
    Rgb,
}

impl FixSource {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Rfid => "rfid",
            Self::Depth => "depth",
            Self::Rgb => "rgb",
        }
    }

    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "rfid" => Some(Self::Rfid),
            "depth" => Some(Self::Depth),
            "rgb" => Some(Self::Rgb),
            _ => None,
        }
    }

    pub fn is_vision(self) -> bool {
        !matches!(self, Self::Rfid)
    }
}

/// One position estimate of an object, world metres, timestamped in ms since the Unix epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocationFix {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub error_m: f64,
    pub source: FixSource,
    pub timestamp_ms: i64,
}

impl LocationFix {
    pub fn position(&self) -> Position {
        Position::new(self.x, self.y, self.z)
    }
}

/// Whether `candidate` becomes the object's location, given its `current` one and the site's
/// RFID error radius `delta_m`.
pub fn replaces(current: Option<&LocationFix>, candidate: &LocationFix, delta_m: f64) -> bool {
    let Some(current) = current else {
        return true;
    };
    if candidate.timestamp_ms < current.timestamp_ms {
        return false;
    }
    let vision_is_fresh = current.source.is_vision()
        && candidate.timestamp_ms - current.timestamp_ms <= VISION_PRECEDENCE_MS;
    let agrees = candidate.position().floor_distance_m(&current.position()) <= delta_m;
    !(candidate.source == FixSource::Rfid && vision_is_fresh && agrees)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fix(x: f64, source: FixSource, timestamp_ms: i64) -> LocationFix {
        LocationFix {
            x,
            y: 0.0,
            z: 0.0,
            error_m: 0.1,
            source,
            timestamp_ms,
        }
    }

    #[test]
    fn location_rule_cases() {
        use FixSource::*;
        let delta = 1.0;
        #[rustfmt::skip]
        let cases = [
            // (current, candidate, replaces?, why)
            (None, fix(0.0, Rfid, 0), true, "first fix is always taken"),
            (Some(fix(0.0, Rfid, 100)), fix(0.0, Rfid, 50), false, "older fixes never win"),
            (Some(fix(0.0, Rfid, 100)), fix(3.0, Rfid, 200), true, "fresher RFID replaces RFID"),
            (Some(fix(0.0, Depth, 100)), fix(0.5, Rfid, 1_000), false, "agreeing RFID keeps fresh vision"),
            (Some(fix(0.0, Depth, 100)), fix(2.5, Rfid, 1_000), true, "disagreeing RFID means it moved"),
            (Some(fix(0.0, Rgb, 100)), fix(0.5, Rfid, 100 + VISION_PRECEDENCE_MS + 1), true, "stale vision yields"),
            (Some(fix(0.0, Rfid, 100)), fix(0.2, Depth, 150), true, "vision replaces RFID"),
            (Some(fix(0.0, Depth, 100)), fix(0.1, Rgb, 150), true, "fresher vision replaces vision"),
        ];
        for (current, candidate, expected, why) in cases {
            assert_eq!(
                replaces(current.as_ref(), &candidate, delta),
                expected,
                "{why}"
            );
        }
    }
}
