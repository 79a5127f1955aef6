//! Leave-one-out evaluation of a survey, and the RoS half-width delta derived from it: the
//! p90 of the leave-one-out errors bounds the square searched around an RFID fix.

use serde::Serialize;

use super::locate::{FALLBACK_GRID_CELL_M, locate_sweep_excluding};
use super::sweep::{Sweep, evaluations};
use super::{Fix, LocateParams, ReferencePoint, Survey};
use crate::stats::{mean, percentile_linear, rmse};

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PointError {
    pub id: i64,
    pub x: f64,
    pub y: f64,
    pub est_x: f64,
    pub est_y: f64,
    /// Horizontal distance between the estimate and the true position.
    pub error_m: f64,
    /// The error the fix claimed for itself (its `error_m`), before calibration.
    pub claimed_m: f64,
}

impl PointError {
    /// How far `fix` landed from the reference point it located.
    pub(super) fn of(point: &ReferencePoint, fix: &Fix) -> Self {
        Self {
            id: point.id,
            x: point.x,
            y: point.y,
            est_x: fix.x,
            est_y: fix.y,
            error_m: fix.position().floor_distance_m(&point.position()),
            claimed_m: fix.error_m,
        }
    }
}

/// Statistics over the located points; all NaN when none could be located. Percentiles
/// interpolate linearly between order statistics (numpy's default), so p50 is the usual median.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    pub rmse_m: f64,
    pub mean_m: f64,
    pub p50_m: f64,
    pub p90_m: f64,
    pub max_m: f64,
    pub points: Vec<PointError>,
    /// Reference points that could not be located from the rest (too few shared readers, no
    /// other position, or invalid parameters): left out of the statistics.
    pub skipped: usize,
}

/// Locates every reference point from the others. All points at the held-out point's position are
/// left out with it, since a site keeps one survey per tag orientation at each position. Points run
/// in parallel; the result does not depend on the thread count.
pub fn leave_one_out(survey: &Survey, params: &LocateParams) -> Evaluation {
    leave_one_out_sweep(survey, std::slice::from_ref(params))
        .pop()
        .expect("one evaluation per setting")
}

/// [`leave_one_out`] for each of `settings`, with one scan per held-out point and missing-reader
/// mode (see `sweep`).
pub fn leave_one_out_sweep(survey: &Survey, settings: &[LocateParams]) -> Vec<Evaluation> {
    use rayon::prelude::*;

    let sweep = Sweep::new(settings);
    let survey_points = survey.points();
    let per_point: Vec<Vec<Option<PointError>>> = survey_points
        .par_iter()
        .map(|held_out| {
            let at_held_out =
                |index: usize| survey_points[index].same_position(held_out.x, held_out.y);
            locate_sweep_excluding(survey, &held_out.rssi_dbm, &sweep, at_held_out)
                .into_iter()
                .map(|fix| Some(PointError::of(held_out, &fix.ok()?)))
                .collect()
        })
        .collect();
    evaluations(per_point, sweep.len())
}

impl Evaluation {
    /// The statistics of per-point results; `None` results count as skipped.
    pub fn from_results(results: Vec<Option<PointError>>) -> Self {
        let skipped = results.iter().filter(|r| r.is_none()).count();
        let points: Vec<PointError> = results.into_iter().flatten().collect();
        let mut errors: Vec<f64> = points.iter().map(|p| p.error_m).collect();
        errors.sort_by(f64::total_cmp);
        let (rmse_m, mean_m, p50_m, p90_m, max_m) = if errors.is_empty() {
            (f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN)
        } else {
            (
                rmse(&errors),
                mean(&errors),
                percentile_linear(&errors, 50.0),
                percentile_linear(&errors, 90.0),
                errors[errors.len() - 1],
            )
        };
        Evaluation {
            rmse_m,
            mean_m,
            p50_m,
            p90_m,
            max_m,
            points,
            skipped,
        }
    }
}

/// Bounds on the calibration factor: a survey whose leave-one-out asks for more or less than
/// these is too small or too regular to say, and an extreme factor would hide that.
pub const ERROR_SCALE_RANGE: (f64, f64) = (0.5, 5.0);
/// Located points a calibration needs; with fewer the factor is 1 (uncalibrated).
pub const MIN_CALIBRATION_POINTS: usize = 8;

