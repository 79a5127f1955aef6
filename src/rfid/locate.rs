//! Weighted k-nearest-neighbour matching of a live RSSI vector against the survey.

use serde::Serialize;

use super::distance::Query;
use super::nearest::{Candidate, KNearest};
use super::survey::check_rssi;
use super::sweep::Sweep;
use super::{LocateError, LocateParams, Survey, Weighting};
use crate::geometry::Position;

/// Guards the inverse-distance division only: far below any RSSI resolution (readers report
/// 0.5-1 dB steps), so weights differ from the textbook 1/d by eps/d relative, under 1e-9 for
/// distances of 1 dB or more.
const IDW_EPS_DB: f64 = 1e-9;

/// A survey with a single position has no spacing; the paper's 0.4 m reference grid stands in.
pub(super) const FALLBACK_GRID_CELL_M: f64 = 0.4;

/// RMS distance from a uniformly random floor point to the nearest node of a square grid of
/// spacing s is s / sqrt(6): no fix from that grid is better than this on average.
pub(super) const GRID_QUANTISATION_RMS_PER_CELL: f64 = 0.408_248_290_463_863; // 1 / sqrt(6)

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Neighbor {
    pub fingerprint_id: i64,
    pub x: f64,
    pub y: f64,
    /// Penalty mode: mean |dB difference| plus penalties; Fill mode: L1 in dB.
    pub distance: f64,
    /// Normalised: the neighbours' weights sum to 1.
    pub weight: f64,
}

/// A floor position in world metres with its expected error.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fix {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// The neighbours' weighted RMS distance from the estimate, at least the survey grid's
    /// quantisation error (grid cell / sqrt(6)), so never 0.
    pub error_m: f64,
    /// Nearest first; ties in distance in survey order.
    pub neighbors: Vec<Neighbor>,
}

impl Fix {
    pub fn position(&self) -> Position {
        Position::new(self.x, self.y, self.z)
    }
}

/// Locates one live RSSI vector (indexed like `survey.readers()`, NaN = not heard).
pub fn locate(
    survey: &Survey,
    rssi_dbm: &[f32],
    params: &LocateParams,
) -> Result<Fix, LocateError> {
    params.validate()?;
    check_rssi(rssi_dbm, survey.readers().len())?;
    let query = Query::new(rssi_dbm, params.missing)?;
    let nearest = nearest(survey, &query, params.k, |_| false)?;
    Ok(fix_from(survey, &nearest, params.weighting))
}

/// [`locate`] over the reference points for which `excluded(index)` is false (leave-one-out),
/// under every setting of `sweep`, with one scan per missing-reader mode.
pub(super) fn locate_sweep_excluding(
    survey: &Survey,
    rssi_dbm: &[f32],
    sweep: &Sweep,
    excluded: impl Fn(usize) -> bool,
) -> Vec<Result<Fix, LocateError>> {
    if let Err(error) = check_rssi(rssi_dbm, survey.readers().len()) {
        return vec![Err(error); sweep.len()];
    }
    sweep.run(
        |missing, k_max| nearest(survey, &Query::new(rssi_dbm, missing)?, k_max, &excluded),
        |nearest, weighting| fix_from(survey, nearest, weighting),
    )
}

/// The k nearest candidates, nearest first.
fn nearest(
    survey: &Survey,
    query: &Query,
    k: usize,
    excluded: impl Fn(usize) -> bool,
) -> Result<Vec<Candidate>, LocateError> {
    let mut nearest = KNearest::new(k.min(survey.len()));
    query.scan(survey, excluded, |index, distance| {
        nearest.offer(index, distance)
    });
    nearest.into_sorted(query.needed_shared())
}

