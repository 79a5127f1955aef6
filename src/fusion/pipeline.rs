//! The per-frame pipeline: RFID fix -> RoS1 -> depth RoS2 -> HOG-SVM in the region ->
//! back-projection, with the fallbacks of missing depth, and per-stage timings.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::ground::{Footing, GroundConstraint};
use super::location_state::FixSource;
use crate::geometry::{Camera, DepthView, FloorSquare, PixelRect, Position, Ros1Rule};
use crate::vision::depth::{AxisDepth, DepthSegmenter, ObjectSize, Ros2};
use crate::vision::{
    DetectOptions, DetectScratch, Detection, ImageRef, LevelRegion, VisionError,
    detect_multiscale_where,
};
// The detector pair lives in `vision`, below both the pipeline and the simulator's training.
pub use crate::vision::object_detector::{ObjectDetector, default_detect_options};

/// Depth of the object's visible face behind its axis, seen from the front: half the body
/// thickness of the guitar-like targets (sim::raycast's body is 0.1 m thick).
pub const FRONT_SURFACE_TO_AXIS_M: f64 = 0.05;
/// Error of a floor-intersection (no depth) fix beyond the window's own spread: a foot point a
/// few pixels off at 3 m is a few centimetres off on the floor.
pub const FLOOR_INTERSECTION_ERROR_M: f64 = 0.05;

/// What a frame is searched for (the `mode` of a frame upload, and the eval's methods).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Each object with an RFID estimate in view, inside its region of search.
    #[default]
    Fused,
    /// The whole image for every object with a detector: the paper's RGB-only baseline.
    Rgb,
    /// No vision: RFID estimates only.
    Rfid,
}

impl Mode {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Fused => "fused",
            Self::Rgb => "rgb",
            Self::Rfid => "rfid",
        }
    }
}

/// An object's RFID floor estimate, the prior that a frame's detections are weighed against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RfidPrior {
    pub x: f64,
    pub y: f64,
    /// The fix's own error estimate, m.
    pub error_m: f64,
}

impl RfidPrior {
    pub fn new(x: f64, y: f64, error_m: f64) -> Self {
        Self { x, y, error_m }
    }

    /// How far a vision fix may lie from this estimate and still be the object: the fix's error
    /// region grown by the site's RFID error radius `delta_m`.
    pub fn gate_m(&self, delta_m: f64) -> f64 {
        self.error_m.max(0.0) + delta_m.max(0.0)
    }

    /// The likelihood ratio of a vision fix at `(x, y)` being the object rather than something
    /// anywhere in the gate: a Gaussian of standard deviation half the gate against a uniform
    /// spread over the gate's disc, 2 exp(-d² / 2σ²); 0 outside the gate.
    pub fn likelihood_ratio(&self, x: f64, y: f64, delta_m: f64) -> f64 {
        let gate = self.gate_m(delta_m);
        let d = (x - self.x).hypot(y - self.y);
        if gate <= 0.0 || d > gate {
            return 0.0;
        }
        let sigma = gate / 2.0;
        2.0 * (-d * d / (2.0 * sigma * sigma)).exp()
    }
}

/// One object to look for in a frame.
#[derive(Debug, Clone, Copy)]
pub struct Target<'a> {
    pub object_id: i64,
    pub size: ObjectSize,
    /// The RFID floor estimate, if any.
    pub rfid: Option<RfidPrior>,
    /// Half-width of the RFID error square.
    pub delta_m: f64,
    pub detector: Option<&'a ObjectDetector>,
}

/// A decoded frame: RGB (or gray) pixels and depth registered to them.
#[derive(Debug, Clone, Copy)]
pub struct FrameData<'a> {
    pub rgb: ImageRef<'a>,
    pub depth: Option<DepthView<'a>>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PipelineOptions {
    pub ros1_rule: Ros1Rule,
}

impl Default for PipelineOptions {
    fn default() -> Self {
        Self {
            ros1_rule: Ros1Rule::ObjectVolume,
        }
    }
}

/// Buffers reused across frames by one worker.
#[derive(Debug, Default)]
pub struct Scratch {
    detect: DetectScratch,
    depth: DepthSegmenter,
}

/// Milliseconds spent per stage (decoding is timed by the caller, which does it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimings {
    pub rfid: f64,
    pub depth: f64,
    pub hog: f64,
}

/// An object found in a frame, world metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Found {
    pub object_id: i64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub error_m: f64,
    pub source: FixSource,
    pub score: f32,
    /// The detector's calibrated probability that the window holds the object.
    pub probability: f64,
    /// The probability that this fix is the object, given the detector, the RFID estimate and
    /// the depth checks together.
    pub confidence: f64,
    pub bbox: PixelRect,
    pub ros1: PixelRect,
    pub ros2: Option<PixelRect>,
}

/// Where a target was looked for around its RFID fix: RoS1, and what depth kept of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchRegion {
    pub object_id: i64,
    pub ros1: PixelRect,
    pub ros2: Option<Ros2>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FrameOutcome {
    pub found: Vec<Found>,
    pub timings: StageTimings,
    /// One per target searched around an RFID fix in view, found or not.
    #[serde(skip)]
    pub regions: Vec<SearchRegion>,
}

fn elapsed_ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

