//! The evaluation's measures: matching a frame's detection to the ground truth (IoU), precision
//! and recall over frames, and error statistics (RMSE, percentiles from `crate::stats`, the
//! empirical CDF).

use serde::Serialize;

use crate::geometry::PixelRect;
use crate::stats::{mean, percentile_linear, rmse};

/// PASCAL VOC's criterion, which the issue adopts: a detection is right when its box overlaps
/// the ground-truth box by IoU >= 0.5.
pub const IOU_TRUE_POSITIVE: f64 = 0.5;

/// The object's boxes in one frame: its visible pixels (`GroundTruth::bbox`) and its whole
/// silhouette regardless of occluders (`full_bbox`). They differ only when something stands in
/// front of it; a detector of the whole object may fit either.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectBoxes {
    pub visible: PixelRect,
    pub full: PixelRect,
}

impl ObjectBoxes {
    /// Whether `detection` overlaps either box by at least [`IOU_TRUE_POSITIVE`].
    pub fn matched_by(&self, detection: &PixelRect, aspect: Option<f64>) -> bool {
        iou(detection, &self.visible, aspect) >= IOU_TRUE_POSITIVE
            || iou(detection, &self.full, aspect) >= IOU_TRUE_POSITIVE
    }
}

/// The ground truth of one frame as the matching needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Truth {
    /// The object is there to be found.
    Observable(ObjectBoxes),
    /// The object is in the image but too occluded or cut off to demand a detection (Caltech's
    /// "ignore" regions): a detection on it is neither right nor wrong.
    Ignored(ObjectBoxes),
    /// The object is not in the image.
    Absent,
}

/// What one frame's detection (at most one per object, as the pipeline reports) counts as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameVerdict {
    TruePositive,
    /// A detection elsewhere while the object was there to be found: one false positive and
    /// one miss.
    Mislocated,
    /// A detection with nothing to find.
    FalsePositive,
    Missed,
    /// Nothing to find and nothing found, or a detection on an ignored object.
    Nothing,
}

/// Intersection over union of `detection` and `truth`, with the ground-truth box first widened
/// or narrowed about its centre to `aspect` (width over height) when `aspect` is given: a
/// detector with a fixed window shape is scored against boxes of that shape, as the Caltech
/// pedestrian benchmark standardises its boxes to the window's 0.41 (Dollar et al., PAMI 2012,
/// section 3.1). Without it, an upright object seen from the side (a tenth as wide as tall)
/// could never reach IoU 0.5 with a 32x80 window.
pub fn iou(detection: &PixelRect, truth: &PixelRect, aspect: Option<f64>) -> f64 {
    match aspect {
        Some(aspect) => detection.iou(&with_aspect(truth, aspect)),
        None => detection.iou(truth),
    }
}

/// `rect` with width `aspect * height`, about the same centre (in continuous coordinates,
/// rounded to whole pixels).
pub fn with_aspect(rect: &PixelRect, aspect: f64) -> PixelRect {
    let width = (f64::from(rect.h) * aspect).round() as i32;
    let centre_x2 = 2 * rect.x + rect.w;
    PixelRect::new((centre_x2 - width).div_euclid(2), rect.y, width, rect.h)
}

/// Scores one frame's detection (if any) against its ground truth.
pub fn verdict(detection: Option<&PixelRect>, truth: &Truth, aspect: Option<f64>) -> FrameVerdict {
    match (detection, truth) {
        (Some(found), Truth::Observable(boxes)) if boxes.matched_by(found, aspect) => {
            FrameVerdict::TruePositive
        }
        (Some(_), Truth::Observable(_)) => FrameVerdict::Mislocated,
        (None, Truth::Observable(_)) => FrameVerdict::Missed,
        (Some(found), Truth::Ignored(boxes)) if boxes.matched_by(found, aspect) => {
            FrameVerdict::Nothing
        }
        (Some(_), _) => FrameVerdict::FalsePositive,
        (None, _) => FrameVerdict::Nothing,
    }
}

/// Counts over frames. Precision and recall are percentages; `None` when undefined (no
/// detection, no object to find).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct DetectionCounts {
    pub true_positives: usize,
    pub false_positives: usize,
    pub false_negatives: usize,
}

