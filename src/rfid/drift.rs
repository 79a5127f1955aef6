//! Reader drift from reference tags (LANDMARC's idea): tags fixed at known positions tell how far
//! each reader's RSSI has moved since the survey day, and live readings are corrected by that
//! much before they are matched.
//!
//! A reference tag's reading minus what the survey says it should be at the tag's position is
//! one residual. Antenna gain, cable loss and a reader's calibration shift every tag's RSSI at a
//! reader alike, so the offset of a reader is the median of its recent residuals over all
//! reference tags: the median ignores the multipath fades a single read can suffer.

use std::collections::VecDeque;

use super::Survey;

/// Residuals kept per reader. At a few reads per second per reference tag this spans about a
/// minute: long enough to average fading out, short enough to follow a reader warming up.
pub const DRIFT_RESIDUALS_KEPT: usize = 256;
/// Residuals a reader needs before its offset is used: fewer give a median that one fade moves.
pub const MIN_DRIFT_RESIDUALS: usize = 16;
/// The largest offset believed. Past it, the reference tag has been moved or shielded, or the
/// antenna replaced, and the survey no longer describes the site: correcting would hide that.
pub const MAX_DRIFT_DB: f64 = 15.0;
/// Survey points that predict a reference tag's RSSI: the nearest few, weighted by inverse
/// distance, as WKNN weighs them the other way round.
const PREDICTION_NEIGHBOURS: usize = 4;

/// What the survey says reader `reader` hears from a tag at (x, y): the inverse-distance mean of
/// the nearest points that heard it; `None` where none did.
pub fn survey_rssi_at(survey: &Survey, x: f64, y: f64, reader: usize) -> Option<f64> {
    let mut heard: Vec<(f64, f64)> = survey
        .points()
        .iter()
        .filter_map(|p| {
            let rssi = f64::from(*p.rssi_dbm.get(reader)?);
            rssi.is_finite().then(|| ((p.x - x).hypot(p.y - y), rssi))
        })
        .collect();
    heard.sort_by(|a, b| a.0.total_cmp(&b.0));
    heard.truncate(PREDICTION_NEIGHBOURS);
    if let Some(&(_, rssi)) = heard.iter().find(|(d, _)| *d < 1e-9) {
        return Some(rssi);
    }
    let (sum, weights) = heard.iter().fold((0.0, 0.0), |(sum, weights), &(d, rssi)| {
        (sum + rssi / d, weights + 1.0 / d)
    });
    (weights > 0.0).then(|| sum / weights)
}

/// One reader's recent residuals.
#[derive(Debug, Clone, Default)]
struct ReaderResiduals {
    recent: VecDeque<f64>,
    /// The median of `recent`, kept current on every push.
    median_db: Option<f64>,
}

/// The per-reader offsets of one site, estimated online.
#[derive(Debug, Clone)]
pub struct DriftEstimator {
    readers: Vec<ReaderResiduals>,
}

/// One reader's estimate, for display.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReaderOffset {
    pub reader: usize,
    /// Live RSSI minus survey RSSI: positive when the reader now hears tags louder.
    pub offset_db: f64,
    pub residuals: usize,
    /// Whether live readings are corrected by it (enough residuals, within the bound).
    pub applied: bool,
}

impl DriftEstimator {
    pub fn new(reader_count: usize) -> Self {
        Self {
            readers: vec![ReaderResiduals::default(); reader_count],
        }
    }

    pub fn reader_count(&self) -> usize {
        self.readers.len()
    }

    /// Notes that a reference tag read `rssi_dbm` at `reader` where the survey predicts
    /// `expected_dbm`.
    pub fn observe(&mut self, reader: usize, rssi_dbm: f64, expected_dbm: f64) {
        let residual = rssi_dbm - expected_dbm;
        let Some(slot) = self.readers.get_mut(reader) else {
            return;
        };
        if !residual.is_finite() {
            return;
        }
        if slot.recent.len() == DRIFT_RESIDUALS_KEPT {
            slot.recent.pop_front();
        }
        slot.recent.push_back(residual);
        slot.median_db = median(slot.recent.iter().copied());
    }

    /// The offset that corrects `reader`'s readings, if it is trusted.
    pub fn offset_db(&self, reader: usize) -> Option<f64> {
        let slot = self.readers.get(reader)?;
        let offset = slot.median_db?;
        (slot.recent.len() >= MIN_DRIFT_RESIDUALS && offset.abs() <= MAX_DRIFT_DB).then_some(offset)
    }

    /// `rssi_dbm` as the survey day's reader would have heard it.
    pub fn correct(&self, reader: usize, rssi_dbm: f64) -> f64 {
        rssi_dbm - self.offset_db(reader).unwrap_or(0.0)
    }