/// The factor that makes a fix's claimed error cover its true error with probability
/// `coverage` on the survey's own held-out points: the `coverage` quantile of true / claimed.
/// A fix's claimed error is the neighbours' spread, which tracks the true error's scale but not
/// its level; leave-one-out supplies the level.
pub fn error_scale(evaluation: &Evaluation, coverage: f64) -> f64 {
    let mut ratios: Vec<f64> = evaluation
        .points
        .iter()
        .filter(|p| p.claimed_m > 0.0 && p.error_m.is_finite())
        .map(|p| p.error_m / p.claimed_m)
        .collect();
    if ratios.len() < MIN_CALIBRATION_POINTS {
        return 1.0;
    }
    ratios.sort_by(f64::total_cmp);
    let (low, high) = ERROR_SCALE_RANGE;
    percentile_linear(&ratios, coverage * 100.0).clamp(low, high)
}

/// The RoS half-width delta for a site of `width_m` x `length_m`: the leave-one-out p90 error,
/// clamped to [grid cell, half the site diagonal] (the grid cell wins if the two cross). With no
/// located point there is no evidence of accuracy, so delta is the widest: half the diagonal.
pub fn derive_delta_m(
    evaluation: &Evaluation,
    survey: &Survey,
    width_m: f64,
    length_m: f64,
) -> f64 {
    let half_diagonal_m = 0.5 * width_m.hypot(length_m);
    let grid_cell_m = survey.grid_cell_m().unwrap_or(FALLBACK_GRID_CELL_M);
    let p90_m = if evaluation.p90_m.is_nan() {
        half_diagonal_m
    } else {
        evaluation.p90_m
    };
    p90_m.min(half_diagonal_m).max(grid_cell_m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rfid::{MissingReaders, ReferencePoint, Weighting};

    const NAN: f32 = f32::NAN;

    fn survey(points: &[(f64, f64, &[f32])]) -> Survey {
        let mut survey = Survey::new((0..points[0].2.len()).map(|i| format!("r{i}")).collect());
        for (i, &(x, y, rssi)) in points.iter().enumerate() {
            survey
                .push(ReferencePoint {
                    id: i as i64,
                    x,
                    y,
                    z: 0.0,
                    rssi_dbm: rssi.to_vec(),
                })
                .unwrap();
        }
        survey
    }

    #[test]
    fn leave_one_out_by_hand() {
        // Four positions on a line 1 m apart, one reader, RSSI falling 10 dB per metre, K=1.
        // Each held-out point's nearest other fingerprint is 10 dB away at 1 m (ties: the earlier
        // point), so every error is 1 m.
        let s = survey(&[
            (0.0, 0.0, &[-40.0]),
            (1.0, 0.0, &[-50.0]),
            (2.0, 0.0, &[-60.0]),
            (3.0, 0.0, &[-70.0]),
        ]);
        let p = LocateParams {
            k: 1,
            weighting: Weighting::Idw,
            missing: MissingReaders::Fill { rssi_dbm: -90.0 },
        };
        let eval = leave_one_out(&s, &p);
        let estimates: Vec<f64> = eval.points.iter().map(|e| e.est_x).collect();
        assert_eq!(estimates, vec![1.0, 0.0, 1.0, 2.0]);
        assert_eq!(
            (
                eval.rmse_m,
                eval.mean_m,
                eval.p50_m,
                eval.p90_m,
                eval.max_m,
                eval.skipped
            ),
            (1.0, 1.0, 1.0, 1.0, 1.0, 0)
        );
    }

    #[test]
    fn leave_one_out_drops_every_survey_at_the_held_out_position() {
        // Two orientations at x = 0 with identical fingerprints, one point at x = 3. Held out, a
        // point at x = 0 must not match its twin: its estimate is x = 3, error 3 m.
        let s = survey(&[
            (0.0, 0.0, &[-40.0]),
            (0.0, 0.0, &[-40.0]),
            (3.0, 0.0, &[-70.0]),
        ]);
        let p = LocateParams {
            k: 1,
            ..LocateParams::default()
        };
        let p = LocateParams {
            missing: MissingReaders::Penalty {
                penalty_db: 10.0,
                min_shared: 1,
            },
            ..p
        };
        let eval = leave_one_out(&s, &p);
        let errors: Vec<f64> = eval.points.iter().map(|e| e.error_m).collect();
        assert_eq!(errors, vec![3.0, 3.0, 3.0]);
    }

    #[test]
    fn points_that_cannot_be_located_are_counted() {
        // Point 2 shares no heard reader with the others: skipped; the rest locate each other.
        let s = survey(&[
            (0.0, 0.0, &[-40.0, NAN]),
            (1.0, 0.0, &[-45.0, NAN]),
            (5.0, 0.0, &[NAN, -60.0]),
        ]);
        let p = LocateParams {
            k: 1,
            weighting: Weighting::Idw,
            missing: MissingReaders::Penalty {
                penalty_db: 10.0,
                min_shared: 1,
            },
        };
        let eval = leave_one_out(&s, &p);
        assert_eq!(eval.skipped, 1);
        assert_eq!(
            eval.points.iter().map(|e| e.id).collect::<Vec<_>>(),
            vec![0, 1]
        );
        // A single position has nothing to be located from.
        let alone = survey(&[(0.0, 0.0, &[-40.0])]);
        let eval = leave_one_out(&alone, &p);
        assert_eq!((eval.skipped, eval.points.len()), (1, 0));
        assert!(eval.rmse_m.is_nan() && eval.p90_m.is_nan());
    }

    fn with_ratios(ratios: &[f64]) -> Evaluation {
        let results = ratios
            .iter()
            .enumerate()
            .map(|(i, &ratio)| {
                Some(PointError {
                    id: i as i64,
                    x: 0.0,
                    y: 0.0,
                    est_x: ratio * 0.5,
                    est_y: 0.0,
                    error_m: ratio * 0.5,
                    claimed_m: 0.5,
                })
            })
            .collect();
        Evaluation::from_results(results)
    }

    #[test]
    fn the_error_scale_makes_claims_cover_the_held_out_errors() {
        // True errors of 0.5 to 5 claimed errors: 68 % of them are within 3.56 claims.
        let ratios: Vec<f64> = (1..=10).map(|i| f64::from(i) * 0.5).collect();
        let scale = error_scale(&with_ratios(&ratios), 0.68);
        assert!((scale - 3.56).abs() < 1e-9, "{scale}");
        let covered = ratios.iter().filter(|&&r| r <= scale).count();
        assert_eq!(covered, 7);
        // Too few points: uncalibrated. Extreme ratios: clamped.
        assert_eq!(error_scale(&with_ratios(&ratios[..5]), 0.68), 1.0);
        assert_eq!(
            error_scale(&with_ratios(&[50.0; 10]), 0.68),
            ERROR_SCALE_RANGE.1
        );
        assert_eq!(
            error_scale(&with_ratios(&[0.01; 10]), 0.68),
            ERROR_SCALE_RANGE.0
        );
    }

    #[test]
    fn delta_is_the_p90_clamped_to_grid_and_half_diagonal() {
        // Survey grid: positions 0, 1, 2 m on a line -> grid cell 1 m. Site 6 x 8 m -> half
        // diagonal 5 m.
        let s = survey(&[
            (0.0, 0.0, &[-40.0]),
            (1.0, 0.0, &[-50.0]),
            (2.0, 0.0, &[-60.0]),
        ]);
        let eval = |p90_m| Evaluation {
            rmse_m: 0.0,
            mean_m: 0.0,
            p50_m: 0.0,
            p90_m,
            max_m: 0.0,
            points: vec![],
            skipped: 0,
        };
        let cases = [(2.5, 2.5), (0.3, 1.0), (7.0, 5.0), (f64::NAN, 5.0)];
        for (p90_m, expected) in cases {
            assert_eq!(
                derive_delta_m(&eval(p90_m), &s, 6.0, 8.0),
                expected,
                "p90 {p90_m}"
            );
        }
        // A site smaller than its grid: the grid cell wins.
        assert_eq!(derive_delta_m(&eval(0.5), &s, 0.6, 0.8), 1.0);
    }
}