impl DetectionCounts {
    pub fn add(&mut self, verdict: FrameVerdict) {
        match verdict {
            FrameVerdict::TruePositive => self.true_positives += 1,
            FrameVerdict::Mislocated => {
                self.false_positives += 1;
                self.false_negatives += 1;
            }
            FrameVerdict::FalsePositive => self.false_positives += 1,
            FrameVerdict::Missed => self.false_negatives += 1,
            FrameVerdict::Nothing => {}
        }
    }

    pub fn from_verdicts(verdicts: impl IntoIterator<Item = FrameVerdict>) -> Self {
        let mut counts = Self::default();
        for v in verdicts {
            counts.add(v);
        }
        counts
    }

    /// TP / (TP + FP), percent.
    pub fn precision_percent(&self) -> Option<f64> {
        percent(
            self.true_positives,
            self.true_positives + self.false_positives,
        )
    }

    /// TP / (TP + FN), percent.
    pub fn recall_percent(&self) -> Option<f64> {
        percent(
            self.true_positives,
            self.true_positives + self.false_negatives,
        )
    }
}

fn percent(part: usize, whole: usize) -> Option<f64> {
    (whole > 0).then(|| 100.0 * part as f64 / whole as f64)
}

/// Statistics of a set of errors (metres). Percentiles interpolate linearly between order
/// statistics (numpy's default), as `rfid::leave_one_out` does.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    pub count: usize,
    pub rmse_m: f64,
    pub mean_m: f64,
    pub min_m: f64,
    pub p50_m: f64,
    pub p90_m: f64,
    pub max_m: f64,
}

impl ErrorStats {
    /// `None` for no errors. Non-finite errors are a caller's bug and are not filtered.
    pub fn of(errors: &[f64]) -> Option<Self> {
        if errors.is_empty() {
            return None;
        }
        let mut sorted = errors.to_vec();
        sorted.sort_by(f64::total_cmp);
        Some(Self {
            count: sorted.len(),
            rmse_m: rmse(&sorted),
            mean_m: mean(&sorted),
            min_m: sorted[0],
            p50_m: percentile_linear(&sorted, 50.0),
            p90_m: percentile_linear(&sorted, 90.0),
            max_m: sorted[sorted.len() - 1],
        })
    }
}