    /// Every reader with at least one residual.
    pub fn offsets(&self) -> Vec<ReaderOffset> {
        self.readers
            .iter()
            .enumerate()
            .filter_map(|(reader, slot)| {
                Some(ReaderOffset {
                    reader,
                    offset_db: slot.median_db?,
                    residuals: slot.recent.len(),
                    applied: self.offset_db(reader).is_some(),
                })
            })
            .collect()
    }
}

fn median(values: impl Iterator<Item = f64>) -> Option<f64> {
    let mut values: Vec<f64> = values.collect();
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    let (_, &mut upper, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    if values.len() % 2 == 1 {
        return Some(upper);
    }
    let lower = values[..mid]
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    Some((lower + upper) / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rfid::ReferencePoint;

    fn survey() -> Survey {
        let mut survey = Survey::new(vec!["r1".into(), "r2".into()]);
        for (id, (x, y, r1, r2)) in [
            (0.0, 0.0, -40.0, -80.0),
            (2.0, 0.0, -60.0, -60.0),
            (0.0, 2.0, -60.0, f32::NAN),
            (2.0, 2.0, -70.0, -70.0),
        ]
        .into_iter()
        .enumerate()
        {
            survey
                .push(ReferencePoint {
                    id: id as i64,
                    x,
                    y,
                    z: 0.0,
                    rssi_dbm: vec![r1, r2],
                })
                .unwrap();
        }
        survey
    }

    #[test]
    fn the_survey_predicts_its_own_points_and_interpolates_between() {
        let survey = survey();
        assert_eq!(survey_rssi_at(&survey, 2.0, 0.0, 0), Some(-60.0));
        // Halfway between -40 and -60 along the x axis, the two others farther and equal.
        let mid = survey_rssi_at(&survey, 1.0, 0.0, 0).unwrap();
        assert!((-60.0..-45.0).contains(&mid), "{mid}");
        // r2 heard nothing at (0, 2): only the points that heard it predict.
        let r2 = survey_rssi_at(&survey, 0.0, 2.0, 1).unwrap();
        assert!((-80.0..=-60.0).contains(&r2), "{r2}");
        assert_eq!(survey_rssi_at(&survey, 0.0, 0.0, 5), None);
    }

    #[test]
    fn the_offset_is_the_median_residual_once_enough_are_heard() {
        let mut drift = DriftEstimator::new(2);
        for i in 0..MIN_DRIFT_RESIDUALS - 1 {
            drift.observe(0, -66.0 + (i % 3) as f64 - 1.0, -60.0);
        }
        assert_eq!(drift.offset_db(0), None, "too few residuals");
        assert_eq!(drift.correct(0, -70.0), -70.0);
        // One deep fade among many reads does not move the median.
        drift.observe(0, -95.0, -60.0);
        let offset = drift.offset_db(0).unwrap();
        assert!((offset + 6.0).abs() <= 1.0, "{offset}");
        assert!((drift.correct(0, -70.0) - (-70.0 - offset)).abs() < 1e-12);
        assert_eq!(drift.offset_db(1), None, "r2 never heard a reference tag");
        let offsets = drift.offsets();
        assert_eq!(offsets.len(), 1);
        assert!(offsets[0].applied);
        assert_eq!(offsets[0].residuals, MIN_DRIFT_RESIDUALS);
    }

    #[test]
    fn an_implausible_offset_is_shown_but_not_applied() {
        let mut drift = DriftEstimator::new(1);
        for _ in 0..MIN_DRIFT_RESIDUALS {
            drift.observe(0, -90.0, -60.0);
        }
        assert_eq!(drift.offset_db(0), None);
        assert_eq!(drift.offsets()[0].offset_db, -30.0);
        assert!(!drift.offsets()[0].applied);
    }

    #[test]
    fn old_residuals_fall_out() {
        let mut drift = DriftEstimator::new(1);
        for _ in 0..DRIFT_RESIDUALS_KEPT {
            drift.observe(0, -64.0, -60.0);
        }
        for _ in 0..DRIFT_RESIDUALS_KEPT / 2 + 1 {
            drift.observe(0, -58.0, -60.0);
        }
        assert_eq!(drift.offset_db(0), Some(2.0));
        assert_eq!(drift.offsets()[0].residuals, DRIFT_RESIDUALS_KEPT);
    }

    #[test]
    fn medians_of_odd_and_even_counts() {
        assert_eq!(median([3.0, 1.0, 2.0].into_iter()), Some(2.0));
        assert_eq!(median([4.0, 1.0, 3.0, 2.0].into_iter()), Some(2.5));
        assert_eq!(median(std::iter::empty()), None);
    }
}