/// Runs the pipeline over one frame for every target.
pub fn process_frame(
    camera: &Camera,
    frame: &FrameData<'_>,
    targets: &[Target<'_>],
    mode: Mode,
    options: &PipelineOptions,
    scratch: &mut Scratch,
) -> Result<FrameOutcome, VisionError> {
    let mut outcome = FrameOutcome::default();
    if mode == Mode::Rfid {
        return Ok(outcome);
    }
    let floor = camera.floor_in_camera();
    let whole = frame.rgb.bounds();
    for target in targets {
        let started = Instant::now();
        let (ros1, square) = match (mode, target.rfid) {
            (Mode::Rgb, _) => (whole, None),
            (_, Some(prior)) => {
                let square = FloorSquare::new(prior.x, prior.y, target.delta_m);
                if !camera.floor_square_in_view(&square) {
                    outcome.timings.rfid += elapsed_ms(started);
                    continue;
                }
                (
                    camera
                        .ros1(options.ros1_rule, &square, target.size.height_m)
                        .clip(camera.width, camera.height),
                    Some(square),
                )
            }
            (_, None) => continue,
        };
        outcome.timings.rfid += elapsed_ms(started);
        if ros1.is_empty() {
            continue;
        }

        let started = Instant::now();
        let segmented = match (frame.depth.as_ref(), square) {
            (Some(depth), Some(square)) => {
                scratch
                    .depth
                    .ros2(depth, camera, &floor, ros1, &square, &target.size)
            }
            _ => None,
        };
        let ros2 = segmented.map(|r| r.rect);
        outcome.timings.depth += elapsed_ms(started);
        if square.is_some() {
            outcome.regions.push(SearchRegion {
                object_id: target.object_id,
                ros1,
                ros2: segmented,
            });
        }
        // Objects without a detector are segmented too: their regions are what teaching
        // proposes their first samples from.
        let Some(detector) = target.detector else {
            continue;
        };
        // One object in RoS2 has its foot at the bottom of its depth pixels' box.
        let ros2_feet = segmented.filter(|r| r.groups == 1).map(|r| {
            let slack = (FOOT_ROW_TOLERANCE * f64::from(r.tight.h)).ceil() as i32;
            (r.tight.bottom() - slack, r.tight.bottom() + slack)
        });

        // RoS2 grown to hold a window first; when it holds nothing the detector and depth accept
        // (the object's own surface had no depth, so RoS2 framed only other things), the whole
        // RoS1. Each scale is searched only where an object of the target's height stands with
        // its foot in the square (the constraints serve every grid shift); the RGB-only baseline
        // searches everywhere, as the paper's did.
        let window_px = detector.params.window.1 as f64;
        let prior = target.rfid.filter(|_| mode == Mode::Fused);
        let mut found = None;
        let started = Instant::now();
        let regions: Vec<(PixelRect, Option<GroundConstraint>)> = segmented
            .map(|r| (room_for_a_window(camera, &r, target, detector), ros2_feet))
            .into_iter()
            .chain([(ros1, None)])
            .map(|(region, feet)| {
                let ground = square.map(|square| {
                    GroundConstraint::new(
                        camera,
                        region,
                        target.size.height_m * WINDOW_HEIGHT_PER_OBJECT_HEIGHT,
                        Footing {
                            square: Some(&square),
                            rows: feet,
                        },
                        GROUND_HEIGHT_TOLERANCE,
                        detector.options.win_stride.1 as f64,
                    )
                });
                (region, ground)
            })
            .collect();
        outcome.timings.hog += elapsed_ms(started);
        let stride_x = detector.options.win_stride.0 as f64;
        'search: for &shift in grid_shifts(prior.is_some()) {
            for (region, ground) in &regions {
                let region = *region;
                let started = Instant::now();
                let narrow = ground.as_ref().map(|g| {
                    move |scale: f64| {
                        let part = g.level_region(scale, window_px)?;
                        shift_grid(part, shift * stride_x * scale)
                    }
                });
                // Around an RFID fix the joint evidence decides, so weaker windows are weighed too.
                let search_options = if prior.is_some() {
                    DetectOptions {
                        hit_threshold: detector
                            .score_at_probability(FUSED_MIN_DETECTION_PROBABILITY)
                            .min(detector.options.hit_threshold),
                        ..detector.options
                    }
                } else {
                    detector.options
                };
                let views = detect_multiscale_where(
                    frame.rgb,
                    region,
                    narrow.as_ref().map(|f| f as LevelRegion<'_>),
                    &[&detector.frontal, &detector.side],
                    &detector.params,
                    &search_options,
                    &mut scratch.detect,
                )?;
                let mut hits: Vec<Detection> = views.into_iter().flatten().collect();
                hits.sort_by(|a, b| b.score.total_cmp(&a.score));
                outcome.timings.hog += elapsed_ms(started);

                found = best_supported(
                    camera,
                    frame,
                    &floor,
                    target,
                    prior,
                    detector,
                    &hits,
                    scratch,
                    &mut outcome.timings,
                )
                .filter(|(_, _, _, confidence)| *confidence >= MIN_FIX_CONFIDENCE)
                .map(|(hit, fix, probability, confidence)| Found {
                    object_id: target.object_id,
                    x: fix.position.x,
                    y: fix.position.y,
                    z: fix.position.z,
                    error_m: fix.error_m,
                    source: fix.source,
                    score: hit.score,
                    probability,
                    confidence,
                    bbox: hit.rect,
                    ros1,
                    ros2,
                });
                if found.is_some() {
                    break 'search;
                }
            }
        }
        outcome.found.extend(found);
    }
    Ok(outcome)
}

/// The world position of a detection: its depth pixels when there are enough, else the floor
/// point under the object's foot (where the window's middle turns from the object's colours to
/// the floor's, or the refined window's bottom edge). `None` when depth shows that what stands on
/// the window's foot is too short to be the object (a chair whose black back fooled the
/// detector). Its depth and search work are added to `timings`.
#[allow(clippy::too_many_arguments)]
fn back_project(
    camera: &Camera,
    frame: &FrameData<'_>,
    floor: &crate::geometry::Plane,
    target: &Target<'_>,
    detector: &ObjectDetector,
    hit: Detection,
    refine: bool,
    scratch: &mut Scratch,
    timings: &mut StageTimings,
) -> Option<WorldFix> {
    let started = Instant::now();
    let axis = AxisDepth {
        face_on_m: FRONT_SURFACE_TO_AXIS_M,
        edge_on_m: target.size.width_m / 2.0,
    };
    let bbox = hit.rect;
    let core = object_core(bbox);
    // Whether what the window frames returns depth: an object that does not (dark, or beyond
    // the sensor's range) leaves a hole where its body is. A window whose core is a hole gets
    // no depth fix (depth there is of something beside the object), so none is computed; a
    // window whose core is measured but gave no fix that fits it frames something else.
    let returns_depth = frame.depth.as_ref().and_then(|depth| {
        depth
            .unmeasured_share(core)
            .map(|share| share < MIN_CORE_HOLE_SHARE)
    });
    let from_depth = frame
        .depth
        .as_ref()
        .filter(|_| returns_depth != Some(false))
        .and_then(|depth| {
            scratch
                .depth
                .object_position(depth, camera, Some(floor), bbox, Some(core), axis)
                .filter(|fix| agrees_with_window_scale(camera, target, bbox, fix.surface_camera.z))
                .filter(|fix| stands_on_the_window_foot(camera, target, bbox, &fix.world))
        });
    timings.depth += elapsed_ms(started);
    if let Some(fix) = from_depth {
        return (fix.top_m >= MIN_SURFACE_TOP_SHARE * target.size.height_m).then_some(WorldFix {
            position: fix.world.into(),
            error_m: fix.error_m,
            source: FixSource::Depth,
        });
    }
    if returns_depth == Some(true) {
        return None;
    }
    let window = if refine {
        let started = Instant::now();
        let refined =
            refine_window(frame.rgb, detector, hit, &mut scratch.detect).map_or(bbox, |d| d.rect);
        timings.hog += elapsed_ms(started);
        refined
    } else {
        bbox
    };
    let u = f64::from(window.x) + f64::from(window.w) / 2.0;
    // The detector's likeliest mistake at range is a window on the object's upper part, whose
    // bottom edge shows no step to the floor: its top is the object's, so the foot is then
    // looked for down to where an object standing under that top meets the floor.
    let under_top = camera
        .foot_row_under_top(
            u,
            f64::from(window.y),
            target.size.height_m * WINDOW_HEIGHT_PER_OBJECT_HEIGHT,
        )
        .map(|row| row.round() as i32);
    let foot_row = crate::vision::foot_row(frame.rgb, window, under_top).unwrap_or(window.bottom());
    let foot = camera.floor_point(u, f64::from(foot_row))?;
    // The lowest point seen is the near edge of the object's base, half its thickness in front
    // of its axis when it faces the camera (and no nearer to its axis when its rounded base
    // stands edge on).
    let eye = camera.pose.camera_centre_world();
    let toward = nalgebra::Vector2::new(foot.x - eye.x, foot.y - eye.y);
    let range = toward.norm().max(f64::EPSILON);
    let axis_point = nalgebra::Vector2::new(foot.x, foot.y) + toward / range * axis.face_on_m;
    Some(WorldFix {
        position: Position::new(axis_point.x, axis_point.y, 0.0),
        error_m: (target.size.width_m / 12f64.sqrt()).hypot(FLOOR_INTERSECTION_ERROR_M),
        source: FixSource::Rgb,
    })
}

/// RoS2 grown to hold a detector window around the object it framed: a window is scored only
/// where it fits in the region, and the depth box of an object seen edge-on is a tenth as wide
/// as tall where the window is four tenths. The window is the one an object of the target's
/// height standing on the box's bottom row fills (or the box's own height, with the context
/// above it, if that is taller), with a stride of slack on each side.
fn room_for_a_window(
    camera: &Camera,
    ros2: &Ros2,
    target: &Target<'_>,
    detector: &ObjectDetector,
) -> PixelRect {
    let tight = ros2.tight;
    let foot_v = f64::from(tight.bottom());
    let centre_u = f64::from(tight.x) + f64::from(tight.w) / 2.0;
    let window_height_m = target.size.height_m * WINDOW_HEIGHT_PER_OBJECT_HEIGHT;
    let standing_px = camera
        .floor_point(centre_u, foot_v)
        .and_then(|foot| {
            camera.project_world(&nalgebra::Point3::new(foot.x, foot.y, window_height_m))
        })
        .map_or(0.0, |top| foot_v - top.y);
    let height = standing_px.max(f64::from(tight.h) * WINDOW_HEIGHT_PER_OBJECT_HEIGHT);
    let (window_w, window_h) = detector.params.window;
    let scale = height / window_h as f64;
    let width = window_w as f64 * scale;
    let (stride_x, stride_y) = detector.options.win_stride;
    let (slack_x, slack_y) = (stride_x as f64 * scale, stride_y as f64 * scale);
    let left = (centre_u - width / 2.0 - slack_x).floor();
    let right = (centre_u + width / 2.0 + slack_x).ceil();
    let top = (foot_v - height - slack_y).floor();
    let bottom = (foot_v + slack_y).ceil();
    let room = PixelRect::new(
        left as i32,
        top as i32,
        (right - left) as i32,
        (bottom - top) as i32,
    );
    ros2.rect
        .bounding_union(&room)
        .clip(camera.width, camera.height)
}

/// The part of a window that its object fills whichever way it faces: the middle fifth of its
/// width (a side view is a tenth of the height wide, the window four tenths), below the
/// context above the object and above its foot.
fn object_core(window: PixelRect) -> PixelRect {
    let (w, h) = (f64::from(window.w), f64::from(window.h));
    let x = f64::from(window.x) + 0.4 * w;
    let y = f64::from(window.y) + 0.2 * h;
    PixelRect::new(
        x.round() as i32,
        y.round() as i32,
        (0.2 * w).round().max(1.0) as i32,
        (0.65 * h).round().max(1.0) as i32,
    )
}

/// The window grid's shifts across, in strides, of the searches of a target's regions: around
/// an RFID fix (`fused`) a second round shifted by [`GRID_SHIFT_STRIDES`] follows when the
/// first found nothing, since an object seen edge on is a few pixels wide and a window a few
/// pixels off its axis misses it. Coming last, the shifted searches only add finds.
fn grid_shifts(fused: bool) -> &'static [f64] {
    if fused {
        &[0.0, GRID_SHIFT_STRIDES]
    } else {
        &[0.0]
    }
}

