//! Table II: the object at each test position in each direction; one RFID query and one
//! rendered RGB-D frame per placement, searched by the pipeline in RGB-only mode (whole image)
//! and fused mode (RFID region of search, depth RoS2) under both RoS1 rules.
//!
//! Frames are rendered in parallel a batch at a time; the pipeline then runs on this thread
//! alone, one frame after another, so its times are single-threaded.

use std::time::Instant;

use image::RgbImage;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

use super::metrics::{FrameVerdict, ObjectBoxes, Truth, verdict, with_aspect};
use super::rfid_cases::{LiveReads, RssiQuery, fix_error_m, locate_query};
use crate::fusion::pipeline::{
    Found, FrameData, Mode, ObjectDetector, PipelineOptions, RfidPrior, Scratch, StageTimings,
    Target, process_frame,
};
use crate::geometry::{DepthView, FloorSquare, GeometryError, PixelRect, Ros1Rule};
use crate::rfid::{LocateParams, Survey};
use crate::sim::SimSite;
use crate::sim::scene::{
    Frame, GUITAR_SIZE_M, GroundTruth, GuitarPlacement, Scene, SceneConfig, View,
};
use crate::vision::depth::{DepthSegmenter, ObjectSize};
use crate::vision::{ImageRef, VisionError};

pub use super::records::{Estimate, FoundRecord, FrameRecord, MissCause, ModeRecord};

/// An object is there to be found when at least half of its silhouette is visible and it is
/// not cut by the image border; otherwise a detection on it is ignored (Caltech's rule for
/// heavily occluded and truncated people, Dollar et al. 2012).
pub const MIN_OBSERVABLE_VISIBLE_FRACTION: f64 = 0.5;

/// The object id the pipeline reports the guitar under.
const OBJECT_ID: i64 = 1;

/// Table II's test positions: 5 along x by 4 along y over the part of the floor the camera sees
/// whole (from 2 m to 5.2 m in front of it), 0.8 m and 0.6 m apart.
pub fn table2_positions() -> Vec<(f64, f64)> {
    let xs = [1.4, 2.2, 3.0, 3.8, 4.6];
    let ys = [0.3, 0.9, 1.5, 2.1];
    ys.iter()
        .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
        .collect()
}

/// The paper's four object directions: world yaws 0, 90, 180 and 270 degrees (the camera looks
/// along +x, so 180 faces it and 0 turns the black back to it).
pub fn table2_orientations_deg() -> Vec<f64> {
    vec![0.0, 90.0, 180.0, 270.0]
}

/// One placement of Table II.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub index: usize,
    pub position: usize,
    pub x: f64,
    pub y: f64,
    pub yaw_deg: f64,
    pub scene_seed: u64,
}

/// A region holds the object when it covers this share of the ground-truth box.
const HOLDS_OBJECT_SHARE: f64 = 0.9;

/// The inputs every frame shares.
pub struct Table2Setup<'a> {
    pub scene: &'a SceneConfig,
    pub site: &'a SimSite,
    pub survey: &'a Survey,
    pub locate: &'a LocateParams,
    pub delta_m: f64,
    pub detector: &'a ObjectDetector,
    pub window_aspect: f64,
}

/// All placements: positions in order, each in every direction.
pub fn placements(positions: &[(f64, f64)], orientations_deg: &[f64], seed: u64) -> Vec<Placement> {
    positions
        .iter()
        .enumerate()
        .flat_map(|(position, &(x, y))| {
            orientations_deg
                .iter()
                .map(move |&yaw_deg| (position, x, y, yaw_deg))
        })
        .enumerate()
        .map(|(index, (position, x, y, yaw_deg))| Placement {
            index,
            position,
            x,
            y,
            yaw_deg,
            scene_seed: super::stream_seed(seed, super::STREAM_SCENES, index as u64),
        })
        .collect()
}

/// The RFID query of every placement (the tag on the object's front, facing its direction),
/// read on the query day, in placement order on one clock.
pub fn rfid_queries(site: &SimSite, placements: &[Placement], seed: u64) -> Vec<RssiQuery> {
    let mut rng = Pcg64Mcg::seed_from_u64(super::stream_seed(seed, super::STREAM_TABLE2_READS, 0));
    let mut live = LiveReads::default();
    placements
        .iter()
        .map(|p| live.query(site, p.x, p.y, &[p.yaw_deg], &mut rng))
        .collect()
}

