//! Table II's rows from the per-frame records: RMSE, precision, recall and time per frame for
//! each method, per object direction, and the two RoS1 rules side by side.

use serde::Serialize;

use super::metrics::{DetectionCounts, ErrorStats, FrameVerdict};
use super::records::{FrameRecord, MissCause, ModeRecord};
use crate::fusion::pipeline::StageTimings;
use crate::stats::{mean, median};

/// One method's row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodResult {
    /// RMSE of the positions the method reported, metres.
    pub rmse_m: Option<f64>,
    pub errors: Option<ErrorStats>,
    /// Percent; against the window-shaped ground truth.
    pub precision: Option<f64>,
    pub recall: Option<f64>,
    pub counts: DetectionCounts,
    /// Percent, against the raw ground-truth box.
    pub precision_raw_box: Option<f64>,
    pub recall_raw_box: Option<f64>,
    /// Mean and median time per frame, single-threaded, milliseconds.
    pub time_ms: f64,
    pub time_median_ms: f64,
    /// Median of each pipeline stage per frame (zero for RFID only, which runs none).
    pub stages_median_ms: StageTimings,
    /// Frames with a reported position.
    pub reported: usize,
    pub frames: usize,
}

/// Fused-mode details beyond the common row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FusedDetails {
    /// The system's answer on every frame: the vision fix, else the RFID fix.
    pub with_rfid_fallback: Option<ErrorStats>,
    /// Detections whose position came from depth pixels (the rest from the floor under the
    /// window: no depth there).
    pub from_depth: usize,
    pub from_floor: usize,
    /// Frames where depth segmentation gave a RoS2.
    pub with_ros2: usize,
    /// Mean searched area, pixels: RoS2 where there was one, else RoS1.
    pub mean_search_area_px: f64,
    pub mean_ros1_area_px: f64,
    /// Missed objects by the stage that lost them (object-volume rule only: empty otherwise).
    pub miss_causes: Vec<MissCount>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MissCount {
    pub cause: MissCause,
    pub frames: usize,
}

/// RFID-only details.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RfidDetails {
    pub unlocated: usize,
    /// How often the true error is within the fix's claimed error, as claimed and after the
    /// survey's leave-one-out calibration; the service claims 0.68
    /// (`fusion::tracker::ERROR_COVERAGE`).
    pub claimed_coverage_raw: Option<f64>,
    pub claimed_coverage: Option<f64>,
    /// The calibration factor, from the survey alone.
    pub error_scale: f64,
}

/// The share of located frames whose true RFID error is within `scale` times the claimed one.
fn claimed_coverage(records: &[FrameRecord], scale: f64) -> Option<f64> {
    let pairs: Vec<(f64, f64)> = records
        .iter()
        .filter_map(|r| Some((r.rfid?.error_m, r.rfid_claimed_m?)))
        .collect();
    (!pairs.is_empty()).then(|| {
        let covered = pairs
            .iter()
            .filter(|(err, claim)| *err <= claim * scale)
            .count();
        covered as f64 / pairs.len() as f64
    })
}

/// Fig. 11's breakdown: one object direction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DirectionResult {
    pub yaw_deg: f64,
    pub frames: usize,
    /// Views of the object from the camera in these frames ("front", "side", "back").
    pub front: usize,
    pub side: usize,
    pub back: usize,
    pub rfid_rmse_m: Option<f64>,
    pub fused_rmse_m: Option<f64>,
    pub fused_recall: Option<f64>,
    pub rgb_precision: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table2 {
    pub frames: usize,
    pub observable: usize,
    pub delta_m: f64,
    pub rfid: MethodResult,
    pub rfid_details: RfidDetails,
    pub rgb: MethodResult,
    pub fused: MethodResult,
    pub fused_details: FusedDetails,
    pub directions: Vec<DirectionResult>,
}

/// A RoS1 rule's fused row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ros1RuleResult {
    pub rule: &'static str,
    pub result: MethodResult,
    pub details: FusedDetails,
}

pub fn table2(records: &[FrameRecord], delta_m: f64, error_scale: f64) -> Table2 {
    let rfid_errors: Vec<f64> = records
        .iter()
        .filter_map(|r| r.rfid.map(|e| e.error_m))
        .collect();
    let rfid_times: Vec<f64> = records.iter().map(|r| r.rfid_time_ms).collect();
    // RFID always names the right object (the tag's EPC): every fix is a true positive.
    let counts = DetectionCounts {
        true_positives: rfid_errors.len(),
        false_positives: 0,
        false_negatives: records.len() - rfid_errors.len(),
    };
    let stats = ErrorStats::of(&rfid_errors);
    let rfid = MethodResult {
        rmse_m: stats.map(|s| s.rmse_m),
        errors: stats,
        precision: counts.precision_percent(),
        recall: counts.recall_percent(),
        counts,
        precision_raw_box: None,
        recall_raw_box: None,
        time_ms: mean(&rfid_times),
        time_median_ms: median(&rfid_times),
        stages_median_ms: StageTimings::default(),
        reported: rfid_errors.len(),
        frames: records.len(),
    };
    let directions = directions(records);
    Table2 {
        frames: records.len(),
        observable: records.iter().filter(|r| r.observable).count(),
        delta_m,
        rfid_details: RfidDetails {
            unlocated: records.len() - rfid_errors.len(),
            claimed_coverage_raw: claimed_coverage(records, 1.0),
            claimed_coverage: claimed_coverage(records, error_scale),
            error_scale,
        },
        rfid,
        rgb: method(records, |r| &r.rgb),
        fused: method(records, |r| &r.fused),
        fused_details: FusedDetails {
            miss_causes: miss_causes(records),
            ..fused_details(records, |r| &r.fused)
        },
        directions,
    }
}

