//! A check of the detector's hit threshold (chosen by `vision::recipe` on held-out samples) on
//! validation renders: the object at random placements (none of them Table II's), each located
//! by its own simulated RFID reads and searched by the fused pipeline itself. The test frames
//! play no part in it.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::Serialize;

use super::localization::{Table2Setup, target_for, truth_of};
use super::metrics::{DetectionCounts, FrameVerdict, Truth, verdict};
use super::rfid_cases::{LiveReads, locate_query};
use crate::fusion::pipeline::{
    FrameData, Mode, PipelineOptions, RfidPrior, Scratch, process_frame,
};
use crate::geometry::DepthView;
use crate::sim::scene::{GuitarPlacement, Scene};
use crate::vision::ImageRef;

use super::localization::FrameError;

#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationPlan {
    pub frames: usize,
    /// Floor area the validation placements are drawn from: x and y ranges, metres.
    pub x_range_m: (f64, f64),
    pub y_range_m: (f64, f64),
}

/// The detector's threshold and how the fused pipeline did with it on the validation frames.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    pub hit_threshold: f32,
    pub frames: usize,
    pub observable: usize,
    pub counts: DetectionCounts,
    pub precision: Option<f64>,
    pub recall: Option<f64>,
    pub f1: f64,
}

/// A frame's reported detection: its score and whether it matches the object.
#[derive(Debug, Clone, Copy)]
struct Best {
    score: f32,
    /// The verdict were it reported.
    verdict: FrameVerdict,
    observable: bool,
}

/// How `setup.detector` does at its own hit threshold on `plan.frames` validation renders seeded
/// from `seed`, searched as Table II's frames are (the same site, survey, delta and RoS1 rule).
pub fn validate_hit_threshold(
    setup: &Table2Setup<'_>,
    plan: &CalibrationPlan,
    seed: u64,
) -> Result<Calibration, FrameError> {
    let bests: Vec<Best> = (0..plan.frames)
        .into_par_iter()
        .map_init(Scratch::default, |scratch, index| {
            let mut rng = Pcg64Mcg::seed_from_u64(super::stream_seed(
                seed,
                super::STREAM_CALIBRATION,
                index as u64,
            ));
            let placement = GuitarPlacement {
                x: rng.gen_range(plan.x_range_m.0..=plan.x_range_m.1),
                y: rng.gen_range(plan.y_range_m.0..=plan.y_range_m.1),
                yaw_rad: rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI),
            };
            let frame = Scene::with_guitar(setup.scene, placement, rng.r#gen()).render();
            let query = LiveReads::default().query(
                setup.site,
                placement.x,
                placement.y,
                &[placement.yaw_rad.to_degrees()],
                &mut rng,
            );
            let fix = locate_query(&[setup.survey], &query, setup.locate);
            let depth = DepthView::new(
                frame.depth.width(),
                frame.depth.height(),
                frame.depth.as_raw(),
                frame.depth_scale_m,
            )?;
            let data = FrameData {
                rgb: ImageRef::from(&frame.rgb),
                depth: Some(depth),
            };
            let target = target_for(
                fix.map(|f| RfidPrior::new(f.x, f.y, f.error_m)),
                setup.delta_m,
                setup.detector,
            );
            let outcome = process_frame(
                &frame.camera,
                &data,
                &[target],
                Mode::Fused,
                &PipelineOptions::default(),
                scratch,
            )?;
            let truth = truth_of(&frame.truth, frame.camera.width, frame.camera.height);
            let observable = matches!(truth, Truth::Observable(_));
            Ok(match outcome.found.first() {
                Some(found) => Best {
                    score: found.score,
                    verdict: verdict(Some(&found.bbox), &truth, Some(setup.window_aspect)),
                    observable,
                },
                None => Best {
                    score: f32::NEG_INFINITY,
                    verdict: verdict(None, &truth, Some(setup.window_aspect)),
                    observable,
                },
            })
        })
        .collect::<Result<_, FrameError>>()?;

    let hit_threshold = setup.detector.options.hit_threshold;
    let counts = counts_at(&bests, hit_threshold);
    let denominator = 2 * counts.true_positives + counts.false_positives + counts.false_negatives;
    let f1 = if denominator == 0 {
        0.0
    } else {
        2.0 * counts.true_positives as f64 / denominator as f64
    };
    Ok(Calibration {
        hit_threshold,
        frames: bests.len(),
        observable: bests.iter().filter(|b| b.observable).count(),
        counts,
        precision: counts.precision_percent(),
        recall: counts.recall_percent(),
        f1,
    })
}

/// The counts had the detector reported only windows scoring at least `threshold`.
fn counts_at(bests: &[Best], threshold: f32) -> DetectionCounts {
    DetectionCounts::from_verdicts(bests.iter().map(|b| {
        if b.score >= threshold {
            b.verdict
        } else if b.observable {
            FrameVerdict::Missed
        } else {
            FrameVerdict::Nothing
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_follow_the_threshold() {
        let best = |score, verdict, observable| Best {
            score,
            verdict,
            observable,
        };
        let bests = [
            best(1.0, FrameVerdict::TruePositive, true),
            best(0.2, FrameVerdict::TruePositive, true),
            best(0.5, FrameVerdict::FalsePositive, false),
            best(-0.3, FrameVerdict::Mislocated, true),
        ];
        // Threshold 0: TP at 1.0 and 0.2, FP at 0.5, the -0.3 window dropped -> a miss.
        assert_eq!(
            counts_at(&bests, 0.0),
            DetectionCounts {
                true_positives: 2,
                false_positives: 1,
                false_negatives: 1
            }
        );
        // Threshold 0.6: only the 1.0 window; the two other objects missed.
        assert_eq!(
            counts_at(&bests, 0.6),
            DetectionCounts {
                true_positives: 1,
                false_positives: 0,
                false_negatives: 2
            }
        );
        // Threshold -0.5: the mislocated window counts as a false positive and a miss.
        assert_eq!(
            counts_at(&bests, -0.5),
            DetectionCounts {
                true_positives: 2,
                false_positives: 2,
                false_negatives: 1
            }
        );
    }
}
