//! How a query is matched: neighbour count, weighting and the treatment of unheard readers.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::LocateError;

/// How the K nearest reference points are averaged (docs/ARCHITECTURE.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Weighting {
    /// Inverse distance, w_j ~ 1/(d_j + eps); an exact match (d = 0) is returned as is.
    #[default]
    Idw,
    /// Plain KNN: equal weights.
    Uniform,
    /// Algorithm 1 as printed: w_j = d_j / sum(d), so farther neighbours weigh more. Kept only so
    /// the evaluation can show what the misprint costs.
    Paper,
}

impl Weighting {
    pub fn as_str(self) -> &'static str {
        match self {
            Weighting::Idw => "idw",
            Weighting::Uniform => "uniform",
            Weighting::Paper => "paper",
        }
    }
}

impl fmt::Display for Weighting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown weighting {0:?}: expected idw, uniform or paper")]
pub struct ParseWeightingError(pub String);

impl FromStr for Weighting {
    type Err = ParseWeightingError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "idw" => Ok(Weighting::Idw),
            "uniform" => Ok(Weighting::Uniform),
            "paper" => Ok(Weighting::Paper),
            other => Err(ParseWeightingError(other.to_owned())),
        }
    }
}

/// A reader heard on one side only costs as much as a 10 dB mean mismatch over the shared readers.
/// Chosen on the Anyplace hotel surveys (tests/fixtures/anyplace-hotelpitt): leave-one-out mean
/// error, K=3 inverse distance, falls from 3.61 m (floor 0) / 3.62 m (floor 1) with the radiomap's
/// own -110 dBm fill to 2.39 m / 2.34 m at 10 dB; 5 dB gives 2.51 / 2.50, 20 dB 2.34 / 2.31.
pub const DEFAULT_PENALTY_DB: f64 = 10.0;

/// One shared reader only says how far the tag is from that reader (a ring); two are the least
/// that can place it, and the paper's site has exactly two antennas.
pub const DEFAULT_MIN_SHARED_READERS: usize = 2;

/// What a reader that heard nothing means (docs/ARCHITECTURE.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "lowercase")]
pub enum MissingReaders {
    /// Compare only readers heard on both sides (mean |difference|) and add `penalty_db` per reader
    /// heard on one side only. A reference point sharing fewer than `min_shared` heard readers with
    /// the query is not a candidate; `min_shared` is clamped to [1, number of readers], since a
    /// mean over no reader is undefined and a site cannot share more readers than it has.
    Penalty { penalty_db: f64, min_shared: usize },
    /// Replace "not heard" by `rssi_dbm` on both sides and take the plain L1 distance: the paper's
    /// rule with -90 dBm. `rssi_dbm` is rounded to f32, the precision of stored fingerprints.
    Fill { rssi_dbm: f64 },
}

impl Default for MissingReaders {
    fn default() -> Self {
        MissingReaders::Penalty {
            penalty_db: DEFAULT_PENALTY_DB,
            min_shared: DEFAULT_MIN_SHARED_READERS,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocateParams {
    /// Number of neighbours averaged; more than the candidates available means all of them.
    pub k: usize,
    pub weighting: Weighting,
    pub missing: MissingReaders,
}

impl Default for LocateParams {
    /// k = 4 is the API's default (docs/ARCHITECTURE.md).
    fn default() -> Self {
        LocateParams {
            k: 4,
            weighting: Weighting::Idw,
            missing: MissingReaders::default(),
        }
    }
}

impl LocateParams {
    /// Checks the parameters alone, so a caller can reject them before any query.
    pub fn validate(&self) -> Result<(), LocateError> {
        if self.k == 0 {
            return Err(LocateError::InvalidK);
        }
        match self.missing {
            MissingReaders::Penalty { penalty_db, .. }
                if !(penalty_db.is_finite() && penalty_db >= 0.0) =>
            {
                Err(LocateError::InvalidPenalty { penalty_db })
            }
            MissingReaders::Fill { rssi_dbm } if !rssi_dbm.is_finite() => {
                Err(LocateError::InvalidFill { rssi_dbm })
            }
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighting_round_trips_through_its_name() {
        for w in [Weighting::Idw, Weighting::Uniform, Weighting::Paper] {
            assert_eq!(w.to_string().parse::<Weighting>(), Ok(w));
            assert_eq!(serde_json::to_string(&w).unwrap(), format!("\"{w}\""));
        }
        assert_eq!(
            "IDW".parse::<Weighting>(),
            Err(ParseWeightingError("IDW".into()))
        );
    }

    #[test]
    fn missing_readers_serialises_with_a_mode_tag() {
        let json = serde_json::to_value(MissingReaders::Fill { rssi_dbm: -90.0 }).unwrap();
        assert_eq!(json, serde_json::json!({"mode": "fill", "rssi_dbm": -90.0}));
        let back: MissingReaders =
            serde_json::from_str(r#"{"mode":"penalty","penalty_db":4.0,"min_shared":3}"#).unwrap();
        assert_eq!(
            back,
            MissingReaders::Penalty {
                penalty_db: 4.0,
                min_shared: 3
            }
        );
    }

    #[test]
    fn validate_names_the_bad_parameter() {
        let ok = LocateParams::default();
        let cases = [
            (LocateParams { k: 0, ..ok }, Some(LocateError::InvalidK)),
            (
                LocateParams {
                    missing: MissingReaders::Penalty {
                        penalty_db: -1.0,
                        min_shared: 2,
                    },
                    ..ok
                },
                Some(LocateError::InvalidPenalty { penalty_db: -1.0 }),
            ),
            (
                LocateParams {
                    missing: MissingReaders::Fill {
                        rssi_dbm: f64::INFINITY,
                    },
                    ..ok
                },
                Some(LocateError::InvalidFill {
                    rssi_dbm: f64::INFINITY,
                }),
            ),
            (ok, None),
        ];
        for (params, expected) in cases {
            assert_eq!(params.validate().err(), expected, "{params:?}");
        }
    }
}