pub fn ros1_rules(records: &[FrameRecord]) -> Vec<Ros1RuleResult> {
    vec![
        Ros1RuleResult {
            rule: "object_volume",
            result: method(records, |r| &r.fused),
            details: FusedDetails {
                miss_causes: miss_causes(records),
                ..fused_details(records, |r| &r.fused)
            },
        },
        Ros1RuleResult {
            rule: "paper_square",
            result: method(records, |r| &r.fused_paper_square),
            details: fused_details(records, |r| &r.fused_paper_square),
        },
    ]
}

fn method(records: &[FrameRecord], mode: impl Fn(&FrameRecord) -> &ModeRecord) -> MethodResult {
    let errors: Vec<f64> = records
        .iter()
        .filter_map(|r| mode(r).found.map(|f| f.estimate.error_m))
        .collect();
    let times: Vec<f64> = records.iter().map(|r| mode(r).time_ms).collect();
    let counts = DetectionCounts::from_verdicts(records.iter().map(|r| mode(r).verdict));
    let raw = DetectionCounts::from_verdicts(records.iter().map(|r| mode(r).verdict_raw_box));
    let stats = ErrorStats::of(&errors);
    MethodResult {
        rmse_m: stats.map(|s| s.rmse_m),
        errors: stats,
        precision: counts.precision_percent(),
        recall: counts.recall_percent(),
        counts,
        precision_raw_box: raw.precision_percent(),
        recall_raw_box: raw.recall_percent(),
        time_ms: mean(&times),
        time_median_ms: median(&times),
        stages_median_ms: StageTimings {
            rfid: median_of(records, |r| mode(r).stages_ms.rfid),
            depth: median_of(records, |r| mode(r).stages_ms.depth),
            hog: median_of(records, |r| mode(r).stages_ms.hog),
        },
        reported: errors.len(),
        frames: records.len(),
    }
}

fn median_of(records: &[FrameRecord], stage: impl Fn(&FrameRecord) -> f64) -> f64 {
    median(&records.iter().map(stage).collect::<Vec<_>>())
}

fn fused_details(
    records: &[FrameRecord],
    mode: impl Fn(&FrameRecord) -> &ModeRecord,
) -> FusedDetails {
    let fallback: Vec<f64> = records
        .iter()
        .filter_map(|r| {
            mode(r)
                .found
                .map(|f| f.estimate.error_m)
                .or(r.rfid.map(|e| e.error_m))
        })
        .collect();
    let found: Vec<_> = records.iter().filter_map(|r| mode(r).found).collect();
    let area = |rect: &crate::geometry::PixelRect| rect.area() as f64;
    let search: Vec<f64> = found
        .iter()
        .map(|f| area(&f.ros2.unwrap_or(f.ros1)))
        .collect();
    let ros1: Vec<f64> = found.iter().map(|f| area(&f.ros1)).collect();
    FusedDetails {
        with_rfid_fallback: ErrorStats::of(&fallback),
        from_depth: found
            .iter()
            .filter(|f| f.source == crate::fusion::FixSource::Depth)
            .count(),
        from_floor: found
            .iter()
            .filter(|f| f.source == crate::fusion::FixSource::Rgb)
            .count(),
        with_ros2: found.iter().filter(|f| f.ros2.is_some()).count(),
        mean_search_area_px: mean(&search),
        mean_ros1_area_px: mean(&ros1),
        miss_causes: Vec::new(),
    }
}

fn miss_causes(records: &[FrameRecord]) -> Vec<MissCount> {
    let mut counts: Vec<MissCount> = Vec::new();
    for cause in records.iter().filter_map(|r| r.fused_miss) {
        match counts.iter_mut().find(|c| c.cause == cause) {
            Some(count) => count.frames += 1,
            None => counts.push(MissCount { cause, frames: 1 }),
        }
    }
    counts.sort_by_key(|c| std::cmp::Reverse(c.frames));
    counts
}

fn directions(records: &[FrameRecord]) -> Vec<DirectionResult> {
    let mut yaws: Vec<f64> = records.iter().map(|r| r.yaw_deg).collect();
    yaws.sort_by(f64::total_cmp);
    yaws.dedup();
    yaws.into_iter()
        .map(|yaw_deg| {
            let of: Vec<&FrameRecord> = records.iter().filter(|r| r.yaw_deg == yaw_deg).collect();
            let rfid: Vec<f64> = of
                .iter()
                .filter_map(|r| r.rfid.map(|e| e.error_m))
                .collect();
            let fused: Vec<f64> = of
                .iter()
                .filter_map(|r| r.fused.found.map(|f| f.estimate.error_m))
                .collect();
            let fused_counts = DetectionCounts::from_verdicts(of.iter().map(|r| r.fused.verdict));
            let rgb_counts = DetectionCounts::from_verdicts(of.iter().map(|r| r.rgb.verdict));
            let views = |name: &str| of.iter().filter(|r| r.view == name).count();
            DirectionResult {
                yaw_deg,
                frames: of.len(),
                front: views("front"),
                side: views("side"),
                back: views("back"),
                rfid_rmse_m: ErrorStats::of(&rfid).map(|s| s.rmse_m),
                fused_rmse_m: ErrorStats::of(&fused).map(|s| s.rmse_m),
                fused_recall: fused_counts.recall_percent(),
                rgb_precision: rgb_counts.precision_percent(),
            }
        })
        .collect()
}

/// Frames the fused mode got wrong, for the report's diagnosis.
pub fn fused_failures(records: &[FrameRecord]) -> Vec<&FrameRecord> {
    records
        .iter()
        .filter(|r| {
            matches!(
                r.fused.verdict,
                FrameVerdict::Missed | FrameVerdict::Mislocated | FrameVerdict::FalsePositive
            )
        })
        .collect()
}
