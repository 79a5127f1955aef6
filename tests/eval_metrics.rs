//! Table II's rows from a hand-made set of frame records with known answers: RMSE, precision,
//! recall (against the window-shaped and the raw box), the RFID fallback and the error CDF.

use tagsight::eval::localization::{Estimate, FoundRecord, FrameRecord, ModeRecord};
use tagsight::eval::metrics::{FrameVerdict, ObjectBoxes, Truth, cdf, verdict};
use tagsight::eval::summary;
use tagsight::fusion::FixSource;
use tagsight::fusion::pipeline::StageTimings;
use tagsight::geometry::PixelRect;

/// The guitar seen from the side: 20 px wide, 100 tall, at (100, 100).
const SIDE_VIEW: PixelRect = PixelRect::new(100, 100, 20, 100);
/// A 40x100 window on it (the window-shaped box: 0.4 x 100 = 40 wide about x = 110).
const ON_IT: PixelRect = PixelRect::new(90, 100, 40, 100);
const ELSEWHERE: PixelRect = PixelRect::new(400, 100, 40, 100);

fn found(bbox: PixelRect, error_m: f64) -> FoundRecord {
    FoundRecord {
        estimate: Estimate {
            x: 0.0,
            y: 0.0,
            error_m,
        },
        source: FixSource::Depth,
        score: 1.0,
        bbox,
        ros1: PixelRect::new(0, 0, 640, 480),
        ros2: None,
    }
}

fn mode(found: Option<FoundRecord>, time_ms: f64) -> ModeRecord {
    let truth = Truth::Observable(ObjectBoxes {
        visible: SIDE_VIEW,
        full: SIDE_VIEW,
    });
    let bbox = found.map(|f| f.bbox);
    ModeRecord {
        found,
        verdict: verdict(bbox.as_ref(), &truth, Some(0.4)),
        verdict_raw_box: verdict(bbox.as_ref(), &truth, None),
        time_ms,
        // A quarter in depth, the rest in the HOG search.
        stages_ms: StageTimings {
            rfid: 0.0,
            depth: time_ms / 4.0,
            hog: time_ms * 3.0 / 4.0,
        },
    }
}

fn record(index: usize, rfid_error_m: f64, rgb: ModeRecord, fused: ModeRecord) -> FrameRecord {
    FrameRecord {
        index,
        position: index,
        x: 1.0,
        y: 1.0,
        yaw_deg: if index % 2 == 0 { 0.0 } else { 90.0 },
        view: "side",
        off_angle_deg: 90.0,
        observable: true,
        truth_bbox: Some(SIDE_VIEW),
        visible_fraction: 1.0,
        depth_fraction: 1.0,
        rfid: Some(Estimate {
            x: 0.0,
            y: 0.0,
            error_m: rfid_error_m,
        }),
        rfid_claimed_m: Some(1.0),
        rfid_time_ms: 0.01,
        rgb,
        fused,
        fused_paper_square: fused,
        fused_miss: None,
    }
}

