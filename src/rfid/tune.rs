//! Self-tuning: the matching settings that locate a site's own survey best.
//!
//! Every candidate is scored on survey data it was not fitted to: train on one survey and test
//! on another when the site has two or more (tag orientations, or days), else leave-one-out.
//! A point a candidate cannot locate costs half the survey's extent, so that a setting which
//! gives up on the hard points does not look accurate.

use serde::{Deserialize, Serialize};

use super::locate::locate_sweep_excluding;
use super::sweep::{Sweep, by_setting};
use super::{
    Evaluation, FieldModel, Fix, LocateError, LocateParams, MissingReaders, Survey, Weighting,
    leave_one_out_sweep,
};
use crate::stats::percentile_linear;

/// How a site turns a live RSSI vector into a position.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum LocateMethod {
    /// Weighted k nearest reference points.
    #[default]
    Wknn,
    /// The best cells of the interpolated per-reader field ([`FieldModel`]).
    Field,
}

impl LocateMethod {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Wknn => "wknn",
            Self::Field => "field",
        }
    }
}

impl std::str::FromStr for LocateMethod {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "wknn" => Ok(Self::Wknn),
            "field" => Ok(Self::Field),
            other => Err(format!("unknown method {other:?}: expected wknn or field")),
        }
    }
}

/// One complete setting of the matcher.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MatchSettings {
    pub method: LocateMethod,
    pub params: LocateParams,
}

/// How well a setting did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneScore {
    /// Mean error, with unlocated points at half the survey's extent, m.
    pub mean_m: f64,
    /// Median error of the located points, m.
    pub p50_m: f64,
    pub located: usize,
    pub total: usize,
}

/// What `tune` found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneOutcome {
    pub best: MatchSettings,
    pub best_score: TuneScore,
    pub current_score: TuneScore,
    /// `cross_survey` or `leave_one_out`.
    pub validation: &'static str,
    pub candidates: usize,
    /// Suggested fill for "not heard": the survey's weakest reading less a margin.
    pub fill_dbm: f64,
    /// Suggested tracker change threshold, dB: half the RSSI change of one survey spacing.
    pub change_db: f64,
}

/// Below the weakest RSSI a survey heard, "not heard" is this much weaker still: readers stop
/// reporting a few dB under their sensitivity, and the Anyplace radiomap pads by 10 to 15 dB.
pub const FILL_MARGIN_DB: f64 = 10.0;

/// Extra fill values tried beyond the first, each this much lower.
const FILL_STEP_DB: f64 = 10.0;

/// The weakest reading in the survey less [`FILL_MARGIN_DB`], or -100 dBm for an empty survey.
pub fn survey_fill_dbm(survey: &Survey) -> f64 {
    let weakest = survey
        .points()
        .iter()
        .flat_map(|p| p.rssi_dbm.iter().copied())
        .filter(|v| v.is_finite())
        .fold(f32::INFINITY, f32::min);
    if weakest.is_finite() {
        (f64::from(weakest) - FILL_MARGIN_DB).round()
    } else {
        -100.0
    }
}

/// Half the median RMS RSSI difference between reference points one spacing apart (at least
/// `floor_db`): a move of one spacing is what the tracker must notice.
pub fn survey_change_db(survey: &Survey, floor_db: f64) -> f64 {
    let Some(spacing) = survey.grid_cell_m() else {
        return floor_db;
    };
    let points = survey.points();
    let mut differences = Vec::new();
    for (i, a) in points.iter().enumerate() {
        for b in &points[i + 1..] {
            let d = (a.x - b.x).hypot(a.y - b.y);
            if d < 0.5 * spacing || d > 1.5 * spacing {
                continue;
            }
            let (sum, n) = a
                .rssi_dbm
                .iter()
                .zip(&b.rssi_dbm)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .fold((0.0, 0usize), |(s, n), (x, y)| {
                    (s + f64::from(x - y).powi(2), n + 1)
                });
            if n > 0 {
                differences.push((sum / n as f64).sqrt());
            }
        }
    }
    if differences.is_empty() {
        return floor_db;
    }
    differences.sort_by(f64::total_cmp);
    (0.5 * percentile_linear(&differences, 50.0)).max(floor_db)
}