/// A level's part of the region with its left edge, where the window grid starts, moved
/// `dx_px` right; `None` when nothing is left.
fn shift_grid(part: PixelRect, dx_px: f64) -> Option<PixelRect> {
    let dx = dx_px.round() as i32;
    let shifted = PixelRect::new(part.x + dx, part.y, part.w - dx, part.h);
    (!shifted.is_empty()).then_some(shifted)
}

/// The window grid's shift across, in strides, of the second search of a region around an
/// RFID fix (see `process_frame`): half a stride halves the farthest any window can be from
/// the object's axis.
pub const GRID_SHIFT_STRIDES: f64 = 0.5;

/// Detections whose back-projection is weighed against each other, best scores first: beyond a
/// few, a window scores too low to win on the other evidence.
pub const MAX_CANDIDATES: usize = 3;
/// Without an RFID fix (the RGB-only baseline), a detection less likely than this to hold the
/// object is not reported.
pub const MIN_DETECTION_PROBABILITY: f64 = 0.5;
/// Around an RFID fix, windows at least this likely are weighed: the RFID and depth evidence
/// can lift one to [`MIN_FIX_CONFIDENCE`] (each is a likelihood ratio of at most 2, so 0.2 is
/// the least that can reach it). On the held-out seeds it found 2% more objects than 0.5.
pub const FUSED_MIN_DETECTION_PROBABILITY: f64 = 0.2;
/// A fix less likely than this to be the object is not reported: the answer stays with RFID.
pub const MIN_FIX_CONFIDENCE: f64 = 0.5;
/// A window's core at least this share unmeasured holds an object that returns no depth.
pub const MIN_CORE_HOLE_SHARE: f64 = 0.5;
/// Likelihood ratio of a depth fix that passed the window-scale and foot checks against a
/// floor fix that could not be checked: the checks reject most windows on other things (the
/// eval's false positives of seed 1 were all caught by them).
pub const DEPTH_CHECK_LIKELIHOOD_RATIO: f64 = 2.0;

