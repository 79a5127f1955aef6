//! The paper's published figures (Nguyen, Tran, Vu, KSE 2016, section IV), printed beside ours.

use serde::Serialize;

/// One row of the paper's Table I: error range [0, max] and average error over its 18
/// positions, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperCase {
    pub case: usize,
    pub max_m: f64,
    pub mean_m: f64,
}

/// Table I: "1 [0-1.50] 0.77; 2 [0-3.12] 1.02; 3 [0-3.57] 1.15; 4 [0-1.73] 0.85".
pub const TABLE1: [PaperCase; 4] = [
    PaperCase {
        case: 1,
        max_m: 1.50,
        mean_m: 0.77,
    },
    PaperCase {
        case: 2,
        max_m: 3.12,
        mean_m: 1.02,
    },
    PaperCase {
        case: 3,
        max_m: 3.57,
        mean_m: 1.15,
    },
    PaperCase {
        case: 4,
        max_m: 1.73,
        mean_m: 0.85,
    },
];

/// Test positions of Table I ("we put the object at 18 positions").
pub const TABLE1_POSITIONS: usize = 18;

/// Table II: positions and object directions ("4 directions ... at 20 positions", Fig. 11).
pub const TABLE2_POSITIONS: usize = 20;
pub const TABLE2_DIRECTIONS: usize = 4;

/// Table II, "Only RFID": RMSE 1.02 m, precision and recall 100%.
pub const RFID_RMSE_M: f64 = 1.02;
pub const RFID_PRECISION_PERCENT: f64 = 100.0;
pub const RFID_RECALL_PERCENT: f64 = 100.0;

/// Table II, "Only RGB" (whole image): precision 72.86%, recall 98.68%, 1.038 s per frame.
pub const RGB_PRECISION_PERCENT: f64 = 72.86;
pub const RGB_RECALL_PERCENT: f64 = 98.68;
pub const RGB_TIME_S: f64 = 1.038;

/// Table II, "RFID+RGB-D": RMSE 0.16 m, precision 100%, recall 98.68%, 0.39 s per frame.
pub const FUSED_RMSE_M: f64 = 0.16;
pub const FUSED_PRECISION_PERCENT: f64 = 100.0;
pub const FUSED_RECALL_PERCENT: f64 = 98.68;
pub const FUSED_TIME_S: f64 = 0.39;

/// Section IV.B: average error against the four orientation surveys, used as delta.
pub const DELTA_M: f64 = 1.04;

/// Section IV.C: fused RMSE seen from the front (0.08 m) and from the back (0.30 m).
pub const FUSED_FRONT_RMSE_M: f64 = 0.08;
pub const FUSED_BACK_RMSE_M: f64 = 0.30;

/// Section III.E: training set sizes (168 frontal, 160 side, 600 negatives).
pub use crate::sim::samples::{
    PAPER_FRONTAL_POSITIVES as FRONTAL_POSITIVES, PAPER_NEGATIVES as NEGATIVES,
    PAPER_SIDE_POSITIVES as SIDE_POSITIVES,
};
