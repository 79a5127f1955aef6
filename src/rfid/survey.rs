//! The reference survey: fingerprints at known floor positions, laid out for fast matching.

use std::collections::HashMap;
use std::sync::OnceLock;

use super::LocateError;
use crate::geometry::Position;
use crate::stats::percentile_linear;

/// Two reference points closer than this (in x and in y) stand at the same position: a site keeps
/// one survey per tag orientation at each position.
pub const SAME_POSITION_TOLERANCE_M: f64 = 1e-6;

/// One fingerprint in world coordinates (metres). `rssi_dbm[i]` is the mean RSSI heard by
/// `Survey::readers()[i]`; NaN means the reader heard nothing.
#[derive(Clone, Debug)]
pub struct ReferencePoint {
    pub id: i64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub rssi_dbm: Vec<f32>,
}

impl ReferencePoint {
    pub fn position(&self) -> Position {
        Position::new(self.x, self.y, self.z)
    }

    pub(super) fn same_position(&self, x: f64, y: f64) -> bool {
        (self.x - x).abs() <= SAME_POSITION_TOLERANCE_M
            && (self.y - y).abs() <= SAME_POSITION_TOLERANCE_M
    }
}

/// All fingerprints of a site. Besides the points as given, it keeps only their heard readings in
/// one contiguous sparse layout, so matching costs what was heard, not points x readers: a WiFi
/// survey with 520 transmitters hears a few dozen at each point. Build it once per change of the
/// fingerprints and share it; queries only borrow it.
#[derive(Clone, Debug)]
pub struct Survey {
    readers: Vec<String>,
    reader_by_name: HashMap<String, usize>,
    points: Vec<ReferencePoint>,
    /// Point i heard `heard_reader[row_start[i]..row_start[i + 1]]` (ascending) at the RSSI
    /// values with the same indices in `heard_rssi_dbm`.
    row_start: Vec<usize>,
    heard_reader: Vec<u32>,
    heard_rssi_dbm: Vec<f32>,
    grid_cell_m: OnceLock<Option<f64>>,
}

impl Survey {
    /// `readers` names the RSSI vector's entries, in order. Names should be unique (the store
    /// guarantees it); `reader_index` answers the first of duplicates.
    pub fn new(readers: Vec<String>) -> Self {
        let mut reader_by_name = HashMap::with_capacity(readers.len());
        for (index, name) in readers.iter().enumerate() {
            reader_by_name.entry(name.clone()).or_insert(index);
        }
        Survey {
            readers,
            reader_by_name,
            points: Vec::new(),
            row_start: vec![0],
            heard_reader: Vec::new(),
            heard_rssi_dbm: Vec::new(),
            grid_cell_m: OnceLock::new(),
        }
    }

    /// Adds a fingerprint after checking it has one entry per reader, finite values or NaN, and a
    /// finite position.
    pub fn push(&mut self, point: ReferencePoint) -> Result<(), LocateError> {
        check_rssi(&point.rssi_dbm, self.readers.len())?;
        if !(point.x.is_finite() && point.y.is_finite() && point.z.is_finite()) {
            return Err(LocateError::InvalidPosition { id: point.id });
        }
        for (reader, &rssi) in point.rssi_dbm.iter().enumerate() {
            if !rssi.is_nan() {
                self.heard_reader.push(reader as u32);
                self.heard_rssi_dbm.push(rssi);
            }
        }
        self.row_start.push(self.heard_reader.len());
        self.points.push(point);
        self.grid_cell_m = OnceLock::new();
        Ok(())
    }

    pub fn readers(&self) -> &[String] {
        &self.readers
    }

    pub fn points(&self) -> &[ReferencePoint] {
        &self.points
    }