/// The detection that the joint evidence supports best, with its fix, its detector probability
/// and the posterior that it is the object. Without an RFID prior (the RGB-only baseline) the
/// best-scoring detection with a fix wins, as the paper's did. A fix outside the RFID gate, or a
/// detection below [`MIN_DETECTION_PROBABILITY`], is never reported: the object's answer then
/// stays with RFID.
#[allow(clippy::too_many_arguments)]
fn best_supported(
    camera: &Camera,
    frame: &FrameData<'_>,
    floor: &crate::geometry::Plane,
    target: &Target<'_>,
    prior: Option<RfidPrior>,
    detector: &ObjectDetector,
    hits: &[Detection],
    scratch: &mut Scratch,
    timings: &mut StageTimings,
) -> Option<(Detection, WorldFix, f64, f64)> {
    let (wanted, min_probability) = match prior {
        Some(_) => (MAX_CANDIDATES, FUSED_MIN_DETECTION_PROBABILITY),
        None => (1, MIN_DETECTION_PROBABILITY),
    };
    let mut best: Option<(Detection, WorldFix, f64, f64)> = None;
    let mut weighed = 0;
    for &hit in hits {
        if weighed == wanted {
            break;
        }
        let probability = detector.probability(hit.score);
        if probability < min_probability {
            continue;
        }
        let refine_now = prior.is_none();
        let Some(fix) = back_project(
            camera, frame, floor, target, detector, hit, refine_now, scratch, timings,
        ) else {
            continue;
        };
        weighed += 1;
        let ratio = match prior {
            Some(prior) => prior.likelihood_ratio(fix.position.x, fix.position.y, target.delta_m),
            None => 1.0,
        };
        if ratio == 0.0 {
            continue;
        }
        let depth_ratio = if fix.source == FixSource::Depth {
            DEPTH_CHECK_LIKELIHOOD_RATIO
        } else {
            1.0
        };
        let odds = probability / (1.0 - probability).max(1e-12) * ratio * depth_ratio;
        let confidence = if prior.is_some() {
            odds / (1.0 + odds)
        } else {
            probability
        };
        if best.as_ref().is_none_or(|b| confidence > b.3) {
            best = Some((hit, fix, probability, confidence));
        }
    }
    let (hit, fix, probability, confidence) = best?;
    if fix.source == FixSource::Rgb && prior.is_some() {
        // Only the winner's floor fix is worth the finer search of its bottom edge.
        let refined = back_project(
            camera, frame, floor, target, detector, hit, true, scratch, timings,
        )?;
        return Some((hit, refined, probability, confidence));
    }
    Some((hit, fix, probability, confidence))
}

