//! An object's trained detector pair: a frontal and a side view detector sharing one HOG layout,
//! and the detection options they run with. Training (the simulator's sample sets, the API's
//! uploads) builds it; the per-frame pipeline runs it.

use serde::{Deserialize, Serialize};

use super::{DetectOptions, Grouping, HogParams, LinearSvm};

/// An object's two view detectors, sharing one HOG layout (and so one feature pyramid).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectDetector {
    pub params: HogParams,
    pub frontal: LinearSvm,
    pub side: LinearSvm,
    pub options: DetectOptions,
}

/// Default detection options for trained object detectors: OpenCV's multi-scale defaults with
/// non-maximum suppression, since one object is expected per region.
pub fn default_detect_options() -> DetectOptions {
    DetectOptions {
        grouping: Grouping::Nms { iou: 0.3 },
        ..DetectOptions::default()
    }
}
