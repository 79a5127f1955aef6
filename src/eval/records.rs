//! What the Table II run records per frame: the RFID estimate, what each pipeline mode found
//! and how it scored, and why the fused pipeline missed. `localization` fills the records;
//! `summary`, `plots` and `report` read them.

use serde::Serialize;

use super::metrics::FrameVerdict;
use crate::fusion::FixSource;
use crate::fusion::pipeline::StageTimings;
use crate::geometry::PixelRect;

/// A floor estimate and its error against the truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    pub x: f64,
    pub y: f64,
    pub error_m: f64,
}

/// What one pipeline mode reported on one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeRecord {
    pub found: Option<FoundRecord>,
    /// Against the window-shaped ground truth (the headline criterion).
    pub verdict: FrameVerdict,
    /// Against the raw ground-truth box.
    pub verdict_raw_box: FrameVerdict,
    pub time_ms: f64,
    /// The pipeline's own stage times (RFID here is RoS1's construction, not locate).
    pub stages_ms: StageTimings,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FoundRecord {
    pub estimate: Estimate,
    pub source: FixSource,
    pub score: f32,
    pub bbox: PixelRect,
    pub ros1: PixelRect,
    pub ros2: Option<PixelRect>,
}

/// Everything measured on one placement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameRecord {
    pub index: usize,
    pub position: usize,
    pub x: f64,
    pub y: f64,
    pub yaw_deg: f64,
    pub view: &'static str,
    /// Angle between the object's front and the direction to the camera, 0 to 180 degrees.
    pub off_angle_deg: f64,
    pub observable: bool,
    pub truth_bbox: Option<PixelRect>,
    pub visible_fraction: f64,
    /// Share of the object's visible pixels with a depth measurement.
    pub depth_fraction: f64,
    pub rfid: Option<Estimate>,
    /// The error the RFID fix claimed for itself, uncalibrated.
    pub rfid_claimed_m: Option<f64>,
    pub rfid_time_ms: f64,
    pub rgb: ModeRecord,
    pub fused: ModeRecord,
    pub fused_paper_square: ModeRecord,
    /// Why the fused pipeline (object-volume RoS1) missed, when it did.
    pub fused_miss: Option<MissCause>,
}

/// The first stage of the fused pipeline that lost an object it should have found, from the
/// pipeline's own steps replayed with the same public functions (RoS1 from the RFID square,
/// RoS2 from depth segmentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MissCause {
    /// No RFID fix (no tag heard, or too few shared readers): nothing to search around.
    NoRfidFix,
    /// The delta-square around the fix is out of the camera's view.
    SquareOutOfView,
    /// RoS1 does not hold the object (RFID error beyond delta).
    Ros1MissesObject,
    /// Depth segmentation gave a RoS2 that does not hold the object (it kept something else);
    /// the pipeline searches RoS1 only when RoS2 gives no hit.
    Ros2MissesObject,
    /// RoS2 holds the object but is narrower than a window-shaped box around it (a side view's
    /// silhouette is a tenth as wide as tall, the 32x80 window four tenths), so no window at
    /// the object's scale fits in the region.
    Ros2NarrowerThanWindow,
    /// The object and a window around it fit in the searched region, and the detector's best
    /// window there still scored below the threshold or missed the box.
    Detector,
}