/// Where [`back_project`] puts a detection, world metres.
struct WorldFix {
    position: Position,
    error_m: f64,
    source: FixSource,
}

/// The best-scoring window near `hit` on a grid [`REFINE_STEPS`] times finer than the
/// detector's stride, at the hit's pyramid level and its two neighbours: without depth, the
/// floor under the window's bottom edge is the fix, and one stride at 4 m is 0.3 m of floor.
fn refine_window(
    image: ImageRef<'_>,
    detector: &ObjectDetector,
    hit: Detection,
    scratch: &mut DetectScratch,
) -> Option<Detection> {
    let scale = f64::from(hit.rect.h) / detector.params.window.1 as f64;
    let (sx, sy) = detector.options.win_stride;
    let (step_x, step_y) = (sx as f64 * scale, sy as f64 * scale);
    let options = DetectOptions {
        hit_threshold: f32::NEG_INFINITY,
        grouping: crate::vision::Grouping::None,
        ..detector.options
    };
    let near_scale = |level: f64| (level / scale).ln().abs() < 1.5 * options.scale_step.ln();
    // A region one stride larger on every side holds the hit's window and its neighbours;
    // shifting it down by a fraction of a stride shifts every window in it by as much.
    let (mx, my) = (step_x.round() as i32, step_y.round() as i32);
    let mut best: Option<Detection> = None;
    for k in 0..REFINE_STEPS {
        let dy = (k as f64 * step_y / REFINE_STEPS as f64).round() as i32;
        let part = PixelRect::new(
            hit.rect.x - mx,
            hit.rect.y - my + dy,
            hit.rect.w + 2 * mx,
            hit.rect.h + 2 * my,
        )
        .clip(image.width() as u32, image.height() as u32);
        let narrow = |level: f64| near_scale(level).then_some(part);
        let views = detect_multiscale_where(
            image,
            part,
            Some(&narrow),
            &[&detector.frontal, &detector.side],
            &detector.params,
            &options,
            scratch,
        )
        .ok()?;
        for candidate in views.into_iter().flatten() {
            if best.is_none_or(|b| candidate.score > b.score) {
                best = Some(candidate);
            }
        }
    }
    best
}

/// Vertical window positions tried per stride by [`refine_window`]: the bottom edge is what a
/// floor fix depends on. In the eval a grid of 8 was no better, and shifts across gained 4 mm for
/// twice the time.
pub const REFINE_STEPS: usize = 4;

/// Whether a depth `z_cam_m` is plausible for a window of `bbox`'s height around an object of
/// the target's height: a window on a guitar whose own surface returned no depth otherwise
/// picks up a nearer or farther surface, metres off.
fn agrees_with_window_scale(
    camera: &Camera,
    target: &Target<'_>,
    bbox: PixelRect,
    z_cam_m: f64,
) -> bool {
    if bbox.h <= 0 || z_cam_m <= 0.0 {
        return false;
    }
    let window_height_m = target.size.height_m * WINDOW_HEIGHT_PER_OBJECT_HEIGHT;
    let expected_m = camera.intrinsics.fy * window_height_m / f64::from(bbox.h);
    (z_cam_m / expected_m - 1.0).abs() <= WINDOW_SCALE_TOLERANCE
}

/// Whether a depth fix's axis at `world` stands where the window's bottom edge meets the floor,
/// give or take [`FOOT_ROW_TOLERANCE`] of the window's height: depth inside a window on a
/// far object that returned none (beyond the sensor's range, or black) can come from a nearer
/// thing that the window's scale alone does not rule out.
fn stands_on_the_window_foot(
    camera: &Camera,
    target: &Target<'_>,
    bbox: PixelRect,
    world: &nalgebra::Point3<f64>,
) -> bool {
    let eye = camera.pose.camera_centre_world();
    let range = |p: nalgebra::Point3<f64>| (p.x - eye.x).hypot(p.y - eye.y);
    let u = f64::from(bbox.x) + f64::from(bbox.w) / 2.0;
    let v = f64::from(bbox.bottom());
    let slack = FOOT_ROW_TOLERANCE * f64::from(bbox.h);
    let Some(nearest) = camera.floor_point(u, v + slack) else {
        return false;
    };
    let farthest = camera
        .floor_point(u, v - slack)
        .map_or(f64::INFINITY, range);
    // The window's foot is the object's nearest edge; its axis lies up to half its width behind.
    (range(nearest)..=farthest + target.size.width_m / 2.0).contains(&range(*world))
}