/// The candidates searched: both methods, k from 1 to 8, two weightings, penalty with one or two
/// shared readers, and fills from the survey's own floor.
pub fn candidates(fill_dbm: f64) -> Vec<MatchSettings> {
    // The penalty mode as a site stores it, and fills stepping down from the survey's floor.
    let mut missing = vec![MissingReaders::default()];
    missing.extend((0..3).map(|i| MissingReaders::Fill {
        rssi_dbm: fill_dbm - FILL_STEP_DB * f64::from(i),
    }));
    let mut out = Vec::new();
    for method in [LocateMethod::Wknn, LocateMethod::Field] {
        let ks: &[usize] = match method {
            LocateMethod::Wknn => &[1, 2, 3, 4, 5, 6, 8],
            // The field's cells are dense: more of them average out its grid.
            LocateMethod::Field => &[1, 4, 8, 16],
        };
        let weightings: &[Weighting] = match method {
            LocateMethod::Wknn => &[Weighting::Idw, Weighting::Uniform],
            LocateMethod::Field => &[Weighting::Idw],
        };
        for &k in ks {
            for &weighting in weightings {
                for &missing in &missing {
                    out.push(MatchSettings {
                        method,
                        params: LocateParams {
                            k,
                            weighting,
                            missing,
                        },
                    });
                }
            }
        }
    }
    out
}

/// Scores each of `candidates` on `surveys` (one site's surveys, by name): cross-survey when
/// there are two or more, leave-one-out over their union otherwise. The candidates of each
/// method share one scan per point and missing-reader mode (see `sweep`).
fn score(
    surveys: &[Survey],
    union: &Survey,
    candidates: &[MatchSettings],
    field: Option<&FieldModel>,
) -> Vec<TuneScore> {
    // The field's candidates, and the rest, which are WKNN's (as are the field's when no field
    // could be fitted).
    let (on_field, on_survey): (Vec<usize>, Vec<usize>) = (0..candidates.len())
        .partition(|&i| candidates[i].method == LocateMethod::Field && field.is_some());
    let params = |indices: &[usize]| -> Vec<LocateParams> {
        indices.iter().map(|&i| candidates[i].params).collect()
    };
    let (field_params, survey_params) = (params(&on_field), params(&on_survey));
    let (field_errors, survey_errors) = if surveys.len() >= 2 {
        cross_survey_errors(surveys, &field_params, &survey_params)
    } else {
        let field_evaluations = match field {
            Some(field) if !field_params.is_empty() => {
                field.leave_one_out_sweep(union, &field_params)
            }
            _ => Vec::new(),
        };
        (
            field_evaluations.iter().map(errors_of).collect(),
            leave_one_out_sweep(union, &survey_params)
                .iter()
                .map(errors_of)
                .collect(),
        )
    };
    let extent = half_extent_m(union);
    let mut scores = vec![None; candidates.len()];
    for (indices, errors) in [(&on_field, field_errors), (&on_survey, survey_errors)] {
        for (&i, errors) in indices.iter().zip(errors) {
            scores[i] = Some(summarise(&errors, extent));
        }
    }
    scores
        .into_iter()
        .map(|score| score.expect("every candidate is scored"))
        .collect()
}

/// Located points' errors, m, with `None` for a point that could not be located.
type Errors = Vec<Option<f64>>;

/// A leave-one-out's errors, with its skipped points as `None`.
fn errors_of(evaluation: &Evaluation) -> Errors {
    let mut errors: Errors = evaluation.points.iter().map(|p| Some(p.error_m)).collect();
    errors.extend(std::iter::repeat_n(None, evaluation.skipped));
    errors
}