#[test]
fn table2_rows_of_four_hand_made_frames() {
    // RFID errors 1, 1, 2, 2 m -> RMSE sqrt(10 / 4) = 1.5811.
    // RGB only: on it, elsewhere, on it, nothing -> TP 2, FP 1, FN 2: precision 2/3, recall 1/2.
    // Fused: on it (0.1 m), on it (0.1 m), on it (0.2 m), nothing -> TP 3, FP 0, FN 1:
    // precision 100%, recall 75%, RMSE sqrt((0.01 + 0.01 + 0.04) / 3) = 0.1414.
    let records = vec![
        record(
            0,
            1.0,
            mode(Some(found(ON_IT, 0.3)), 100.0),
            mode(Some(found(ON_IT, 0.1)), 4.0),
        ),
        record(
            1,
            1.0,
            mode(Some(found(ELSEWHERE, 3.0)), 120.0),
            mode(Some(found(ON_IT, 0.1)), 6.0),
        ),
        record(
            2,
            2.0,
            mode(Some(found(ON_IT, 0.3)), 110.0),
            mode(Some(found(ON_IT, 0.2)), 5.0),
        ),
        record(3, 2.0, mode(None, 90.0), mode(None, 3.0)),
    ];
    let table = summary::table2(&records, 1.5, 2.0);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    // RFID errors 1, 1, 2, 2 against claims of 1 m: half within as claimed, all within twice.
    assert_eq!(table.rfid_details.claimed_coverage_raw, Some(0.5));
    assert_eq!(table.rfid_details.claimed_coverage, Some(1.0));

    assert!(close(table.rfid.rmse_m.unwrap(), 2.5f64.sqrt()));
    assert_eq!(table.rfid.recall, Some(100.0));

    assert_eq!(
        (
            table.rgb.counts.true_positives,
            table.rgb.counts.false_positives,
            table.rgb.counts.false_negatives
        ),
        (2, 1, 2)
    );
    assert!(close(table.rgb.precision.unwrap(), 200.0 / 3.0));
    assert!(close(table.rgb.recall.unwrap(), 50.0));
    // Against the raw 20x100 box a 40x100 window has IoU 0.5 exactly: still a match.
    assert!(close(table.rgb.precision_raw_box.unwrap(), 200.0 / 3.0));
    // Times: mean (100 + 120 + 110 + 90) / 4 = 105, median (100 + 110) / 2 = 105.
    assert!(close(table.rgb.time_ms, 105.0));
    assert!(close(table.rgb.time_median_ms, 105.0));

    assert_eq!(table.fused.precision, Some(100.0));
    assert!(close(table.fused.recall.unwrap(), 75.0));
    assert!(close(table.fused.rmse_m.unwrap(), (0.06f64 / 3.0).sqrt()));
    // With the RFID fix where nothing was found: errors 0.1, 0.1, 0.2, 2 ->
    // sqrt((0.01 + 0.01 + 0.04 + 4) / 4) = 1.00747.
    assert!(close(
        table.fused_details.with_rfid_fallback.unwrap().rmse_m,
        (4.06f64 / 4.0).sqrt()
    ));
    assert!(close(table.fused.time_median_ms, 4.5));
    assert!(close(table.fused.stages_median_ms.depth, 4.5 / 4.0));
    assert!(close(table.fused.stages_median_ms.hog, 4.5 * 3.0 / 4.0));

    // Two directions, two frames each: fused recall 100% at 0 degrees (frames 0 and 2), 50% at
    // 90 (frame 1 found, frame 3 missed).
    let by_yaw: Vec<(f64, Option<f64>)> = table
        .directions
        .iter()
        .map(|d| (d.yaw_deg, d.fused_recall))
        .collect();
    assert_eq!(by_yaw, vec![(0.0, Some(100.0)), (90.0, Some(50.0))]);
}

#[test]
fn a_window_beside_a_side_view_fails_the_raw_box_but_not_the_window_shape() {
    // A 40x100 window shifted 10 px right of the window-shaped box: intersection 30 x 100 with
    // it, IoU 3000 / 5000 = 0.6 (window-shaped); with the raw 20x100 box, intersection 20 x 100,
    // IoU 2000 / 4000 = 0.5 -> also a match; 20 px right: 2000/6000 = 0.33 vs 1000/5000 = 0.2.
    let truth = Truth::Observable(ObjectBoxes {
        visible: SIDE_VIEW,
        full: SIDE_VIEW,
    });
    let shifted = |dx| PixelRect::new(90 + dx, 100, 40, 100);
    assert_eq!(
        verdict(Some(&shifted(10)), &truth, Some(0.4)),
        FrameVerdict::TruePositive
    );
    assert_eq!(
        verdict(Some(&shifted(20)), &truth, Some(0.4)),
        FrameVerdict::Mislocated
    );
    assert_eq!(
        verdict(Some(&shifted(20)), &truth, None),
        FrameVerdict::Mislocated
    );
}

#[test]
fn cdf_of_the_hand_made_errors() {
    // Fused errors 0.1, 0.1, 0.2: steps at 0.1 (2/3) and 0.2 (1).
    let steps = cdf(&[0.2, 0.1, 0.1]);
    assert_eq!(steps.len(), 2);
    assert_eq!(steps[0].0, 0.1);
    assert!((steps[0].1 - 2.0 / 3.0).abs() < 1e-12);
    assert_eq!(steps[1], (0.2, 1.0));
}
