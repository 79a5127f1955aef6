//! A continuous fingerprint model: each reader's RSSI field interpolated from the survey onto a
//! fine grid, so that an answer can fall between reference points.
//!
//! Each cell's value for a reader is a Gaussian-kernel mean (Nadaraya–Watson) of the nearby
//! reference points that heard it, and "not heard" where most of the nearby weight did not hear
//! it. Locating compares the live vector with every cell in the site's missing-reader mode and
//! averages the best cells: the maximum-likelihood cell under a Laplace noise model, smoothed over
//! its equally likely neighbours. The kernel's width is the survey's own spacing, so one model
//! fits a 0.4 m RFID grid and a 2 m WiFi walk alike.

use super::distance::Query;
use super::locate::{GRID_QUANTISATION_RMS_PER_CELL, weights};
use super::nearest::{Candidate, KNearest};
use super::survey::check_rssi;
use super::sweep::{Sweep, evaluations};
use super::{
    Evaluation, Fix, LocateError, LocateParams, PointError, ReferencePoint, Survey, Weighting,
};

/// Grid cells per survey spacing along each axis.
const CELLS_PER_SPACING: f64 = 4.0;
/// At most this many cells: a large floor gets coarser cells rather than a slow locate.
const MAX_CELLS: usize = 20_000;
/// Survey points shape a cell out to this many kernel widths, where their weight is 4%: every
/// point within it counts, so a field refitted without a point is the same field less its share.
const REACH_IN_WIDTHS: f64 = 2.5;
/// Share of a cell's kernel weight that must have heard a reader for the cell to hear it.
const HEARD_SHARE: f64 = 0.5;
/// The kernel width in survey spacings: one spacing blends each point with its ring of neighbours.
const KERNEL_WIDTH_PER_SPACING: f64 = 1.0;
/// A survey of one position has no spacing; the paper's 0.4 m grid stands in.
const FALLBACK_SPACING_M: f64 = 0.4;

/// A cell's source points and their kernel weights.
#[derive(Debug, Clone)]
struct CellSources {
    points: Vec<(u32, f64)>,
}

/// The interpolated field, ready to locate against.
#[derive(Debug, Clone)]
pub struct FieldModel {
    /// One virtual reference point per cell.
    cells: Survey,
    sources: Vec<CellSources>,
    /// For each survey point, the cells it shapes.
    shaped_by: Vec<Vec<u32>>,
    cell_m: f64,
}

