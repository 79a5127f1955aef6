//! What can be wrong with a survey, a query or the matching parameters.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum LocateError {
    #[error("the survey has no reference point to match against")]
    EmptySurvey,
    /// Penalty mode: no reference point shares `needed` heard readers with the query. The answer
    /// is "unknown" rather than a guess.
    #[error(
        "no reference point shares at least {needed} heard readers with the query (best: {shared})"
    )]
    TooFewSharedReaders { shared: usize, needed: usize },
    #[error("the query hears no reader at all")]
    NoReadersHeard,
    #[error("an RSSI vector has {got} entries but the survey has {expected} readers")]
    WrongDimension { expected: usize, got: usize },
    #[error("k must be at least 1")]
    InvalidK,
    /// NaN means "not heard"; infinities are not RSSI values.
    #[error("reader {reader} has RSSI {rssi_dbm} dBm, which is not a finite value")]
    InvalidRssi { reader: usize, rssi_dbm: f32 },
    #[error("reference point {id} has a non-finite position")]
    InvalidPosition { id: i64 },
    #[error("penalty_db must be finite and not negative, got {penalty_db}")]
    InvalidPenalty { penalty_db: f64 },
    #[error("the fill RSSI must be finite, got {rssi_dbm} dBm")]
    InvalidFill { rssi_dbm: f64 },
}
