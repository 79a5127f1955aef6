//! RFID fingerprint localization: a reference survey, WKNN matching with missing-reader handling,
//! per-tag reading windows, leave-one-out evaluation, reader drift from reference tags and the
//! plausible RSSI bounds.
//!
//! Plain synchronous Rust over plain data: the API and the store adapt it.

mod distance;
mod drift;
mod epc;
mod error;
mod evaluation;
mod field;
mod locate;
mod nearest;
mod params;
mod rssi;
mod survey;
mod sweep;
mod tune;
mod window;

pub use drift::{
    DRIFT_RESIDUALS_KEPT, DriftEstimator, MAX_DRIFT_DB, MIN_DRIFT_RESIDUALS, ReaderOffset,
    survey_rssi_at,
};
pub use epc::{InvalidEpc, MAX_EPC_HEX_DIGITS, normalize_epc};
pub use error::LocateError;
pub use evaluation::{
    ERROR_SCALE_RANGE, Evaluation, MIN_CALIBRATION_POINTS, PointError, derive_delta_m, error_scale,
    leave_one_out, leave_one_out_sweep,
};
pub use field::FieldModel;
pub use locate::{Fix, Neighbor, locate, mean_fix};
pub use params::{
    DEFAULT_MIN_SHARED_READERS, DEFAULT_PENALTY_DB, LocateParams, MissingReaders,
    ParseWeightingError, Weighting,
};
pub use rssi::{RSSI_MAX_DBM, RSSI_MIN_DBM, is_plausible_rssi_dbm};
pub use survey::{ReferencePoint, SAME_POSITION_TOLERANCE_M, Survey};
pub use tune::{
    CHANGE_DB_FLOOR, FILL_MARGIN_DB, LocateMethod, MatchSettings, TuneOutcome, TuneScore,
    survey_change_db, survey_fill_dbm, tune,
};
pub use window::{CaptureSummary, Reading, ReadingWindows};
