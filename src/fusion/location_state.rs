//! A location fix and where it came from: the unit the pipeline produces and the tracker
//! (`fusion::tracker`) folds over time.

use serde::{Deserialize, Serialize};

use crate::geometry::Position;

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