/// An annotated frame for the report: truth, RoS1, RoS2 and what each mode found.
pub struct ExampleFrame {
    pub index: usize,
    pub image: RgbImage,
}

/// Runs Table II over `placements` (with their RFID `queries`), `batch` frames rendered at a
/// time. Returns the records in placement order and an annotated example frame.
pub fn run_frames(
    setup: &Table2Setup<'_>,
    placements: &[Placement],
    queries: &[RssiQuery],
    batch: usize,
) -> Result<(Vec<FrameRecord>, Option<ExampleFrame>), FrameError> {
    let mut scratch = Scratch::default();
    let mut segmenter = DepthSegmenter::default();
    let mut records = Vec::with_capacity(placements.len());
    let mut example: Option<(u8, ExampleFrame)> = None;
    for (chunk, chunk_queries) in placements
        .chunks(batch.max(1))
        .zip(queries.chunks(batch.max(1)))
    {
        let frames: Vec<Frame> = chunk
            .par_iter()
            .map(|p| {
                let placement = GuitarPlacement {
                    x: p.x,
                    y: p.y,
                    yaw_rad: p.yaw_deg.to_radians(),
                };
                Scene::with_guitar(setup.scene, placement, p.scene_seed).render()
            })
            .collect();
        for ((placement, query), frame) in chunk.iter().zip(chunk_queries).zip(&frames) {
            if records.is_empty() {
                // Warm the scratch buffers up once, untimed, as a worker would have.
                run_frame(setup, placement, query, frame, &mut scratch, &mut segmenter)?;
            }
            let record = run_frame(setup, placement, query, frame, &mut scratch, &mut segmenter)?;
            // Best shown: a frame the fused pipeline got and the whole-image search did not,
            // else one it got, else the first.
            let fused_right = record.fused.verdict == FrameVerdict::TruePositive;
            let rank = match (
                fused_right,
                record.rgb.verdict == FrameVerdict::TruePositive,
            ) {
                (true, false) => 2,
                (true, true) => 1,
                _ => 0,
            };
            if example.as_ref().is_none_or(|(best, _)| rank > *best) {
                let image = super::plots::annotate_frame(frame, &record);
                example = Some((
                    rank,
                    ExampleFrame {
                        index: record.index,
                        image,
                    },
                ));
            }
            records.push(record);
        }
    }
    Ok((records, example.map(|(_, e)| e)))
}