    pub fn reader_index(&self, name: &str) -> Option<usize> {
        self.reader_by_name.get(name).copied()
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The reader indices point `index` heard (ascending) and their RSSI values.
    pub(super) fn heard(&self, index: usize) -> (&[u32], &[f32]) {
        let range = self.row_start[index]..self.row_start[index + 1];
        (
            &self.heard_reader[range.clone()],
            &self.heard_rssi_dbm[range],
        )
    }

    /// The survey's grid spacing: the median, over distinct positions, of the distance to the
    /// nearest other position (median of an even count: mean of the middle two). None with fewer
    /// than two distinct positions. Computed once and cached until the next `push`.
    pub fn grid_cell_m(&self) -> Option<f64> {
        *self
            .grid_cell_m
            .get_or_init(|| median_nearest_spacing(&self.distinct_positions()))
    }

    /// One (x, y) per position, in order of first appearance.
    pub fn distinct_positions(&self) -> Vec<(f64, f64)> {
        // Cells of the tolerance's size: a point's duplicates lie in its cell or a neighbour.
        let cell = |v: f64| (v / SAME_POSITION_TOLERANCE_M).floor() as i64;
        let mut kept_by_cell: HashMap<(i64, i64), Vec<(f64, f64)>> = HashMap::new();
        let mut distinct = Vec::new();
        for point in &self.points {
            let (cx, cy) = (cell(point.x), cell(point.y));
            let seen = (cx.saturating_sub(1)..=cx.saturating_add(1)).any(|gx| {
                (cy.saturating_sub(1)..=cy.saturating_add(1)).any(|gy| {
                    kept_by_cell
                        .get(&(gx, gy))
                        .is_some_and(|kept| kept.iter().any(|&(x, y)| point.same_position(x, y)))
                })
            });
            if !seen {
                kept_by_cell
                    .entry((cx, cy))
                    .or_default()
                    .push((point.x, point.y));
                distinct.push((point.x, point.y));
            }
        }
        distinct
    }
}

/// Checks a query or fingerprint RSSI vector against the survey's reader count.
pub(super) fn check_rssi(rssi_dbm: &[f32], readers: usize) -> Result<(), LocateError> {
    if rssi_dbm.len() != readers {
        return Err(LocateError::WrongDimension {
            expected: readers,
            got: rssi_dbm.len(),
        });
    }
    match rssi_dbm.iter().position(|v| v.is_infinite()) {
        Some(reader) => Err(LocateError::InvalidRssi {
            reader,
            rssi_dbm: rssi_dbm[reader],
        }),
        None => Ok(()),
    }
}

/// Median nearest-neighbour distance by a sweep over x-sorted positions: a neighbour farther in x
/// than the best distance so far cannot be nearer.
fn median_nearest_spacing(positions: &[(f64, f64)]) -> Option<f64> {
    if positions.len() < 2 {
        return None;
    }
    let mut sorted = positions.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut nearest: Vec<f64> = (0..sorted.len())
        .map(|i| {
            let (xi, yi) = sorted[i];
            let mut best = f64::INFINITY;
            for &(xj, yj) in sorted[i + 1..].iter() {
                if xj - xi >= best {
                    break;
                }
                best = best.min((xj - xi).hypot(yj - yi));
            }
            for &(xj, yj) in sorted[..i].iter().rev() {
                if xi - xj >= best {
                    break;
                }
                best = best.min((xj - xi).hypot(yj - yi));
            }
            best
        })
        .collect();
    nearest.sort_by(f64::total_cmp);
    Some(percentile_linear(&nearest, 50.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(id: i64, x: f64, y: f64, rssi_dbm: &[f32]) -> ReferencePoint {
        ReferencePoint {
            id,
            x,
            y,
            z: 0.0,
            rssi_dbm: rssi_dbm.to_vec(),
        }
    }

    fn names(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("r{i}")).collect()
    }

    #[test]
    fn push_checks_the_vector_and_the_position() {
        let mut survey = Survey::new(names(2));
        let cases = [
            (
                point(1, 0.0, 0.0, &[-50.0]),
                Err(LocateError::WrongDimension {
                    expected: 2,
                    got: 1,
                }),
            ),
            (
                point(2, 0.0, 0.0, &[-50.0, f32::NEG_INFINITY]),
                Err(LocateError::InvalidRssi {
                    reader: 1,
                    rssi_dbm: f32::NEG_INFINITY,
                }),
            ),
            (
                point(3, f64::NAN, 0.0, &[-50.0, -60.0]),
                Err(LocateError::InvalidPosition { id: 3 }),
            ),
            (point(4, 1.0, 2.0, &[f32::NAN, -60.0]), Ok(())),
        ];
        for (p, expected) in cases {
            assert_eq!(survey.push(p), expected);
        }
        assert_eq!(survey.len(), 1);
        assert_eq!(survey.heard(0), (&[1u32][..], &[-60.0f32][..]));
    }

    #[test]
    fn reader_index_finds_names() {
        let survey = Survey::new(vec!["a".into(), "b".into()]);
        assert_eq!(survey.reader_index("b"), Some(1));
        assert_eq!(survey.reader_index("c"), None);
    }

    #[test]
    fn grid_cell_is_the_median_nearest_spacing_of_distinct_positions() {
        // (expected, positions) by hand: a 0.4 m 3x2 grid has every nearest spacing 0.4; two surveys
        // at one position count once; positions 0, 1, 3, 7 on a line have nearest spacings
        // 1, 1, 2, 4, median (1 + 2) / 2 = 1.5; one position has no spacing.
        type Case = (Option<f64>, &'static [(f64, f64)]);
        let cases: [Case; 4] = [
            (
                Some(0.4),
                &[
                    (0.0, 0.0),
                    (0.4, 0.0),
                    (0.8, 0.0),
                    (0.0, 0.4),
                    (0.4, 0.4),
                    (0.8, 0.4),
                ],
            ),
            (
                Some(0.4),
                &[(0.0, 0.0), (0.0, 0.0), (0.4, 0.0), (0.4, 5e-7), (0.8, 0.0)],
            ),
            (Some(1.5), &[(7.0, 0.0), (0.0, 0.0), (3.0, 0.0), (1.0, 0.0)]),
            (None, &[(2.0, 2.0), (2.0, 2.0)]),
        ];
        for (expected, positions) in cases {
            let mut survey = Survey::new(names(1));
            for (i, &(x, y)) in positions.iter().enumerate() {
                survey.push(point(i as i64, x, y, &[-50.0])).unwrap();
            }
            let got = survey.grid_cell_m();
            match (got, expected) {
                (Some(g), Some(e)) => assert!((g - e).abs() < 1e-12, "{positions:?}: {g}"),
                _ => assert_eq!(got, expected, "{positions:?}"),
            }
        }
    }

    #[test]
    fn distinct_positions_keep_first_appearance() {
        let mut survey = Survey::new(names(1));
        for (i, (x, y)) in [(1.0 + 5e-7, 1.0), (0.0, 0.0), (1.0, 1.0), (0.0, 1e-7)]
            .into_iter()
            .enumerate()
        {
            survey.push(point(i as i64, x, y, &[-50.0])).unwrap();
        }
        assert_eq!(
            survey.distinct_positions(),
            vec![(1.0 + 5e-7, 1.0), (0.0, 0.0)]
        );
    }

    #[test]
    fn push_invalidates_the_cached_grid_cell() {
        let mut survey = Survey::new(names(1));
        survey.push(point(1, 0.0, 0.0, &[-50.0])).unwrap();
        survey.push(point(2, 2.0, 0.0, &[-50.0])).unwrap();
        assert_eq!(survey.grid_cell_m(), Some(2.0));
        survey.push(point(3, 1.0, 0.0, &[-50.0])).unwrap();
        assert_eq!(survey.grid_cell_m(), Some(1.0));
    }
}