/// Every point of every survey located from each other survey: the errors per setting of the
/// field's settings (on each survey's own field) and of WKNN's.
fn cross_survey_errors(
    surveys: &[Survey],
    field_params: &[LocateParams],
    survey_params: &[LocateParams],
) -> (Vec<Errors>, Vec<Errors>) {
    use rayon::prelude::*;

    let (field_sweep, survey_sweep) = (Sweep::new(field_params), Sweep::new(survey_params));
    let fields: Vec<Option<FieldModel>> = surveys
        .iter()
        .map(|s| {
            if field_params.is_empty() {
                None
            } else {
                FieldModel::fit(s).ok()
            }
        })
        .collect();
    let pairs: Vec<(usize, usize)> = (0..surveys.len())
        .flat_map(|train| {
            (0..surveys.len())
                .filter(move |&test| test != train)
                .map(move |test| (train, test))
        })
        .collect();
    let per_point: Vec<(Errors, Errors)> = pairs
        .par_iter()
        .flat_map_iter(|&(train, test)| {
            let fields = &fields;
            let (field_sweep, survey_sweep) = (&field_sweep, &survey_sweep);
            surveys[test].points().iter().map(move |point| {
                let error = |fix: Result<Fix, LocateError>| {
                    fix.ok().map(|f| (f.x - point.x).hypot(f.y - point.y))
                };
                let on_survey = |sweep| {
                    locate_sweep_excluding(&surveys[train], &point.rssi_dbm, sweep, |_| false)
                };
                let field_fixes = match &fields[train] {
                    Some(field) => field.locate_sweep(&point.rssi_dbm, field_sweep, &[]),
                    None => on_survey(field_sweep),
                };
                (
                    field_fixes.into_iter().map(error).collect(),
                    on_survey(survey_sweep).into_iter().map(error).collect(),
                )
            })
        })
        .collect();
    let (field_rows, survey_rows): (Vec<_>, Vec<_>) = per_point.into_iter().unzip();
    (
        by_setting(field_rows, field_params.len()),
        by_setting(survey_rows, survey_params.len()),
    )
}

fn half_extent_m(survey: &Survey) -> f64 {
    let (mut min_x, mut min_y, mut max_x, mut max_y) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for p in survey.points() {
        min_x = min_x.min(p.x);
        min_y = min_y.min(p.y);
        max_x = max_x.max(p.x);
        max_y = max_y.max(p.y);
    }
    if min_x.is_finite() {
        0.5 * (max_x - min_x).hypot(max_y - min_y)
    } else {
        0.0
    }
}

fn summarise(errors: &[Option<f64>], unlocated_m: f64) -> TuneScore {
    let mut located: Vec<f64> = errors.iter().flatten().copied().collect();
    located.sort_by(f64::total_cmp);
    let total = errors.len();
    let sum: f64 = errors.iter().map(|e| e.unwrap_or(unlocated_m)).sum();
    TuneScore {
        mean_m: if total == 0 {
            f64::NAN
        } else {
            sum / total as f64
        },
        p50_m: if located.is_empty() {
            f64::NAN
        } else {
            percentile_linear(&located, 50.0)
        },
        located: located.len(),
        total,
    }
}

/// Searches the candidates and returns the best, with the current setting's score beside it.
pub fn tune(surveys: &[Survey], current: &MatchSettings) -> Result<TuneOutcome, LocateError> {
    let union = union_of(surveys)?;
    if union.is_empty() {
        return Err(LocateError::EmptySurvey);
    }
    let field = FieldModel::fit(&union).ok();
    let fill_dbm = survey_fill_dbm(&union);
    let candidates = candidates(fill_dbm);
    // The current setting is scored in the same sweep, as the last entry.
    let mut settings = candidates.clone();
    settings.push(*current);
    let mut scores = score(surveys, &union, &settings, field.as_ref());
    let current_score = scores.pop().expect("the current setting is scored");
    let (best, best_score) = candidates
        .iter()
        .copied()
        .zip(scores)
        .filter(|(_, s)| s.mean_m.is_finite())
        .min_by(|a, b| a.1.mean_m.total_cmp(&b.1.mean_m))
        .ok_or(LocateError::EmptySurvey)?;
    let (best, best_score) = if current_score.mean_m <= best_score.mean_m {
        (*current, current_score)
    } else {
        (best, best_score)
    };
    Ok(TuneOutcome {
        best,
        best_score,
        current_score,
        validation: if surveys.len() >= 2 {
            "cross_survey"
        } else {
            "leave_one_out"
        },
        candidates: candidates.len(),
        fill_dbm,
        change_db: survey_change_db(&union, CHANGE_DB_FLOOR),
    })
}

/// The tracker's change threshold is never set below this, dB: twice the 0.5 dB RSSI step of
/// readers, with a still tag's window-to-window wander on top.
pub const CHANGE_DB_FLOOR: f64 = 2.0;