/// Normalised weights of the neighbours (nearest first), per weighting mode.
pub(super) fn weights(distances: &[f64], weighting: Weighting) -> Vec<f64> {
    let n = distances.len() as f64;
    let raw: Vec<f64> = match weighting {
        Weighting::Uniform => vec![1.0; distances.len()],
        Weighting::Idw if distances.contains(&0.0) => {
            // Exact matches are the answer (their mean if several), as in scikit-learn.
            distances
                .iter()
                .map(|&d| if d == 0.0 { 1.0 } else { 0.0 })
                .collect()
        }
        Weighting::Idw => distances.iter().map(|&d| 1.0 / (d + IDW_EPS_DB)).collect(),
        // All distances 0 leave the printed rule 0/0: every neighbour is equally right.
        Weighting::Paper if distances.iter().all(|&d| d == 0.0) => vec![1.0; distances.len()],
        Weighting::Paper => distances.to_vec(),
    };
    let total: f64 = raw.iter().sum();
    debug_assert!(total > 0.0 && n > 0.0);
    raw.into_iter().map(|w| w / total).collect()
}

fn fix_from(survey: &Survey, nearest: &[Candidate], weighting: Weighting) -> Fix {
    let distances: Vec<f64> = nearest.iter().map(|c| c.distance).collect();
    let weights = weights(&distances, weighting);
    let points = survey.points();
    let (mut x, mut y, mut z) = (0.0, 0.0, 0.0);
    for (candidate, &w) in nearest.iter().zip(&weights) {
        let point = &points[candidate.index];
        x += w * point.x;
        y += w * point.y;
        z += w * point.z;
    }
    let spread_sq: f64 = nearest
        .iter()
        .zip(&weights)
        .map(|(c, &w)| {
            let point = &points[c.index];
            w * ((point.x - x).powi(2) + (point.y - y).powi(2))
        })
        .sum();
    let floor_m =
        survey.grid_cell_m().unwrap_or(FALLBACK_GRID_CELL_M) * GRID_QUANTISATION_RMS_PER_CELL;
    let neighbors = nearest
        .iter()
        .zip(&weights)
        .map(|(c, &weight)| {
            let point = &points[c.index];
            Neighbor {
                fingerprint_id: point.id,
                x: point.x,
                y: point.y,
                distance: c.distance,
                weight,
            }
        })
        .collect();
    Fix {
        x,
        y,
        z,
        error_m: spread_sq.sqrt().max(floor_m),
        neighbors,
    }
}