impl FieldModel {
    /// Interpolates every reader's field over the survey's bounding box.
    pub fn fit(survey: &Survey) -> Result<Self, LocateError> {
        if survey.is_empty() {
            return Err(LocateError::EmptySurvey);
        }
        let spacing = survey.grid_cell_m().unwrap_or(FALLBACK_SPACING_M);
        let points = survey.points();
        let (mut min_x, mut min_y, mut max_x, mut max_y) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for p in points {
            min_x = min_x.min(p.x);
            min_y = min_y.min(p.y);
            max_x = max_x.max(p.x);
            max_y = max_y.max(p.y);
        }
        let mut cell_m = spacing / CELLS_PER_SPACING;
        let cells_at = |cell: f64| {
            (((max_x - min_x) / cell).floor() as usize + 1)
                * (((max_y - min_y) / cell).floor() as usize + 1)
        };
        while cells_at(cell_m) > MAX_CELLS {
            cell_m *= 1.25;
        }
        let (nx, ny) = (
            ((max_x - min_x) / cell_m).floor() as usize + 1,
            ((max_y - min_y) / cell_m).floor() as usize + 1,
        );
        let width = KERNEL_WIDTH_PER_SPACING * spacing;
        let reach_sq = (REACH_IN_WIDTHS * width).powi(2);
        let mut cells = Survey::new(survey.readers().to_vec());
        let mut sources = Vec::with_capacity(nx * ny);
        let mut shaped_by = vec![Vec::new(); points.len()];
        let z = points.iter().map(|p| p.z).sum::<f64>() / points.len() as f64;
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = (min_x + i as f64 * cell_m, min_y + j as f64 * cell_m);
                let mut near: Vec<(u32, f64)> = points
                    .iter()
                    .enumerate()
                    .filter_map(|(index, p)| {
                        let d2 = (p.x - x).powi(2) + (p.y - y).powi(2);
                        (d2 <= reach_sq).then_some((index as u32, d2))
                    })
                    .collect();
                near.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
                if near.is_empty() {
                    continue;
                }
                let weighted: Vec<(u32, f64)> = near
                    .iter()
                    .map(|&(index, d2)| (index, (-d2 / (2.0 * width * width)).exp()))
                    .collect();
                let cell_index = sources.len() as u32;
                for &(index, _) in &weighted {
                    shaped_by[index as usize].push(cell_index);
                }
                let rssi_dbm = interpolate(points, &weighted, survey.readers().len(), |_| false);
                cells.push(ReferencePoint {
                    id: i64::from(cell_index),
                    x,
                    y,
                    z,
                    rssi_dbm,
                })?;
                sources.push(CellSources { points: weighted });
            }
        }
        Ok(Self {
            cells,
            sources,
            shaped_by,
            cell_m,
        })
    }

    /// Number of grid cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// The best cells for a live vector (indexed like the survey's readers), averaged.
    pub fn locate(&self, rssi_dbm: &[f32], params: &LocateParams) -> Result<Fix, LocateError> {
        params.validate()?;
        check_rssi(rssi_dbm, self.cells.readers().len())?;
        let query = Query::new(rssi_dbm, params.missing)?;
        let scored = self.best_cells(&query, params.k, &[])?;
        Ok(self.fix_from(&scored, params.weighting))
    }

    /// [`FieldModel::locate`] under every setting of `sweep`, against the field refitted as
    /// `refitted` says, with one scan of the cells per missing-reader mode.
    pub(super) fn locate_sweep(
        &self,
        rssi_dbm: &[f32],
        sweep: &Sweep,
        refitted: &[(usize, Vec<f32>)],
    ) -> Vec<Result<Fix, LocateError>> {
        if let Err(error) = check_rssi(rssi_dbm, self.cells.readers().len()) {
            return vec![Err(error); sweep.len()];
        }
        sweep.run(
            |missing, k_max| self.best_cells(&Query::new(rssi_dbm, missing)?, k_max, refitted),
            |scored, weighting| self.fix_from(scored, weighting),
        )
    }

    /// The `k` cells nearest `query`, nearest first. The cells in `refitted` (ascending) take
    /// the values given there: the field without some survey points, recomputed on the fly
    /// rather than refitting the whole grid.
    fn best_cells(
        &self,
        query: &Query,
        k: usize,
        refitted: &[(usize, Vec<f32>)],
    ) -> Result<Vec<Candidate>, LocateError> {
        let mut nearest = KNearest::new(k.min(self.cells.len()));
        let mut next_refit = refitted.iter().peekable();
        let mut sparse = (Vec::new(), Vec::new());
        for index in 0..self.cells.len() {
            match next_refit.peek() {
                Some((refit_index, values)) if *refit_index == index => {
                    sparse.0.clear();
                    sparse.1.clear();
                    for (reader, &v) in values.iter().enumerate() {
                        if !v.is_nan() {
                            sparse.0.push(reader as u32);
                            sparse.1.push(v);
                        }
                    }
                    next_refit.next();
                    if !sparse.0.is_empty() {
                        nearest.offer(index, query.distance(&sparse.0, &sparse.1));
                    }
                }
                _ => {
                    let (readers, values) = self.cells.heard(index);
                    if !readers.is_empty() {
                        nearest.offer(index, query.distance(readers, values));
                    }
                }
            }
        }
        // A field whose every cell heard nothing offered no candidate: no reader is shared.
        nearest
            .into_sorted(query.needed_shared())
            .map_err(|error| match error {
                LocateError::EmptySurvey => LocateError::TooFewSharedReaders {
                    shared: 0,
                    needed: query.needed_shared(),
                },
                other => other,
            })
    }

    /// The weighted mean of the best cells, with their weighted spread as the error.
    fn fix_from(&self, scored: &[Candidate], weighting: Weighting) -> Fix {
        let distances: Vec<f64> = scored.iter().map(|c| c.distance).collect();
        let weights = weights(&distances, weighting);
        let cells = self.cells.points();
        let (mut x, mut y, mut z) = (0.0, 0.0, 0.0);
        for (candidate, &w) in scored.iter().zip(&weights) {
            let cell = &cells[candidate.index];
            x += w * cell.x;
            y += w * cell.y;
            z += w * cell.z;
        }
        let spread_sq: f64 = scored
            .iter()
            .zip(&weights)
            .map(|(candidate, &w)| {
                let cell = &cells[candidate.index];
                w * ((cell.x - x).powi(2) + (cell.y - y).powi(2))
            })
            .sum();
        Fix {
            x,
            y,
            z,
            error_m: spread_sq
                .sqrt()
                .max(self.cell_m * GRID_QUANTISATION_RMS_PER_CELL),
            neighbors: Vec::new(),
        }
    }

    /// Locates every reference point from a field fitted without its position (all surveys
    /// there), as `rfid::leave_one_out` does for WKNN.
    pub fn leave_one_out(&self, survey: &Survey, params: &LocateParams) -> Evaluation {
        self.leave_one_out_sweep(survey, std::slice::from_ref(params))
            .pop()
            .expect("one evaluation per setting")
    }

    /// [`FieldModel::leave_one_out`] for each of `settings`: each held-out point's cells are
    /// refitted once, and scanned once per missing-reader mode.
    pub fn leave_one_out_sweep(
        &self,
        survey: &Survey,
        settings: &[LocateParams],
    ) -> Vec<Evaluation> {
        use rayon::prelude::*;

        let sweep = Sweep::new(settings);
        let points = survey.points();
        let per_point: Vec<Vec<Option<PointError>>> = points
            .par_iter()
            .map(|held_out| {
                let excluded = |index: usize| points[index].same_position(held_out.x, held_out.y);
                let mut touched: Vec<usize> = (0..points.len())
                    .filter(|&i| excluded(i))
                    .flat_map(|i| self.shaped_by[i].iter().map(|&c| c as usize))
                    .collect();
                touched.sort_unstable();
                touched.dedup();
                let refitted: Vec<(usize, Vec<f32>)> = touched
                    .into_iter()
                    .map(|cell| {
                        let values = interpolate(
                            points,
                            &self.sources[cell].points,
                            survey.readers().len(),
                            excluded,
                        );
                        (cell, values)
                    })
                    .collect();
                self.locate_sweep(&held_out.rssi_dbm, &sweep, &refitted)
                    .into_iter()
                    .map(|fix| Some(PointError::of(held_out, &fix.ok()?)))
                    .collect()
            })
            .collect();
        evaluations(per_point, sweep.len())
    }
}