#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    #[error("frame depth: {0}")]
    Depth(#[from] GeometryError),
    #[error("pipeline: {0}")]
    Pipeline(#[from] VisionError),
}

fn run_frame(
    setup: &Table2Setup<'_>,
    placement: &Placement,
    query: &RssiQuery,
    frame: &Frame,
    scratch: &mut Scratch,
    segmenter: &mut DepthSegmenter,
) -> Result<FrameRecord, FrameError> {
    let started = Instant::now();
    let fix = locate_query(&[setup.survey], query, setup.locate);
    let rfid_time_ms = started.elapsed().as_secs_f64() * 1e3;
    let rfid = fix.as_ref().map(|f| Estimate {
        x: f.x,
        y: f.y,
        error_m: fix_error_m(f, query),
    });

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
    let target = target_for(fix.as_ref().map(rfid_prior), setup.delta_m, setup.detector);
    let truth = truth_of(&frame.truth, frame.camera.width, frame.camera.height);
    let mut run = |mode: Mode, rule: Ros1Rule, extra_ms: f64| -> Result<ModeRecord, FrameError> {
        let options = PipelineOptions { ros1_rule: rule };
        let started = Instant::now();
        let outcome = process_frame(&frame.camera, &data, &[target], mode, &options, scratch)?;
        let time_ms = started.elapsed().as_secs_f64() * 1e3 + extra_ms;
        let found = outcome.found.iter().find(|f| f.object_id == OBJECT_ID);
        Ok(mode_record(
            found,
            &truth,
            &frame.truth,
            setup.window_aspect,
            time_ms,
            outcome.timings,
        ))
    };
    let rgb = run(Mode::Rgb, Ros1Rule::ObjectVolume, 0.0)?;
    let fused = run(Mode::Fused, Ros1Rule::ObjectVolume, rfid_time_ms)?;
    let fused_paper_square = run(Mode::Fused, Ros1Rule::PaperSquare, rfid_time_ms)?;
    let fused_miss = match (fused.verdict, truth) {
        (FrameVerdict::Missed | FrameVerdict::Mislocated, Truth::Observable(boxes)) => Some(
            miss_cause(setup, frame, &depth, target.rfid, boxes.full, segmenter),
        ),
        _ => None,
    };
    Ok(FrameRecord {
        index: placement.index,
        position: placement.position,
        x: placement.x,
        y: placement.y,
        yaw_deg: placement.yaw_deg,
        view: view_name(frame.truth.view),
        off_angle_deg: frame.truth.off_angle_rad.to_degrees(),
        observable: matches!(truth, Truth::Observable(_)),
        truth_bbox: frame.truth.bbox,
        visible_fraction: frame.truth.visible_fraction,
        depth_fraction: if frame.truth.visible_pixels == 0 {
            0.0
        } else {
            frame.truth.depth_pixels as f64 / frame.truth.visible_pixels as f64
        },
        rfid,
        rfid_claimed_m: fix.as_ref().map(|f| f.error_m),
        rfid_time_ms,
        rgb,
        fused,
        fused_paper_square,
        fused_miss,
    })
}

/// Replays the fused pipeline's region steps on a missed frame (see [`MissCause`]).
fn miss_cause(
    setup: &Table2Setup<'_>,
    frame: &Frame,
    depth: &DepthView<'_>,
    rfid: Option<RfidPrior>,
    truth: PixelRect,
    segmenter: &mut DepthSegmenter,
) -> MissCause {
    let Some(RfidPrior { x, y, .. }) = rfid else {
        return MissCause::NoRfidFix;
    };
    let camera = &frame.camera;
    let square = FloorSquare::new(x, y, setup.delta_m);
    if !camera.floor_square_in_view(&square) {
        return MissCause::SquareOutOfView;
    }
    let (width_m, height_m) = GUITAR_SIZE_M;
    let ros1 = camera
        .ros1(Ros1Rule::ObjectVolume, &square, height_m)
        .clip(camera.width, camera.height);
    if !holds(&ros1, &truth) {
        return MissCause::Ros1MissesObject;
    }
    let size = ObjectSize { width_m, height_m };
    let ros2 = segmenter
        .ros2(
            depth,
            camera,
            &camera.floor_in_camera(),
            ros1,
            &square,
            &size,
        )
        .map(|r| r.rect);
    let region = match ros2 {
        Some(ros2) if !holds(&ros2, &truth) => return MissCause::Ros2MissesObject,
        Some(ros2) => ros2,
        None => ros1,
    };
    let window = with_aspect(&truth, setup.window_aspect);
    if ros2.is_some() && (region.w < window.w || region.h < window.h) {
        return MissCause::Ros2NarrowerThanWindow;
    }
    MissCause::Detector
}

fn holds(region: &PixelRect, truth: &PixelRect) -> bool {
    truth.area() > 0
        && region.intersect(truth).area() as f64 >= HOLDS_OBJECT_SHARE * truth.area() as f64
}

fn mode_record(
    found: Option<&Found>,
    truth: &Truth,
    ground: &GroundTruth,
    aspect: f64,
    time_ms: f64,
    stages_ms: StageTimings,
) -> ModeRecord {
    let bbox = found.map(|f| f.bbox);
    ModeRecord {
        found: found.map(|f| FoundRecord {
            estimate: Estimate {
                x: f.x,
                y: f.y,
                error_m: (f.x - ground.position.x).hypot(f.y - ground.position.y),
            },
            source: f.source,
            score: f.score,
            bbox: f.bbox,
            ros1: f.ros1,
            ros2: f.ros2,
        }),
        verdict: verdict(bbox.as_ref(), truth, Some(aspect)),
        verdict_raw_box: verdict(bbox.as_ref(), truth, None),
        time_ms,
        stages_ms,
    }
}

/// The guitar as the pipeline's target: its size, the RFID fix and delta, the detector.
/// The prior a frame is searched with: the fix and its own error estimate. A record's
/// `rfid.error_m` is the error against the truth, which the pipeline must never see.
fn rfid_prior(fix: &crate::rfid::Fix) -> RfidPrior {
    RfidPrior::new(fix.x, fix.y, fix.error_m)
}

pub fn target_for(rfid: Option<RfidPrior>, delta_m: f64, detector: &ObjectDetector) -> Target<'_> {
    let (width_m, height_m) = GUITAR_SIZE_M;
    Target {
        object_id: OBJECT_ID,
        size: ObjectSize { width_m, height_m },
        rfid,
        delta_m,
        detector: Some(detector),
    }
}