fn union_of(surveys: &[Survey]) -> Result<Survey, LocateError> {
    let readers = surveys
        .first()
        .map(|s| s.readers().to_vec())
        .unwrap_or_default();
    let mut union = Survey::new(readers);
    for survey in surveys {
        for point in survey.points() {
            union.push(point.clone())?;
        }
    }
    Ok(union)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rfid::ReferencePoint;

    fn rssi(at: (f64, f64), x: f64, y: f64, bias: f64) -> f32 {
        (-45.0 - 22.0 * (at.0 - x).hypot(at.1 - y).max(0.2).log10() + bias) as f32
    }

    /// Two readers at the ends of a 4.8 x 2.4 m room; far cells go unheard by the far reader, as
    /// on the demo site, so penalty mode with two shared readers cannot locate them.
    fn survey(bias: f64) -> Survey {
        let readers = [(0.0, 1.2), (4.8, 1.2)];
        let mut survey = Survey::new(vec!["a".into(), "b".into()]);
        let mut id = 0;
        for i in 0..=12 {
            for j in 0..=6 {
                let (x, y) = (i as f64 * 0.4, j as f64 * 0.4);
                id += 1;
                let rssi_dbm = readers
                    .iter()
                    .map(|&r| {
                        let v = rssi(r, x, y, bias);
                        if v < -60.0 { f32::NAN } else { v }
                    })
                    .collect();
                survey
                    .push(ReferencePoint {
                        id,
                        x,
                        y,
                        z: 0.0,
                        rssi_dbm,
                    })
                    .unwrap();
            }
        }
        survey
    }

    #[test]
    fn tuning_never_ends_worse_than_the_current_setting_and_locates_every_point() {
        let current = MatchSettings {
            method: LocateMethod::Wknn,
            params: LocateParams::default(),
        };
        let outcome = tune(&[survey(0.0)], &current).unwrap();
        assert_eq!(outcome.validation, "leave_one_out");
        assert!(outcome.best_score.mean_m <= outcome.current_score.mean_m);
        assert!(
            outcome.current_score.located < outcome.current_score.total,
            "{outcome:?}"
        );
        assert_eq!(
            outcome.best_score.located, outcome.best_score.total,
            "{outcome:?}"
        );
        assert!(
            outcome.best_score.mean_m < 0.7 * outcome.current_score.mean_m,
            "{outcome:?}"
        );
        assert!(
            outcome.fill_dbm < -60.0 && outcome.fill_dbm >= -75.0,
            "{}",
            outcome.fill_dbm
        );
        assert!(outcome.change_db >= CHANGE_DB_FLOOR);
    }

    #[test]
    fn a_sweep_scores_every_candidate_as_it_scores_alone() {
        let surveys = [survey(0.0), survey(-2.0)];
        let mut settings = candidates(-75.0);
        settings.push(MatchSettings {
            method: LocateMethod::Field,
            params: LocateParams {
                k: 0,
                ..LocateParams::default()
            },
        });
        let bits = |s: &TuneScore| (s.mean_m.to_bits(), s.p50_m.to_bits(), s.located, s.total);
        // Leave-one-out on one survey, then across two.
        for sites in [&surveys[..1], &surveys[..]] {
            let union = union_of(sites).unwrap();
            let field = FieldModel::fit(&union).ok();
            let together = score(sites, &union, &settings, field.as_ref());
            assert_eq!(together.len(), settings.len());
            for (setting, together) in settings.iter().zip(&together) {
                let alone = score(sites, &union, std::slice::from_ref(setting), field.as_ref());
                assert_eq!(bits(&alone[0]), bits(together), "{setting:?}");
            }
            assert_eq!(together.last().unwrap().located, 0, "k = 0 locates nothing");
        }
    }

    #[test]
    fn two_surveys_are_scored_across_each_other() {
        let current = MatchSettings {
            method: LocateMethod::Wknn,
            params: LocateParams::default(),
        };
        let outcome = tune(&[survey(0.0), survey(-2.0)], &current).unwrap();
        assert_eq!(outcome.validation, "cross_survey");
        // Every point of each survey is located from the other: 2 x 91.
        assert_eq!(outcome.best_score.total, 182);
    }

    #[test]
    fn fill_and_change_threshold_come_from_the_survey() {
        let s = survey(0.0);
        let weakest = s
            .points()
            .iter()
            .flat_map(|p| p.rssi_dbm.iter().copied())
            .filter(|v| v.is_finite())
            .fold(f32::INFINITY, f32::min);
        assert_eq!(
            survey_fill_dbm(&s),
            (f64::from(weakest) - FILL_MARGIN_DB).round()
        );
        let change = survey_change_db(&s, 0.1);
        assert!(change > 0.1 && change < 10.0, "{change}");
    }
}
