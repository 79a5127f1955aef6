//! The distance between a live RSSI vector and one reference point, in either missing-reader mode.
//!
//! Both modes are computed from the reference point's heard readings alone, against dense
//! per-query arrays, so a point costs what it heard. Inputs are f32 and all arithmetic is f64: the
//! difference of two f32 values is exact in f64, and so are sums of a few thousand of them for
//! RSSI magnitudes above 2^-10 dB, which makes distances independent of summation order and an
//! exact match exactly 0.

use super::{LocateError, MissingReaders, Survey};

/// One point's distance, or why it is not a candidate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Distance {
    Candidate(f64),
    /// Penalty mode: the point shares only this many heard readers with the query.
    TooFewShared(usize),
}

/// A query prepared once for matching against every reference point.
#[derive(Clone, Debug)]
pub(super) enum Query {
    Penalty(PenaltyQuery),
    Fill(FillQuery),
}

#[derive(Clone, Debug)]
pub(super) struct PenaltyQuery {
    penalty_db: f64,
    needed: usize,
    readers: usize,
    /// Readers the query heard.
    heard: usize,
    /// The query's RSSI (0 where not heard) and 1/0 heard flags, so that sums need no branch.
    rssi_or_zero: Vec<f64>,
    heard_mask: Vec<f64>,
}

/// `filled[r]` is the query's RSSI with not-heard replaced by the fill; `heard_cost[r]` is what
/// reader r adds to the distance when the point did not hear it: |query - fill|, 0 when the query
/// did not hear it either; `base` is the sum of `heard_cost`, the distance to a point that heard
/// nothing.
#[derive(Clone, Debug)]
pub(super) struct FillQuery {
    filled: Vec<f64>,
    heard_cost: Vec<f64>,
    base: f64,
}

impl Query {
    /// Expects `rssi_dbm` already checked against the survey's readers.
    pub(super) fn new(rssi_dbm: &[f32], missing: MissingReaders) -> Result<Self, LocateError> {
        let rssi: Vec<f64> = rssi_dbm.iter().map(|&v| f64::from(v)).collect();
        let heard = rssi.iter().filter(|v| !v.is_nan()).count();
        if heard == 0 {
            return Err(LocateError::NoReadersHeard);
        }
        Ok(match missing {
            MissingReaders::Penalty {
                penalty_db,
                min_shared,
            } => Query::Penalty(PenaltyQuery {
                penalty_db,
                needed: min_shared.clamp(1, rssi.len()),
                readers: rssi.len(),
                heard,
                rssi_or_zero: rssi
                    .iter()
                    .map(|&v| if v.is_nan() { 0.0 } else { v })
                    .collect(),
                heard_mask: rssi
                    .iter()
                    .map(|v| if v.is_nan() { 0.0 } else { 1.0 })
                    .collect(),
            }),
            MissingReaders::Fill { rssi_dbm: fill_dbm } => {
                let fill = f64::from(fill_dbm as f32);
                let filled: Vec<f64> = rssi
                    .iter()
                    .map(|&v| if v.is_nan() { fill } else { v })
                    .collect();
                let heard_cost: Vec<f64> = filled.iter().map(|&v| (v - fill).abs()).collect();
                let base = heard_cost.iter().sum();
                Query::Fill(FillQuery {
                    filled,
                    heard_cost,
                    base,
                })
            }
        })
    }

    /// The minimum shared readers a Penalty candidate needs (1 in Fill mode, which has no minimum).
    pub(super) fn needed_shared(&self) -> usize {
        match self {
            Query::Penalty(penalty) => penalty.needed,
            Query::Fill(_) => 1,
        }
    }

    /// Calls `visit(index, distance)` for every reference point not `excluded`, in survey order.
    /// The mode is chosen once, outside the loop over points.
    pub(super) fn scan(
        &self,
        survey: &Survey,
        excluded: impl Fn(usize) -> bool,
        visit: impl FnMut(usize, Distance),
    ) {
        match self {
            Query::Penalty(penalty) => scan_points(survey, excluded, visit, |readers, rssi| {
                penalty.distance(readers, rssi)
            }),
            Query::Fill(fill) => scan_points(survey, excluded, visit, |readers, rssi| {
                Distance::Candidate(fill.distance(readers, rssi))
            }),
        }
    }