/// The frame's ground truth for matching (see [`MIN_OBSERVABLE_VISIBLE_FRACTION`]).
pub fn truth_of(truth: &GroundTruth, width: u32, height: u32) -> Truth {
    let Some(visible) = truth.bbox else {
        return Truth::Absent;
    };
    let full = truth.full_bbox.unwrap_or(visible);
    let cut = full.x <= 0
        || full.y <= 0
        || full.right() >= width as i32
        || full.bottom() >= height as i32;
    let boxes = ObjectBoxes { visible, full };
    if truth.visible_fraction >= MIN_OBSERVABLE_VISIBLE_FRACTION && !cut {
        Truth::Observable(boxes)
    } else {
        Truth::Ignored(boxes)
    }
}

pub fn view_name(view: View) -> &'static str {
    match view {
        View::Front => "front",
        View::Side => "side",
        View::Back => "back",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    fn ground(bbox: Option<PixelRect>, full: Option<PixelRect>, visible: f64) -> GroundTruth {
        GroundTruth {
            position: Point3::origin(),
            yaw_rad: 0.0,
            view: View::Front,
            off_angle_rad: 0.0,
            bbox,
            full_bbox: full,
            visible_pixels: 100,
            depth_pixels: 50,
            visible_fraction: visible,
        }
    }

    /// The eval once sized the RFID gate with the fix's true error, so the truth was always
    /// inside it; the prior must come from the fix alone.
    #[test]
    fn the_rfid_prior_is_the_fix_and_its_claimed_error() {
        let fix = crate::rfid::Fix {
            x: 1.0,
            y: 1.0,
            z: 0.0,
            error_m: 0.2,
            neighbors: Vec::new(),
        };
        let prior = rfid_prior(&fix);
        assert_eq!((prior.x, prior.y, prior.error_m), (1.0, 1.0, 0.2));
        assert_eq!(prior.gate_m(0.5), 0.7);
    }

    #[test]
    fn observability_follows_occlusion_and_the_border() {
        let inside = PixelRect::new(100, 100, 40, 100);
        let at_border = PixelRect::new(0, 100, 40, 100);
        let same = |rect| ObjectBoxes {
            visible: rect,
            full: rect,
        };
        let cases = [
            // Whole and unoccluded: observable.
            (
                ground(Some(inside), Some(inside), 1.0),
                Truth::Observable(same(inside)),
            ),
            // Exactly half visible: still observable.
            (
                ground(Some(inside), Some(inside), 0.5),
                Truth::Observable(same(inside)),
            ),
            // Mostly hidden: ignored.
            (
                ground(Some(inside), Some(inside), 0.3),
                Truth::Ignored(same(inside)),
            ),
            // Touching the left border: cut off, ignored.
            (
                ground(Some(at_border), Some(at_border), 1.0),
                Truth::Ignored(same(at_border)),
            ),
            (ground(None, None, 0.0), Truth::Absent),
        ];
        for (truth, expected) in cases {
            assert_eq!(truth_of(&truth, 640, 480), expected, "{truth:?}");
        }
    }

    #[test]
    fn placements_cover_positions_times_directions_in_order() {
        let p = placements(&[(1.0, 2.0), (3.0, 4.0)], &[0.0, 90.0], 7);
        assert_eq!(p.len(), 4);
        assert_eq!((p[1].position, p[1].yaw_deg), (0, 90.0));
        assert_eq!((p[2].x, p[2].y, p[2].index), (3.0, 4.0, 2));
        assert_ne!(p[0].scene_seed, p[1].scene_seed);
        assert_eq!(
            table2_positions().len(),
            super::super::paper::TABLE2_POSITIONS
        );
    }
}