/// The empirical CDF as its steps: (error, share of errors <= it), one point per distinct error,
/// ascending.
pub fn cdf(errors: &[f64]) -> Vec<(f64, f64)> {
    let mut sorted = errors.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len() as f64;
    let mut steps: Vec<(f64, f64)> = Vec::new();
    for (i, &e) in sorted.iter().enumerate() {
        let share = (i + 1) as f64 / n;
        match steps.last_mut() {
            Some(last) if last.0 == e => last.1 = share,
            _ => steps.push((e, share)),
        }
    }
    steps
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x: i32, y: i32, w: i32, h: i32) -> PixelRect {
        PixelRect::new(x, y, w, h)
    }

    #[test]
    fn iou_with_and_without_the_window_aspect() {
        let cases = [
            // Same box: 1.
            (rect(0, 0, 40, 100), rect(0, 0, 40, 100), None, 1.0),
            // Shifted by half its width: 20*100 / (2*4000 - 2000) = 1/3.
            (rect(20, 0, 40, 100), rect(0, 0, 40, 100), None, 1.0 / 3.0),
            // A 40x100 window over a 10x100 side view: 1000 / 4000 = 0.25 raw...
            (rect(0, 0, 40, 100), rect(15, 0, 10, 100), None, 0.25),
            // ...and 1 once the truth is widened to 0.4 x 100 = 40 about its centre x = 20.
            (rect(0, 0, 40, 100), rect(15, 0, 10, 100), Some(0.4), 1.0),
            // Disjoint: 0.
            (rect(0, 0, 10, 10), rect(50, 50, 10, 10), Some(0.4), 0.0),
        ];
        for (detection, truth, aspect, expected) in cases {
            let got = iou(&detection, &truth, aspect);
            assert!(
                (got - expected).abs() < 1e-12,
                "{detection:?} {truth:?}: {got}"
            );
        }
        // Centre kept: 11 wide at x = 10 (centre 15.5) -> 0.4 * 100 = 40 wide from 15.5 - 20.
        assert_eq!(
            with_aspect(&rect(10, 5, 11, 100), 0.4),
            rect(-5, 5, 40, 100)
        );
    }

    #[test]
    fn verdicts_cover_every_case() {
        let whole = rect(100, 100, 40, 100);
        let truth = ObjectBoxes {
            visible: whole,
            full: whole,
        };
        let on = rect(102, 98, 40, 104);
        let off = rect(300, 100, 40, 100);
        // The lower 30 px hidden by a box in front: a detection of the whole object matches the
        // full silhouette (IoU 1) though only 0.3 of it with the visible part.
        let occluded = ObjectBoxes {
            visible: rect(100, 100, 40, 30),
            full: whole,
        };
        let cases = [
            (
                Some(whole),
                Truth::Observable(occluded),
                FrameVerdict::TruePositive,
            ),
            (
                Some(on),
                Truth::Observable(truth),
                FrameVerdict::TruePositive,
            ),
            (
                Some(off),
                Truth::Observable(truth),
                FrameVerdict::Mislocated,
            ),
            (None, Truth::Observable(truth), FrameVerdict::Missed),
            (Some(on), Truth::Ignored(truth), FrameVerdict::Nothing),
            (
                Some(off),
                Truth::Ignored(truth),
                FrameVerdict::FalsePositive,
            ),
            (Some(off), Truth::Absent, FrameVerdict::FalsePositive),
            (None, Truth::Absent, FrameVerdict::Nothing),
        ];
        for (detection, truth, expected) in cases {
            assert_eq!(
                verdict(detection.as_ref(), &truth, Some(0.4)),
                expected,
                "{detection:?} {truth:?}"
            );
        }
    }

    #[test]
    fn precision_and_recall_of_known_counts() {
        // 7 right, 1 mislocated, 1 stray, 1 missed: TP 7, FP 2, FN 2 -> 77.78% and 77.78%.
        let verdicts = [FrameVerdict::TruePositive; 7].into_iter().chain([
            FrameVerdict::Mislocated,
            FrameVerdict::FalsePositive,
            FrameVerdict::Missed,
            FrameVerdict::Nothing,
        ]);
        let counts = DetectionCounts::from_verdicts(verdicts);
        assert_eq!(
            counts,
            DetectionCounts {
                true_positives: 7,
                false_positives: 2,
                false_negatives: 2
            }
        );
        assert!((counts.precision_percent().unwrap() - 700.0 / 9.0).abs() < 1e-12);
        assert!((counts.recall_percent().unwrap() - 700.0 / 9.0).abs() < 1e-12);
        // Nothing detected, nothing to find: both undefined.
        assert_eq!(DetectionCounts::default().precision_percent(), None);
        assert_eq!(DetectionCounts::default().recall_percent(), None);
    }

    #[test]
    fn error_statistics_of_known_values() {
        // [3, 4] -> RMSE sqrt((9 + 16) / 2) = 3.5355; mean 3.5; p90 3 + 0.9 = 3.9.
        let stats = ErrorStats::of(&[4.0, 3.0]).unwrap();
        assert!((stats.rmse_m - 12.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(
            (stats.mean_m, stats.min_m, stats.max_m, stats.p50_m),
            (3.5, 3.0, 4.0, 3.5)
        );
        assert!((stats.p90_m - 3.9).abs() < 1e-12);
        assert_eq!(ErrorStats::of(&[]), None);
    }

    #[test]
    fn cdf_steps_merge_ties() {
        // 4 errors, 0.2 twice: steps at 0.1 (1/4), 0.2 (3/4), 0.5 (1).
        assert_eq!(
            cdf(&[0.2, 0.5, 0.1, 0.2]),
            vec![(0.1, 0.25), (0.2, 0.75), (0.5, 1.0)]
        );
        assert!(cdf(&[]).is_empty());
    }
}