    /// Distance to a reference point that heard `readers` (ascending indices) at `rssi_dbm`.
    pub(super) fn distance(&self, readers: &[u32], rssi_dbm: &[f32]) -> Distance {
        match self {
            Query::Penalty(penalty) => penalty.distance(readers, rssi_dbm),
            Query::Fill(fill) => Distance::Candidate(fill.distance(readers, rssi_dbm)),
        }
    }
}

impl PenaltyQuery {
    fn distance(&self, readers: &[u32], rssi_dbm: &[f32]) -> Distance {
        let (sum, shared) = if readers.len() == self.readers {
            // A point that heard every reader shares exactly the query's heard readers.
            let sum = masked_abs_diff_dense(&self.rssi_or_zero, &self.heard_mask, rssi_dbm);
            (sum, self.heard)
        } else {
            masked_abs_diff_sparse(&self.rssi_or_zero, &self.heard_mask, readers, rssi_dbm)
        };
        if shared < self.needed {
            return Distance::TooFewShared(shared);
        }
        let one_sided = readers.len() + self.heard - 2 * shared;
        Distance::Candidate(sum / shared as f64 + self.penalty_db * one_sided as f64)
    }
}

impl FillQuery {
    /// `base` plus, for each reader the point heard, the real cost in place of the "point not
    /// heard" cost.
    fn distance(&self, readers: &[u32], rssi_dbm: &[f32]) -> f64 {
        let (filled, heard_cost) = (&self.filled[..], &self.heard_cost[..]);
        if readers.len() == filled.len() {
            let filled_chunks = filled.chunks_exact(LANES);
            let cost_chunks = heard_cost.chunks_exact(LANES);
            let rssi_chunks = rssi_dbm.chunks_exact(LANES);
            let mut total = self.base;
            for ((&f, &c), &r) in filled_chunks
                .remainder()
                .iter()
                .zip(cost_chunks.remainder())
                .zip(rssi_chunks.remainder())
            {
                total += (f - f64::from(r)).abs() - c;
            }
            let mut sum = [0.0f64; LANES];
            for ((f, c), r) in filled_chunks.zip(cost_chunks).zip(rssi_chunks) {
                for lane in 0..LANES {
                    sum[lane] += (f[lane] - f64::from(r[lane])).abs() - c[lane];
                }
            }
            return total + sum.iter().sum::<f64>();
        }
        let mut sum = self.base;
        for (&reader, &rssi) in readers.iter().zip(rssi_dbm) {
            let reader = reader as usize;
            sum += (filled[reader] - f64::from(rssi)).abs() - heard_cost[reader];
        }
        sum
    }
}

fn scan_points(
    survey: &Survey,
    excluded: impl Fn(usize) -> bool,
    mut visit: impl FnMut(usize, Distance),
    distance: impl Fn(&[u32], &[f32]) -> Distance,
) {
    for index in 0..survey.len() {
        if !excluded(index) {
            let (readers, rssi) = survey.heard(index);
            visit(index, distance(readers, rssi));
        }
    }
}

/// Independent partial sums per lane let the compiler vectorise the dense loops; with exact sums
/// (see the module comment) the lane split does not change the result.
const LANES: usize = 8;

/// Sum of |query - point| over readers heard on both sides, and their count, for a point that
/// heard `readers`; branch-free, since whether the query heard a reader is unpredictable.
fn masked_abs_diff_sparse(
    query_or_zero: &[f64],
    mask: &[f64],
    readers: &[u32],
    rssi_dbm: &[f32],
) -> (f64, usize) {
    let mut sum = 0.0;
    let mut shared = 0.0;
    for (&reader, &rssi) in readers.iter().zip(rssi_dbm) {
        let m = mask[reader as usize];
        sum += m * (query_or_zero[reader as usize] - f64::from(rssi)).abs();
        shared += m;
    }
    (sum, shared as usize)
}