/// Combines the fixes of an object's several tags (the paper's case 3): the mean position, with
/// the RMS spread of the tags' neighbourhoods around it, sqrt(mean(error_i^2 + |fix_i - mean|^2)).
/// Neighbours of all fixes are kept, their weights divided by the number of fixes.
pub fn mean_fix(fixes: &[Fix]) -> Option<Fix> {
    if fixes.is_empty() {
        return None;
    }
    let n = fixes.len() as f64;
    let x = fixes.iter().map(|f| f.x).sum::<f64>() / n;
    let y = fixes.iter().map(|f| f.y).sum::<f64>() / n;
    let z = fixes.iter().map(|f| f.z).sum::<f64>() / n;
    let second_moment = fixes
        .iter()
        .map(|f| f.error_m.powi(2) + (f.x - x).powi(2) + (f.y - y).powi(2))
        .sum::<f64>()
        / n;
    let mut neighbors: Vec<Neighbor> = fixes
        .iter()
        .flat_map(|f| {
            f.neighbors.iter().map(|nb| Neighbor {
                weight: nb.weight / n,
                ..nb.clone()
            })
        })
        .collect();
    neighbors.sort_by(|a, b| a.distance.total_cmp(&b.distance));
    Some(Fix {
        x,
        y,
        z,
        error_m: second_moment.sqrt(),
        neighbors,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rfid::{MissingReaders, ReferencePoint};

    const NAN: f32 = f32::NAN;
    const PENALTY: MissingReaders = MissingReaders::Penalty {
        penalty_db: 10.0,
        min_shared: 2,
    };

    fn survey(points: &[(f64, f64, &[f32])]) -> Survey {
        let readers = points[0].2.len();
        let mut survey = Survey::new((0..readers).map(|i| format!("r{i}")).collect());
        for (i, &(x, y, rssi)) in points.iter().enumerate() {
            survey
                .push(ReferencePoint {
                    id: 100 + i as i64,
                    x,
                    y,
                    z: 0.0,
                    rssi_dbm: rssi.to_vec(),
                })
                .unwrap();
        }
        survey
    }

    fn params(k: usize, weighting: Weighting, missing: MissingReaders) -> LocateParams {
        LocateParams {
            k,
            weighting,
            missing,
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    /// Three points on a line, 2 m apart; two readers.
    fn line() -> Survey {
        survey(&[
            (0.0, 0.0, &[-40.0, -80.0]),
            (2.0, 0.0, &[-50.0, -70.0]),
            (4.0, 0.0, &[-60.0, -60.0]),
        ])
    }

    #[test]
    fn weighting_modes_by_hand() {
        // Query [-44, -76]: Fill L1 distances 8, 12, 32 to points at x = 0, 2, 4.
        let query = [-44.0, -76.0];
        let fill = MissingReaders::Fill { rssi_dbm: -90.0 };
        let cases = [
            // Idw, k=2: weights 1/8 : 1/12 = 0.6 : 0.4 -> x = 0.4 * 2 = 0.8.
            (params(2, Weighting::Idw, fill), 0.8, vec![0.6, 0.4]),
            // Uniform, k=2: x = (0 + 2) / 2 = 1.
            (params(2, Weighting::Uniform, fill), 1.0, vec![0.5, 0.5]),
            // Paper, k=2: weights 8/20, 12/20 -> x = 0.6 * 2 = 1.2 (farther weighs more).
            (params(2, Weighting::Paper, fill), 1.2, vec![0.4, 0.6]),
            // Idw, k=3: 1/8 : 1/12 : 1/32 = 12 : 8 : 3 over 23 -> x = (16 + 12) / 23.
            (
                params(3, Weighting::Idw, fill),
                28.0 / 23.0,
                vec![12.0 / 23.0, 8.0 / 23.0, 3.0 / 23.0],
            ),
            // Penalty mode: mean distances 4, 6, 16 (half the L1): the same Idw weights as k=2.
            (params(2, Weighting::Idw, PENALTY), 0.8, vec![0.6, 0.4]),
        ];
        for (p, expected_x, expected_weights) in cases {
            let fix = locate(&line(), &query, &p).unwrap();
            assert!(
                close(fix.x, expected_x) && close(fix.y, 0.0),
                "{p:?}: {fix:?}"
            );
            let got: Vec<f64> = fix.neighbors.iter().map(|n| n.weight).collect();
            assert!(
                got.iter()
                    .zip(&expected_weights)
                    .all(|(a, b)| close(*a, *b)),
                "{p:?}: {got:?}"
            );
        }
    }

    #[test]
    fn exact_match_is_returned_as_is() {
        // Query equals the middle point: Idw returns it exactly, whatever k.
        let fix = locate(
            &line(),
            &[-50.0, -70.0],
            &params(3, Weighting::Idw, PENALTY),
        )
        .unwrap();
        assert_eq!((fix.x, fix.y), (2.0, 0.0));
        let weights: Vec<f64> = fix.neighbors.iter().map(|n| n.weight).collect();
        assert_eq!(weights, vec![1.0, 0.0, 0.0]);
        assert_eq!(fix.neighbors[0].fingerprint_id, 101);
    }

    #[test]
    fn several_exact_matches_give_their_mean() {
        // Two surveys with identical fingerprints at x = 0 and x = 4; a third point elsewhere.
        let s = survey(&[
            (0.0, 0.0, &[-40.0, -80.0]),
            (9.0, 9.0, &[-41.0, -80.0]),
            (4.0, 2.0, &[-40.0, -80.0]),
        ]);
        let fix = locate(&s, &[-40.0, -80.0], &params(3, Weighting::Idw, PENALTY)).unwrap();
        assert_eq!((fix.x, fix.y), (2.0, 1.0));
        // Spread of the two matches around their mean: sqrt(0.5 * 5 + 0.5 * 5) = sqrt(5).
        assert!(close(fix.error_m, 5f64.sqrt()), "{}", fix.error_m);
    }

    #[test]
    fn ties_are_broken_by_survey_order() {
        // Points 0 and 2 are both 5 dB (Fill L1) from the query; with k=1 the earlier one wins,
        // with k=2 both are taken and point 1 (20 dB) is left out.
        let s = survey(&[
            (1.0, 0.0, &[-45.0]),
            (5.0, 0.0, &[-70.0]),
            (3.0, 0.0, &[-55.0]),
        ]);
        let fill = MissingReaders::Fill { rssi_dbm: -90.0 };
        let one = locate(&s, &[-50.0], &params(1, Weighting::Idw, fill)).unwrap();
        assert_eq!((one.x, one.neighbors[0].fingerprint_id), (1.0, 100));
        let two = locate(&s, &[-50.0], &params(2, Weighting::Uniform, fill)).unwrap();
        let ids: Vec<i64> = two.neighbors.iter().map(|n| n.fingerprint_id).collect();
        assert_eq!(ids, vec![100, 102]);
        assert!(close(two.x, 2.0));
        // Reversing the survey order flips the k=1 winner: the rule is order, not position.
        let reversed = survey(&[
            (3.0, 0.0, &[-55.0]),
            (5.0, 0.0, &[-70.0]),
            (1.0, 0.0, &[-45.0]),
        ]);
        let one = locate(&reversed, &[-50.0], &params(1, Weighting::Idw, fill)).unwrap();
        assert_eq!(one.x, 3.0);
    }

    #[test]
    fn k_larger_than_the_survey_takes_every_candidate() {
        let fix = locate(
            &line(),
            &[-44.0, -76.0],
            &params(10, Weighting::Uniform, PENALTY),
        )
        .unwrap();
        assert_eq!(fix.neighbors.len(), 3);
        assert!(close(fix.x, 2.0));
    }

    #[test]
    fn missing_readers_change_the_neighbours() {
        // Point 0 hears readers 0 and 1 like the query but not reader 2, which the query hears;
        // point 1 hears all three, each 3 dB off.
        let s = survey(&[
            (0.0, 0.0, &[-50.0, -60.0, NAN]),
            (6.0, 0.0, &[-53.0, -63.0, -87.0]),
        ]);
        let query = [-50.0, -60.0, -90.0];
        // Penalty 10: point 0 scores 0 + 10 = 10, point 1 scores 3 -> point 1 is nearest.
        let penalty = locate(&s, &query, &params(1, Weighting::Idw, PENALTY)).unwrap();
        assert_eq!((penalty.x, penalty.neighbors[0].distance), (6.0, 3.0));
        // Penalty 2: point 0 scores 2 < 3 -> point 0.
        let mild = MissingReaders::Penalty {
            penalty_db: 2.0,
            min_shared: 2,
        };
        let fix = locate(&s, &query, &params(1, Weighting::Idw, mild)).unwrap();
        assert_eq!((fix.x, fix.neighbors[0].distance), (0.0, 2.0));
        // Fill -90: point 0 becomes [-50, -60, -90], an exact match.
        let fill = MissingReaders::Fill { rssi_dbm: -90.0 };
        let fix = locate(&s, &query, &params(2, Weighting::Idw, fill)).unwrap();
        assert_eq!(
            (fix.x, fix.neighbors[0].distance, fix.neighbors[1].distance),
            (0.0, 0.0, 9.0)
        );
    }

    #[test]
    fn too_few_shared_readers_is_unknown_not_a_guess() {
        // The query hears readers 1 and 2; each point shares at most one of them.
        let s = survey(&[
            (0.0, 0.0, &[-50.0, -60.0, NAN]),
            (6.0, 0.0, &[-53.0, NAN, -80.0]),
        ]);
        let query = [NAN, -60.0, -80.0];
        let err = locate(&s, &query, &params(3, Weighting::Idw, PENALTY)).unwrap_err();
        assert_eq!(
            err,
            LocateError::TooFewSharedReaders {
                shared: 1,
                needed: 2
            }
        );
        // With one shared reader allowed, the two points are candidates: distances 0 + 4 * 2 = 8
        // for each (one exact shared reader, two one-sided readers), a tie: uniform mean.
        let lenient = MissingReaders::Penalty {
            penalty_db: 4.0,
            min_shared: 1,
        };
        let fix = locate(&s, &query, &params(3, Weighting::Idw, lenient)).unwrap();
        assert!(close(fix.x, 3.0), "{fix:?}");
        // Fill mode has no minimum and always answers.
        assert!(
            locate(
                &s,
                &query,
                &params(3, Weighting::Idw, MissingReaders::Fill { rssi_dbm: -90.0 })
            )
            .is_ok()
        );
    }

    #[test]
    fn bad_inputs_are_named() {
        let s = line();
        let p = LocateParams::default();
        let cases = [
            (
                locate(&s, &[-50.0], &p),
                LocateError::WrongDimension {
                    expected: 2,
                    got: 1,
                },
            ),
            (
                locate(&s, &[-50.0, f32::INFINITY], &p),
                LocateError::InvalidRssi {
                    reader: 1,
                    rssi_dbm: f32::INFINITY,
                },
            ),
            (locate(&s, &[NAN, NAN], &p), LocateError::NoReadersHeard),
            (
                locate(&s, &[-50.0, -60.0], &LocateParams { k: 0, ..p }),
                LocateError::InvalidK,
            ),
            (
                locate(&Survey::new(vec!["a".into()]), &[-50.0], &p),
                LocateError::EmptySurvey,
            ),
        ];
        for (result, expected) in cases {
            assert_eq!(result.unwrap_err(), expected);
        }
    }

    #[test]
    fn error_is_the_weighted_spread_with_a_grid_floor() {
        // Uniform k=2 over x = 0 and 2: estimate 1, spread sqrt(0.5 * 1 + 0.5 * 1) = 1.
        let fix = locate(
            &line(),
            &[-44.0, -76.0],
            &params(2, Weighting::Uniform, PENALTY),
        )
        .unwrap();
        assert!(close(fix.error_m, 1.0));
        // An exact match has no spread: the floor is the 2 m grid / sqrt(6).
        let exact = locate(
            &line(),
            &[-40.0, -80.0],
            &params(2, Weighting::Idw, PENALTY),
        )
        .unwrap();
        assert!(close(exact.error_m, 2.0 / 6f64.sqrt()), "{}", exact.error_m);
    }

    #[test]
    fn mean_fix_by_hand() {
        let fix = |x, y, error_m| Fix {
            x,
            y,
            z: 0.5,
            error_m,
            neighbors: vec![Neighbor {
                fingerprint_id: 1,
                x,
                y,
                distance: x,
                weight: 1.0,
            }],
        };
        assert_eq!(mean_fix(&[]), None);
        let single = fix(1.0, 2.0, 0.5);
        assert_eq!(mean_fix(std::slice::from_ref(&single)), Some(single));
        // Tags at (0, 0) and (2, 0), errors 1 and 1: mean (1, 0), error sqrt(mean(1 + 1, 1 + 1)) = sqrt 2.
        let both = mean_fix(&[fix(0.0, 0.0, 1.0), fix(2.0, 0.0, 1.0)]).unwrap();
        assert_eq!((both.x, both.y, both.z), (1.0, 0.0, 0.5));
        assert!(close(both.error_m, 2f64.sqrt()));
        let weights: Vec<f64> = both.neighbors.iter().map(|n| n.weight).collect();
        assert_eq!(weights, vec![0.5, 0.5]);
    }
}