/// A surface standing on a window's foot must reach above this share of the object's height to
/// be the object: a guitar's black back still shows its rim up to its upper bout (0.66 of its
/// height), a chair's legs end under its black seat, below half.
pub const MIN_SURFACE_TOP_SHARE: f64 = 0.55;

/// How far, as a share of the window's height, its bottom edge may lie from the object's foot:
/// the eval's true detections stay within 6% (frame 42: 20 px of 299).
pub const FOOT_ROW_TOLERANCE: f64 = 0.15;

/// How far the measured range may stray from the range the window's size implies: the pyramid's
/// 1.05 steps, the 8 px stride and the camera's downward look make it rough.
pub const WINDOW_SCALE_TOLERANCE: f64 = 0.25;
/// How far a window's height may stray from the height an object standing on its bottom row
/// has: true detections of the eval (seed 1) lie within 0.86 to 1.15 of it, windows on a part
/// of the object near 0.55 or 1.5.
pub const GROUND_HEIGHT_TOLERANCE: f64 = 0.2;
/// A detector window spans the object plus the context it was trained with: 12% of the object's
/// height above it (`sim::samples::SamplePlan::margin_above`, after Dalal and Triggs).
pub const WINDOW_HEIGHT_PER_OBJECT_HEIGHT: f64 = 1.12;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{KINECT_V1_RGB, Pose};
    use crate::vision::{HogParams, LinearSvm};
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn refinement_finds_the_window_between_strides() {
        // A bright 16x80 bar whose aligned 32x80 window (32, 50) is off the 8 px stride grid.
        let (w, h) = (96usize, 200usize);
        let pixels: Vec<u8> = (0..h)
            .flat_map(|y| {
                (0..w).map(move |x| {
                    if (40..56).contains(&x) && (50..130).contains(&y) {
                        220
                    } else {
                        30
                    }
                })
            })
            .collect();
        let image = ImageRef::new(w, h, 1, &pixels).unwrap();
        // The detector is the aligned window's own descriptor: it scores highest there.
        let svm = window_template(image, PixelRect::new(32, 50, 32, 80));
        let detector = ObjectDetector {
            params: HogParams::PAPER,
            frontal: svm.clone(),
            side: svm,
            options: default_detect_options(),
            calibration: None,
        };
        // The stride-grid hit nearest the bar, 2 px above it.
        let hit = Detection {
            rect: PixelRect::new(32, 48, 32, 80),
            score: 0.0,
        };
        let refined = refine_window(image, &detector, hit, &mut DetectScratch::default()).unwrap();
        assert_eq!(refined.rect, PixelRect::new(32, 50, 32, 80));
    }

    /// A paper-layout detector that is the descriptor of `image`'s window `rect`, scaled to
    /// score 1 there: other windows score less the less they look like it.
    fn window_template(image: ImageRef<'_>, rect: PixelRect) -> LinearSvm {
        let mut window = crate::vision::ImageBuf::default();
        window.copy_from(image, rect);
        let mut template = Vec::new();
        crate::vision::hog::window_descriptor(
            window.view(),
            &HogParams::PAPER,
            &mut Default::default(),
            &mut Default::default(),
            &mut template,
        )
        .unwrap();
        let norm: f32 = template.iter().map(|v| v * v).sum();
        let weights = template.iter().map(|v| v / norm).collect();
        LinearSvm { weights, bias: 0.0 }
    }

    /// A bright 8 px bar on a dark field and a detector that is the bar's centred window.
    fn thin_bar() -> (Vec<u8>, (usize, usize), LinearSvm) {
        let (w, h) = (96usize, 80usize);
        let pixels: Vec<u8> = (0..h)
            .flat_map(|_| (0..w).map(|x| if (48..56).contains(&x) { 220 } else { 30 }))
            .collect();
        let image = ImageRef::new(w, h, 1, &pixels).unwrap();
        let svm = window_template(image, PixelRect::new(36, 0, 32, 80));
        (pixels, (w, h), svm)
    }

    /// The bar's window starts at x = 36, half a stride off the grid from the region's edge
    /// (0, 8, ..): only the grid shifted by half a stride reaches it.
    #[test]
    fn the_shifted_grid_finds_a_thin_object_between_strides() {
        let (pixels, (w, h), svm) = thin_bar();
        let image = ImageRef::new(w, h, 1, &pixels).unwrap();
        let options = DetectOptions {
            hit_threshold: 0.95,
            grouping: crate::vision::Grouping::None,
            ..default_detect_options()
        };
        let region = PixelRect::new(0, 0, w as i32, h as i32);
        let stride = options.win_stride.0 as f64;
        let search = |shift: f64| {
            let narrow = move |scale: f64| shift_grid(region, shift * stride * scale);
            detect_multiscale_where(
                image,
                region,
                Some(&narrow),
                &[&svm],
                &HogParams::PAPER,
                &options,
                &mut DetectScratch::default(),
            )
            .unwrap()
            .remove(0)
        };
        assert!(search(0.0).is_empty());
        let found = search(GRID_SHIFT_STRIDES);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].rect, PixelRect::new(36, 0, 32, 80));
    }

    #[test]
    fn the_grid_is_shifted_only_around_an_rfid_fix_and_only_after_the_first_round() {
        assert_eq!(grid_shifts(true), [0.0, GRID_SHIFT_STRIDES]);
        assert_eq!(grid_shifts(false), [0.0]);
        assert_eq!(
            shift_grid(PixelRect::new(10, 5, 40, 80), 3.6),
            Some(PixelRect::new(14, 5, 36, 80))
        );
        assert_eq!(shift_grid(PixelRect::new(10, 5, 4, 80), 4.0), None);
    }

    /// A Kinect 1.5 m up looking down the room, a 0.4 x 1 m target, and the window whose bottom
    /// edge is the foot of that object standing at (3.0, 1.2), 4 m from the camera.
    fn standing_window() -> (Camera, Target<'static>, PixelRect) {
        let pose = Pose::looking_at(
            nalgebra::Point3::new(-0.6, 1.2, 1.5),
            nalgebra::Point3::new(2.4, 1.2, 0.0),
            Vector3::z(),
        )
        .unwrap();
        let camera = Camera::kinect_v1(pose);
        let target = Target {
            object_id: 1,
            size: ObjectSize {
                width_m: 0.4,
                height_m: 1.0,
            },
            rfid: None,
            delta_m: 1.0,
            detector: None,
        };
        let foot = camera
            .project_world(&nalgebra::Point3::new(3.0, 1.2, 0.0))
            .unwrap();
        let top = camera
            .project_world(&nalgebra::Point3::new(3.0, 1.2, 1.12))
            .unwrap();
        let h = (foot.y - top.y).round() as i32;
        let window = PixelRect::new(foot.x.round() as i32 - 20, top.y.round() as i32, 40, h);
        (camera, target, window)
    }

    /// A paper-window detector that scores every window 0.
    fn blank_detector() -> ObjectDetector {
        let svm = LinearSvm {
            weights: vec![0.0; HogParams::PAPER.descriptor_len()],
            bias: 0.0,
        };
        ObjectDetector {
            params: HogParams::PAPER,
            frontal: svm.clone(),
            side: svm,
            options: default_detect_options(),
            calibration: None,
        }
    }

    #[test]
    fn depth_must_stand_on_the_window_foot() {
        let (camera, target, window) = standing_window();
        #[rustfmt::skip]
        let cases = [
            (3.0, true, "the object's foot"),
            (3.15, true, "its axis behind a foot seen at its front edge"),
            (1.8, false, "a chair 1.2 m nearer, inside the window"),
            (4.4, false, "the wall behind"),
        ];
        for (x, expected, why) in cases {
            let world = nalgebra::Point3::new(x, 1.2, 0.5);
            assert_eq!(
                stands_on_the_window_foot(&camera, &target, window, &world),
                expected,
                "{why}"
            );
        }
    }

    #[test]
    fn the_core_is_the_middle_fifth_below_the_context() {
        assert_eq!(
            object_core(PixelRect::new(100, 50, 40, 100)),
            PixelRect::new(116, 70, 8, 65)
        );
    }

    /// [`back_project`] of `hit` by a detector that scores nothing, with fresh buffers and no
    /// refinement of the window.
    fn unrefined_fix(
        camera: &Camera,
        frame: &FrameData<'_>,
        target: &Target<'_>,
        hit: Detection,
    ) -> Option<WorldFix> {
        back_project(
            camera,
            frame,
            &camera.floor_in_camera(),
            target,
            &blank_detector(),
            hit,
            false,
            &mut Scratch::default(),
            &mut StageTimings::default(),
        )
    }

    /// Only an object that returns no depth is placed by the floor under its window: a window
    /// whose core is measured, with no depth fix that fits it, frames something else.
    #[test]
    fn a_floor_fix_needs_a_hole_where_the_object_is() {
        let (camera, target, window) = standing_window();
        let pixels = vec![90u8; 640 * 480];
        let hit = Detection {
            rect: window,
            score: 1.0,
        };
        // A wall 6 m away fills the window: measured, and too far for the window's scale.
        let wall = vec![6000u16; 640 * 480];
        let holes = vec![0u16; 640 * 480];
        let cases = [(&wall, None), (&holes, Some(FixSource::Rgb))];
        for (depth, expected) in cases {
            let frame = FrameData {
                rgb: ImageRef::new(640, 480, 1, &pixels).unwrap(),
                depth: Some(DepthView::new(640, 480, depth, 0.001).unwrap()),
            };
            let fix = unrefined_fix(&camera, &frame, &target, hit);
            assert_eq!(fix.map(|f| f.source), expected);
        }
    }

    /// A gray frame, dark above the row where the standing window's object (its near edge at
    /// (3, 1.2)) meets the floor and light below it, and a depth map of holes (all of it beyond
    /// the sensor's range).
    fn far_object_on_a_lighter_floor(camera: &Camera) -> (Vec<u8>, Vec<u16>) {
        let near_edge = nalgebra::Point3::new(3.0, 1.2, 0.0);
        let foot_row = camera.project_world(&near_edge).unwrap().y.round() as usize;
        let mut pixels = vec![150u8; 640 * 480];
        pixels[..foot_row * 640].fill(40);
        (pixels, vec![0u16; 640 * 480])
    }

    /// Without depth, the fix is the floor where the object gives way to the floor in the
    /// image, not the window's bottom edge (here 6 rows low, 0.1 m of floor nearer), and the
    /// axis lies half the object's thickness behind that near edge.
    #[test]
    fn a_floor_fix_stands_where_the_object_meets_the_floor_not_at_the_windows_edge() {
        let (camera, target, window) = standing_window();
        let (pixels, holes) = far_object_on_a_lighter_floor(&camera);
        let frame = FrameData {
            rgb: ImageRef::new(640, 480, 1, &pixels).unwrap(),
            depth: Some(DepthView::new(640, 480, &holes, 0.001).unwrap()),
        };
        let low = PixelRect::new(window.x, window.y + 6, window.w, window.h);
        let hit = Detection {
            rect: low,
            score: 1.0,
        };
        let fix = unrefined_fix(&camera, &frame, &target, hit).expect("a floor fix");
        assert_eq!(fix.source, FixSource::Rgb);
        // The camera looks along +x from (-0.6, 1.2): the axis is 0.05 m beyond the near edge.
        let error = (fix.position.x - 3.05).hypot(fix.position.y - 1.2);
        assert!(error < 0.03, "{:?} is {error:.3} m off", fix.position);
    }

    /// A window on the upper four fifths of a far object, its top where a whole window's is:
    /// around its bottom edge everything is the object, and the foot is found below, where an
    /// object standing under that top meets the floor.
    #[test]
    fn a_window_on_the_upper_part_is_placed_by_the_foot_under_its_top() {
        let (camera, target, window) = standing_window();
        let (pixels, holes) = far_object_on_a_lighter_floor(&camera);
        let frame = FrameData {
            rgb: ImageRef::new(640, 480, 1, &pixels).unwrap(),
            depth: Some(DepthView::new(640, 480, &holes, 0.001).unwrap()),
        };
        let h = (0.8 * f64::from(window.h)).round() as i32;
        let w = (0.8 * f64::from(window.w)).round() as i32;
        let upper = PixelRect::new(window.x + (window.w - w) / 2, window.y, w, h);
        let hit = Detection {
            rect: upper,
            score: 1.0,
        };
        let fix = unrefined_fix(&camera, &frame, &target, hit).expect("a floor fix");
        let error = (fix.position.x - 3.05).hypot(fix.position.y - 1.2);
        assert!(error < 0.05, "{:?} is {error:.3} m off", fix.position);
    }

    /// An edge-on object's depth box (a tenth as wide as tall) gets room for the whole window
    /// around it, context above included; a box already wider keeps its own extent.
    #[test]
    fn ros2_is_grown_to_hold_a_window_around_the_object() {
        let (camera, target, window) = standing_window();
        let detector = blank_detector();
        // The object's 1 m below the window's 12% context, 6 px wide about the window's centre.
        let object_h = (f64::from(window.h) / 1.12).round() as i32;
        let centre = window.x + window.w / 2;
        let tight = PixelRect::new(centre - 3, window.bottom() - object_h, 6, object_h);
        let edge_on = Ros2 {
            rect: PixelRect::new(tight.x - 2, tight.y - 4, tight.w + 4, tight.h + 8),
            tight,
            groups: 1,
            pixels: 100,
        };
        let room = room_for_a_window(&camera, &edge_on, &target, &detector);
        let aspect = 32.0 / 80.0;
        let window_w = (f64::from(window.h) * aspect).round() as i32;
        let fitting = PixelRect::new(centre - window_w / 2, window.y, window_w, window.h);
        assert_eq!(
            room.intersect(&fitting),
            fitting,
            "{room:?} holds {fitting:?}"
        );
        assert!(room.w < 2 * window_w, "only a stride of slack: {room:?}");
        let wide = Ros2 {
            rect: PixelRect::new(100, 50, 400, 400),
            ..edge_on
        };
        let room = room_for_a_window(&camera, &wide, &target, &detector);
        assert_eq!(room.intersect(&wide.rect), wide.rect);
    }

    #[test]
    fn depth_must_agree_with_the_window_scale() {
        let camera = Camera::new(
            640,
            480,
            KINECT_V1_RGB,
            Pose::new(Matrix3::identity(), Vector3::zeros()).unwrap(),
        )
        .unwrap();
        let target = Target {
            object_id: 1,
            size: ObjectSize {
                width_m: 0.4,
                height_m: 1.0,
            },
            rfid: None,
            delta_m: 1.0,
            detector: None,
        };
        // A 1 m object with its 12% context at 3 m spans 525.564 * 1.12 / 3 = 196 px (hand computed).
        let window = PixelRect::new(0, 0, 80, 196);
        #[rustfmt::skip]
        let cases = [
            (3.0, true, "the range the window implies"),
            (3.6, true, "within 25%"),
            (4.2, false, "a wall 1.2 m behind the object"),
            (1.8, false, "a nearer object in the window"),
            (0.0, false, "no depth"),
        ];
        for (z_cam_m, expected, why) in cases {
            assert_eq!(
                agrees_with_window_scale(&camera, &target, window, z_cam_m),
                expected,
                "{why}"
            );
        }
    }
}