/// Sum of |query - point| over the query's heard readers, for a point that heard every reader: a
/// contiguous, branch-free loop (`mask` is 1 where the query heard, else 0).
fn masked_abs_diff_dense(query_or_zero: &[f64], mask: &[f64], rssi_dbm: &[f32]) -> f64 {
    let query_chunks = query_or_zero.chunks_exact(LANES);
    let mask_chunks = mask.chunks_exact(LANES);
    let rssi_chunks = rssi_dbm.chunks_exact(LANES);
    let mut total = 0.0;
    for ((&q, &m), &r) in query_chunks
        .remainder()
        .iter()
        .zip(mask_chunks.remainder())
        .zip(rssi_chunks.remainder())
    {
        total += m * (q - f64::from(r)).abs();
    }
    let mut sum = [0.0f64; LANES];
    for ((q, m), r) in query_chunks.zip(mask_chunks).zip(rssi_chunks) {
        for lane in 0..LANES {
            sum[lane] += m[lane] * (q[lane] - f64::from(r[lane])).abs();
        }
    }
    total + sum.iter().sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAN: f32 = f32::NAN;

    /// The heard entries of a dense vector, as the survey stores them.
    fn sparse(dense: &[f32]) -> (Vec<u32>, Vec<f32>) {
        dense
            .iter()
            .enumerate()
            .filter(|(_, v)| !v.is_nan())
            .map(|(i, &v)| (i as u32, v))
            .unzip()
    }

    fn distance(query: &[f32], point: &[f32], missing: MissingReaders) -> Distance {
        let (readers, rssi) = sparse(point);
        Query::new(query, missing)
            .unwrap()
            .distance(&readers, &rssi)
    }

    #[test]
    fn penalty_distance_by_hand() {
        let penalty = |penalty_db, min_shared| MissingReaders::Penalty {
            penalty_db,
            min_shared,
        };
        // (query, point, mode, expected), each worked by hand.
        let cases: [(&[f32], &[f32], MissingReaders, Distance); 6] = [
            // All heard: mean(|-50+52|, |-60+57|) = (2 + 3) / 2 = 2.5.
            (
                &[-50.0, -60.0],
                &[-52.0, -57.0],
                penalty(10.0, 2),
                Distance::Candidate(2.5),
            ),
            // Reader 2 heard by the query only: mean(2, 3) + 10 * 1 = 12.5.
            (
                &[-50.0, -60.0, -70.0],
                &[-52.0, -57.0, NAN],
                penalty(10.0, 2),
                Distance::Candidate(12.5),
            ),
            // Reader 0 heard by the point only, reader 2 by the query only: |−60+57| + 4 * 2 = 11.
            (
                &[NAN, -60.0, -70.0],
                &[-52.0, -57.0, NAN],
                penalty(4.0, 1),
                Distance::Candidate(11.0),
            ),
            // Same, but two shared readers are required and only one is shared.
            (
                &[NAN, -60.0, -70.0],
                &[-52.0, -57.0, NAN],
                penalty(4.0, 2),
                Distance::TooFewShared(1),
            ),
            // Nothing shared, min_shared 0 is clamped to 1: the mean over no reader is undefined.
            (
                &[-50.0, NAN],
                &[NAN, -57.0],
                penalty(4.0, 0),
                Distance::TooFewShared(0),
            ),
            // min_shared 5 on a 2-reader site is clamped to 2: |0| + |1| over 2 = 0.5.
            (
                &[-50.0, -60.0],
                &[-50.0, -61.0],
                penalty(4.0, 5),
                Distance::Candidate(0.5),
            ),
        ];
        for (query, point, mode, expected) in cases {
            assert_eq!(
                distance(query, point, mode),
                expected,
                "{query:?} vs {point:?} {mode:?}"
            );
        }
    }

    #[test]
    fn fill_distance_by_hand() {
        let fill = |rssi_dbm| MissingReaders::Fill { rssi_dbm };
        let cases: [(&[f32], &[f32], MissingReaders, f64); 4] = [
            // Plain L1: 2 + 3 = 5.
            (&[-50.0, -60.0], &[-52.0, -57.0], fill(-90.0), 5.0),
            // Point misses reader 1 -> -90: |−50+52| + |−60+90| = 32.
            (&[-50.0, -60.0], &[-52.0, NAN], fill(-90.0), 32.0),
            // Query misses reader 0, point misses reader 1: |−90+52| + |−60+90| = 38 + 30 = 68;
            // reader 2, unheard on both sides, costs 0.
            (&[NAN, -60.0, NAN], &[-52.0, NAN, NAN], fill(-90.0), 68.0),
            // A heard value below the fill still counts its distance to the fill: |−95+100| = 5.
            (&[-95.0], &[NAN], fill(-100.0), 5.0),
        ];
        for (query, point, mode, expected) in cases {
            assert_eq!(
                distance(query, point, mode),
                Distance::Candidate(expected),
                "{query:?} vs {point:?}"
            );
        }
    }

    #[test]
    fn fill_matches_a_dense_l1_sum() {
        // The sparse rewrite against the textbook definition, on values with fractional parts.
        let query: [f32; 5] = [-41.3, NAN, -77.7, -60.05, NAN];
        let point: [f32; 5] = [NAN, -88.2, -71.9, -60.04, NAN];
        let fill = -90.0f32;
        let dense: f64 = query
            .iter()
            .zip(&point)
            .map(|(&q, &p)| {
                let q = if q.is_nan() { fill } else { q };
                let p = if p.is_nan() { fill } else { p };
                (f64::from(q) - f64::from(p)).abs()
            })
            .sum();
        assert_eq!(
            distance(&query, &point, MissingReaders::Fill { rssi_dbm: -90.0 }),
            Distance::Candidate(dense)
        );
    }

    #[test]
    fn dense_rows_match_the_sparse_loop_and_the_textbook() {
        // 13 readers (a partial lane chunk), values with fractional parts, query missing two.
        let point: Vec<f32> = (0..13).map(|i| -40.0 - 3.37 * i as f32).collect();
        let mut query: Vec<f32> = (0..13).map(|i| -45.5 - 2.91 * i as f32).collect();
        query[3] = NAN;
        query[11] = NAN;
        let query64: Vec<f64> = query.iter().map(|&v| f64::from(v)).collect();
        let or_zero: Vec<f64> = query64
            .iter()
            .map(|&v| if v.is_nan() { 0.0 } else { v })
            .collect();
        let mask: Vec<f64> = query64
            .iter()
            .map(|v| if v.is_nan() { 0.0 } else { 1.0 })
            .collect();
        let readers: Vec<u32> = (0..13).collect();
        let textbook_shared: f64 = query64
            .iter()
            .zip(&point)
            .map(|(&q, &p)| (q - f64::from(p)).abs())
            .filter(|d| !d.is_nan())
            .sum();
        assert_eq!(
            masked_abs_diff_sparse(&or_zero, &mask, &readers, &point),
            (textbook_shared, 11)
        );
        assert_eq!(
            masked_abs_diff_dense(&or_zero, &mask, &point),
            textbook_shared
        );
        let fill = -90.0f32;
        let textbook: f64 = query
            .iter()
            .zip(&point)
            .map(|(&q, &p)| (f64::from(if q.is_nan() { fill } else { q }) - f64::from(p)).abs())
            .sum();
        let fill_mode = MissingReaders::Fill { rssi_dbm: -90.0 };
        assert_eq!(
            distance(&query, &point, fill_mode),
            Distance::Candidate(textbook)
        );
    }

    #[test]
    fn a_query_that_heard_nothing_is_refused() {
        let err = Query::new(&[NAN, NAN], MissingReaders::Fill { rssi_dbm: -90.0 }).unwrap_err();
        assert_eq!(err, LocateError::NoReadersHeard);
    }
}