/// A cell's RSSI per reader from its weighted source points, leaving out `excluded` ones: the
/// kernel mean of those that heard it, or NaN when most of the weight did not.
fn interpolate(
    points: &[ReferencePoint],
    sources: &[(u32, f64)],
    readers: usize,
    excluded: impl Fn(usize) -> bool,
) -> Vec<f32> {
    let mut heard_weight = vec![0.0f64; readers];
    let mut sum = vec![0.0f64; readers];
    let mut total = 0.0;
    for &(index, w) in sources {
        if excluded(index as usize) {
            continue;
        }
        total += w;
        for (reader, &v) in points[index as usize].rssi_dbm.iter().enumerate() {
            if !v.is_nan() {
                heard_weight[reader] += w;
                sum[reader] += w * f64::from(v);
            }
        }
    }
    (0..readers)
        .map(|r| {
            if total > 0.0 && heard_weight[r] >= HEARD_SHARE * total && heard_weight[r] > 0.0 {
                (sum[r] / heard_weight[r]) as f32
            } else {
                f32::NAN
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rfid::{MissingReaders, Weighting, leave_one_out};

    /// Log-distance RSSI of a reader at `at` for a tag at (x, y).
    fn rssi(at: (f64, f64), x: f64, y: f64) -> f32 {
        (-40.0 - 25.0 * (at.0 - x).hypot(at.1 - y).max(0.2).log10()) as f32
    }

    const READERS: [(f64, f64); 4] = [(0.0, 0.0), (4.8, 0.0), (0.0, 2.4), (4.8, 2.4)];

    /// The paper's room on a 0.4 m grid, noise-free.
    fn survey() -> Survey {
        let mut survey = Survey::new((0..4).map(|r| format!("r{r}")).collect());
        let mut id = 0;
        for i in 0..=12 {
            for j in 0..=6 {
                let (x, y) = (i as f64 * 0.4, j as f64 * 0.4);
                id += 1;
                survey
                    .push(ReferencePoint {
                        id,
                        x,
                        y,
                        z: 0.0,
                        rssi_dbm: READERS.iter().map(|&r| rssi(r, x, y)).collect(),
                    })
                    .unwrap();
            }
        }
        survey
    }

    fn params() -> LocateParams {
        LocateParams {
            k: 4,
            weighting: Weighting::Idw,
            missing: MissingReaders::default(),
        }
    }

    #[test]
    fn answers_fall_between_the_reference_points() {
        let survey = survey();
        let field = FieldModel::fit(&survey).unwrap();
        assert!((field.cell_m() - 0.1).abs() < 1e-9);
        let (x, y) = (1.3, 0.9);
        let live: Vec<f32> = READERS.iter().map(|&r| rssi(r, x, y)).collect();
        let fix = field.locate(&live, &params()).unwrap();
        assert!((fix.x - x).hypot(fix.y - y) < 0.12, "{fix:?}");
        let wknn = crate::rfid::locate(&survey, &live, &params()).unwrap();
        assert!(
            (fix.x - x).hypot(fix.y - y) < (wknn.x - x).hypot(wknn.y - y),
            "field {fix:?} vs wknn {wknn:?}"
        );
    }

    #[test]
    fn leave_one_out_refits_without_the_held_out_position() {
        let survey = survey();
        let field = FieldModel::fit(&survey).unwrap();
        let evaluation = field.leave_one_out(&survey, &params());
        assert_eq!(evaluation.points.len(), survey.len());
        // Held out, a point is never found at its own cell exactly, yet the smooth field keeps
        // the error near a cell; WKNN cannot do better than the next grid points.
        assert!(evaluation.mean_m > 0.0);
        let wknn = leave_one_out(&survey, &params());
        assert!(
            evaluation.mean_m < wknn.mean_m,
            "{} vs {}",
            evaluation.mean_m,
            wknn.mean_m
        );
        // Refitting on the fly equals fitting a new model without the point.
        let held_out = &survey.points()[20];
        let mut without = Survey::new(survey.readers().to_vec());
        for p in survey.points().iter().filter(|p| p.id != held_out.id) {
            without.push(p.clone()).unwrap();
        }
        let refit = FieldModel::fit(&without).unwrap();
        let fix = refit.locate(&held_out.rssi_dbm, &params()).unwrap();
        let from_loo = evaluation
            .points
            .iter()
            .find(|p| p.id == held_out.id)
            .unwrap();
        assert!(
            (fix.x - from_loo.est_x).hypot(fix.y - from_loo.est_y) < 1e-9,
            "{fix:?} vs {from_loo:?}"
        );
    }

    #[test]
    fn a_leave_one_out_sweep_equals_each_settings_own() {
        let survey = survey();
        let field = FieldModel::fit(&survey).unwrap();
        let settings: Vec<LocateParams> = [1, 4, 16]
            .into_iter()
            .flat_map(|k| {
                [
                    MissingReaders::default(),
                    MissingReaders::Fill { rssi_dbm: -90.0 },
                ]
                .into_iter()
                .flat_map(move |missing| {
                    [Weighting::Idw, Weighting::Uniform]
                        .into_iter()
                        .map(move |weighting| LocateParams {
                            k,
                            weighting,
                            missing,
                        })
                })
            })
            .collect();
        let swept = field.leave_one_out_sweep(&survey, &settings);
        for (params, swept) in settings.iter().zip(&swept) {
            assert_eq!(*swept, field.leave_one_out(&survey, params), "{params:?}");
        }
        // The k = 16 answers average more cells than the k = 1 ones: not one scan's prefix
        // handed to every setting.
        assert_ne!(swept[0].points, swept[8].points);
    }

    #[test]
    fn unheard_readers_stay_unheard_in_the_field() {
        let mut survey = Survey::new(vec!["near".into(), "far".into()]);
        for (id, x) in [0.0, 0.4, 0.8, 1.2].into_iter().enumerate() {
            let far = if x < 0.6 { f32::NAN } else { -80.0 };
            survey
                .push(ReferencePoint {
                    id: id as i64,
                    x,
                    y: 0.0,
                    z: 0.0,
                    rssi_dbm: vec![-50.0 - 10.0 * x as f32, far],
                })
                .unwrap();
        }
        let field = FieldModel::fit(&survey).unwrap();
        let first = &field.cells.points()[0];
        assert!(first.rssi_dbm[1].is_nan(), "{first:?}");
        let last = field.cells.points().last().unwrap();
        assert_eq!(last.rssi_dbm[1], -80.0);
    }
}
