//! Training sets for the guitar's two view detectors, cut from simulated frames as the paper
//! built its own (section III.E, Fig. 7): frontal and side positives cropped at the object's
//! window-shaped box, and negatives from renders without the object. `vision::recipe` trains on
//! them as it does on uploaded samples.
//!
//! Only the pixels a sample needs are rendered: a crop of a frame is the frame of a camera with
//! the same pose and focal lengths, the crop's size, and its principal point moved by the crop's
//! corner, so it costs a fraction of a full frame and shows the same scene.
//!
//! Deterministic: sample i is a pure function of the seed and i (its own rng), so the sets do
//! not depend on the thread count.

use std::f64::consts::{FRAC_PI_4, PI};

use image::RgbImage;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use thiserror::Error;

use super::scene::{Distractor, GroundTruth, GuitarPlacement, Scene, SceneConfig};
use crate::geometry::PixelRect;
use crate::seed::stream_seed;
use crate::vision::recipe::{POSITIVE_MARGIN_ABOVE, POSITIVE_MARGIN_BELOW, window_shaped};
use crate::vision::{HogParams, ImageBuf, ImageRef};

/// "We have built 168 frontal positive samples, 160 side positive samples and 600 negative
/// samples" (paper, section III.E).
pub const PAPER_FRONTAL_POSITIVES: usize = 168;
pub const PAPER_SIDE_POSITIVES: usize = 160;
pub const PAPER_NEGATIVES: usize = 600;

/// Draws allowed per sample before the generator gives up: a placement is redrawn when the
/// object is occluded or its crop leaves the image, which happens for about a third of draws.
const MAX_DRAWS_PER_SAMPLE: usize = 200;

/// A positive is kept only when at least this share of its silhouette is visible: the paper's
/// positives show the whole object.
const MIN_POSITIVE_VISIBLE_FRACTION: f64 = 0.98;

/// Smallest negative crop, in multiples of the window (a smaller one would hold one window).
const MIN_NEGATIVE_WINDOWS: f64 = 1.5;

/// The guitar stands this far behind the camera in object-free renders: out of view, and
/// inside the renderer's room (which extends 1 m behind the camera).
const HIDDEN_BEHIND_CAMERA_M: f64 = 0.5;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum SampleError {
    #[error(
        "no usable {what} sample after {draws} draws (sample {index}): the site shows too little of the floor"
    )]
    NoPlacement {
        what: &'static str,
        index: usize,
        draws: usize,
    },
    #[error("sample plan: {0}")]
    BadPlan(String),
}

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct SamplePlan {
    pub frontal: usize,
    pub side: usize,
    pub negatives: usize,
    /// Share of the frontal positives seen from behind: the frontal detector is the face-on
    /// outline detector, and from behind the guitar shows that outline in black.
    pub back_share: f64,
    /// Share of the negatives that are whole frames; the rest are crops of various sizes, half
    /// of them centred on a distractor (the windows a detector is most likely to fire on).
    pub whole_frame_share: f64,
    /// Context kept above and below the object, as fractions of its box height (Dalal and
    /// Triggs keep a margin around the person in the window). None below by default: the
    /// pipeline takes a detection's bottom edge as the object's foot on the floor when it has
    /// no depth, so the window's bottom must be the foot.
    pub margin_above: f64,
    pub margin_below: f64,
    /// Detector window (width, height): the positives are cut at its aspect.
    pub window: (usize, usize),
}

impl Default for SamplePlan {
    /// The paper's counts and window.
    fn default() -> Self {
        Self {
            frontal: PAPER_FRONTAL_POSITIVES,
            side: PAPER_SIDE_POSITIVES,
            negatives: PAPER_NEGATIVES,
            back_share: 0.35,
            whole_frame_share: 0.1,
            margin_above: POSITIVE_MARGIN_ABOVE,
            margin_below: POSITIVE_MARGIN_BELOW,
            window: HogParams::PAPER.window,
        }
    }
}

impl SamplePlan {
    fn validate(&self) -> Result<(), SampleError> {
        let share = |v: f64| (0.0..=1.0).contains(&v);
        if !share(self.back_share) || !share(self.whole_frame_share) {
            return Err(SampleError::BadPlan(format!(
                "back_share {} and whole_frame_share {} must lie in [0, 1]",
                self.back_share, self.whole_frame_share
            )));
        }
        let margin_ok = |m: f64| m.is_finite() && (0.0..0.5).contains(&m);
        if !margin_ok(self.margin_above) || !margin_ok(self.margin_below) {
            return Err(SampleError::BadPlan(format!(
                "margins {} above and {} below must lie in [0, 0.5)",
                self.margin_above, self.margin_below
            )));
        }
        if self.window.0 == 0 || self.window.1 == 0 {
            return Err(SampleError::BadPlan(format!(
                "window {:?} must be non-empty",
                self.window
            )));
        }
        Ok(())
    }

    /// Width over height of the window: boxes are widened or narrowed to it around their centre.
    pub fn window_aspect(&self) -> f64 {
        self.window.0 as f64 / self.window.1 as f64
    }
}

/// Positives at the window's aspect, as rendered (the recipe resizes them and cuts its part
/// negatives from them at full resolution); negatives from object-free renders larger than the
/// window (scenes for hard-negative mining).
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingSamples {
    pub frontal: Vec<RgbImage>,
    pub side: Vec<RgbImage>,
    pub negatives: Vec<RgbImage>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PositiveKind {
    Front,
    Back,
    Side,
}

/// Builds the sample sets of `plan` on the site of `config`.
pub fn generate(
    config: &SceneConfig,
    plan: &SamplePlan,
    seed: u64,
) -> Result<TrainingSamples, SampleError> {
    plan.validate()?;
    let back_count = (plan.frontal as f64 * plan.back_share).round() as usize;
    let frontal = (0..plan.frontal)
        .into_par_iter()
        .map(|index| {
            let kind = if index < back_count {
                PositiveKind::Back
            } else {
                PositiveKind::Front
            };
            positive(
                config,
                plan,
                kind,
                stream_seed(seed, 1, index as u64),
                index,
            )
        })
        .collect::<Result<Vec<RgbImage>, _>>()?;
    let side = (0..plan.side)
        .into_par_iter()
        .map(|index| {
            positive(
                config,
                plan,
                PositiveKind::Side,
                stream_seed(seed, 2, index as u64),
                index,
            )
        })
        .collect::<Result<Vec<RgbImage>, _>>()?;
    let whole_count = (plan.negatives as f64 * plan.whole_frame_share).round() as usize;
    let negatives = (0..plan.negatives)
        .into_par_iter()
        .map(|index| {
            negative(
                config,
                plan,
                index < whole_count,
                stream_seed(seed, 3, index as u64),
            )
        })
        .collect();
    Ok(TrainingSamples {
        frontal,
        side,
        negatives,
    })
}

/// One positive: a placement of the guitar seen as `kind`, unoccluded and whole in the frame,
/// cropped at its window-shaped box.
fn positive(
    config: &SceneConfig,
    plan: &SamplePlan,
    kind: PositiveKind,
    seed: u64,
    index: usize,
) -> Result<RgbImage, SampleError> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let camera = config.camera();
    let eye = camera.pose.camera_centre_world();
    let frame_rect = PixelRect::new(0, 0, config.width as i32, config.height as i32);
    for _ in 0..MAX_DRAWS_PER_SAMPLE {
        let x = rng.gen_range(0.2..config.site_width_m - 0.2);
        let y = rng.gen_range(0.2..config.site_length_m - 0.2);
        // Angle between the guitar's front and the direction to the camera.
        let off_rad = match kind {
            PositiveKind::Front => rng.gen_range(-FRAC_PI_4..FRAC_PI_4),
            PositiveKind::Back => PI + rng.gen_range(-FRAC_PI_4..FRAC_PI_4),
            PositiveKind::Side => {
                let sign = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                sign * rng.gen_range(FRAC_PI_4..3.0 * FRAC_PI_4)
            }
        };
        let to_camera = (eye.y - y).atan2(eye.x - x);
        let placement = GuitarPlacement {
            x,
            y,
            yaw_rad: to_camera - off_rad,
        };
        let scene_seed = rng.r#gen::<u64>();
        let Some(bounds) = guitar_screen_bounds(config, &placement) else {
            continue;
        };
        // Room for the window-shaped box of any silhouette inside the bounds, plus a pixel.
        let shaped = window_shaped(
            &bounds,
            plan.window_aspect(),
            plan.margin_above,
            plan.margin_below,
        );
        let region = union(&bounds, &shaped);
        let region = PixelRect::new(region.x - 2, region.y - 2, region.w + 4, region.h + 4);
        if region.intersect(&frame_rect) != region {
            continue;
        }
        let scene = Scene::with_guitar(&crop_config(config, &region), placement, scene_seed);
        let crop = scene.render();
        let Some(bbox) = usable_positive(&crop.truth) else {
            continue;
        };
        let cut = window_shaped(
            &bbox,
            plan.window_aspect(),
            plan.margin_above,
            plan.margin_below,
        );
        let crop_rect = PixelRect::new(0, 0, region.w, region.h);
        if cut.intersect(&crop_rect) != cut || cut.is_empty() {
            continue;
        }
        return Ok(crop_of(&crop.rgb, cut));
    }
    Err(SampleError::NoPlacement {
        what: match kind {
            PositiveKind::Front => "frontal",
            PositiveKind::Back => "back",
            PositiveKind::Side => "side",
        },
        index,
        draws: MAX_DRAWS_PER_SAMPLE,
    })
}

/// The guitar's visible box when it is unoccluded and whole in the crop.
fn usable_positive(truth: &GroundTruth) -> Option<PixelRect> {
    let bbox = truth.bbox?;
    let whole = truth.full_bbox == Some(bbox);
    (whole && truth.visible_fraction >= MIN_POSITIVE_VISIBLE_FRACTION).then_some(bbox)
}

/// One negative: an object-free render, whole or a crop at least 1.5 windows in each direction.
fn negative(config: &SceneConfig, plan: &SamplePlan, whole: bool, seed: u64) -> RgbImage {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let scene_seed = rng.r#gen::<u64>();
    let eye = config.camera_eye;
    let target = config.camera_target;
    let back = (eye - target).xy().normalize() * HIDDEN_BEHIND_CAMERA_M;
    let hidden = GuitarPlacement {
        x: eye.x + back.x,
        y: eye.y + back.y,
        yaw_rad: 0.0,
    };
    let full = Scene::with_guitar(config, hidden, scene_seed);
    let (frame_w, frame_h) = (config.width as i32, config.height as i32);
    let region = if whole {
        PixelRect::new(0, 0, frame_w, frame_h)
    } else {
        let min_h = (plan.window.1 as f64 * MIN_NEGATIVE_WINDOWS) as i32;
        let min_w = (plan.window.0 as f64 * MIN_NEGATIVE_WINDOWS) as i32;
        let h = rng.gen_range(min_h.min(frame_h)..=frame_h);
        let w =
            ((f64::from(h) * rng.gen_range(0.4..1.5)) as i32).clamp(min_w.min(frame_w), frame_w);
        // Half of the crops look at a distractor, the others anywhere.
        let centre = if rng.gen_bool(0.5) && !full.distractors.is_empty() {
            let pick = &full.distractors[rng.gen_range(0..full.distractors.len())];
            distractor_centre(config, pick)
        } else {
            None
        };
        let (cx, cy) = centre.unwrap_or_else(|| {
            (
                rng.gen_range(0..frame_w) as f64,
                rng.gen_range(0..frame_h) as f64,
            )
        });
        let x = (cx as i32 - w / 2).clamp(0, frame_w - w);
        let y = (cy as i32 - h / 2).clamp(0, frame_h - h);
        PixelRect::new(x, y, w, h)
    };
    let scene = Scene::with_guitar(&crop_config(config, &region), hidden, scene_seed);
    let frame = scene.render();
    debug_assert_eq!(
        frame.truth.visible_pixels, 0,
        "the guitar is behind the camera"
    );
    frame.rgb
}

/// Pixel of the middle of a distractor's height above its floor position.
fn distractor_centre(config: &SceneConfig, distractor: &Distractor) -> Option<(f64, f64)> {
    use super::raycast::GUITAR_HEIGHT_M;
    let (x, y, mid_m) = match *distractor {
        Distractor::Box { x, y, size, .. } => (x, y, size[2] / 2.0),
        Distractor::Chair { x, y, .. } => (x, y, 0.45),
        Distractor::Speaker { x, y, height_m, .. } => (x, y, height_m / 2.0),
        Distractor::Lamp { x, y } => (x, y, 0.8),
        Distractor::Cabinet { x, y, size, .. } => (x, y, size[2] / 2.0),
        Distractor::StandingLamp { x, y, height_m, .. } => (x, y, height_m / 2.0),
        Distractor::Case { x, y, .. } => (x, y, GUITAR_HEIGHT_M / 2.0),
    };
    let pixel = config
        .camera()
        .project_world(&nalgebra::Point3::new(x, y, mid_m))?;
    Some((pixel.x, pixel.y))
}

/// The image box of the guitar's bounding volume at `placement`; `None` when part of it is
/// behind the camera.
fn guitar_screen_bounds(config: &SceneConfig, placement: &GuitarPlacement) -> Option<PixelRect> {
    use super::raycast::{GUITAR_HEIGHT_M, GUITAR_THICKNESS_M, GUITAR_WIDTH_M};
    let camera = config.camera();
    let r = (GUITAR_WIDTH_M / 2.0).hypot(GUITAR_THICKNESS_M / 2.0);
    let (mut u0, mut v0, mut u1, mut v1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for k in 0..8 {
        let corner = nalgebra::Point3::new(
            placement.x + if k & 1 == 0 { -r } else { r },
            placement.y + if k & 2 == 0 { -r } else { r },
            if k & 4 == 0 { 0.0 } else { GUITAR_HEIGHT_M },
        );
        let p = camera.project_world(&corner)?;
        u0 = u0.min(p.x);
        v0 = v0.min(p.y);
        u1 = u1.max(p.x);
        v1 = v1.max(p.y);
    }
    let (x0, y0) = (u0.floor() as i32, v0.floor() as i32);
    Some(PixelRect::new(
        x0,
        y0,
        u1.ceil() as i32 - x0 + 1,
        v1.ceil() as i32 - y0 + 1,
    ))
}

/// The scene config whose frames are `region` of `config`'s frames.
fn crop_config(config: &SceneConfig, region: &PixelRect) -> SceneConfig {
    let mut cropped = config.clone();
    cropped.width = region.w as u32;
    cropped.height = region.h as u32;
    cropped.intrinsics.cx -= f64::from(region.x);
    cropped.intrinsics.cy -= f64::from(region.y);
    cropped
}

fn union(a: &PixelRect, b: &PixelRect) -> PixelRect {
    let (x, y) = (a.x.min(b.x), a.y.min(b.y));
    PixelRect::new(
        x,
        y,
        a.right().max(b.right()) - x,
        a.bottom().max(b.bottom()) - y,
    )
}

/// `rect` of `image`, at full resolution: the recipe resizes it to the window.
fn crop_of(image: &RgbImage, rect: PixelRect) -> RgbImage {
    let mut crop = ImageBuf::default();
    crop.copy_from(ImageRef::from(image), rect);
    RgbImage::from_raw(rect.w as u32, rect.h as u32, crop.view().data().to_vec())
        .expect("crop-sized RGB buffer")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_shaped_keeps_the_centre_and_height() {
        // Side view 25 x 185 at (355, 119), 6% above and below: height 185 * 1.12 = 207.2 ->
        // 207, width 207.2 * 0.4 = 82.9 -> 83; centre x 367.5 -> x = 367.5 - 41.5 = 326; top
        // 119 - 11.1 = 107.9 -> 108 (hand computation).
        let side = PixelRect::new(355, 119, 25, 185);
        assert_eq!(
            window_shaped(&side, 0.4, 0.06, 0.06),
            PixelRect::new(326, 108, 83, 207)
        );
        // 12% above only: top 119 - 22.2 = 96.8 -> 97, bottom 97 + 207 = 304 = the object's.
        let above = window_shaped(&side, 0.4, 0.12, 0.0);
        assert_eq!(above, PixelRect::new(326, 97, 83, 207));
        assert_eq!(above.bottom(), side.bottom());
        // A box already of the window's shape, no margin: unchanged.
        let front = PixelRect::new(10, 20, 40, 100);
        assert_eq!(window_shaped(&front, 0.4, 0.0, 0.0), front);
    }

    #[test]
    fn a_crop_config_renders_the_same_pixels_as_the_frame() {
        // Same scene, same camera pose: the crop's pixel (u, v) is the frame's (x + u, y + v),
        // up to the per-row sensor noise (2 levels triangular, so within a few levels) and the
        // depth noise.
        let config = SceneConfig {
            rgb_noise_levels: 0.0,
            ..SceneConfig::default()
        };
        let placement = GuitarPlacement {
            x: 2.0,
            y: 1.0,
            yaw_rad: PI,
        };
        let full = Scene::with_guitar(&config, placement, 5).render();
        let region = PixelRect::new(300, 100, 120, 220);
        let crop = Scene::with_guitar(&crop_config(&config, &region), placement, 5).render();
        let mut worst = 0;
        for v in 0..region.h as u32 {
            for u in 0..region.w as u32 {
                let a = crop.rgb.get_pixel(u, v).0;
                let b = full
                    .rgb
                    .get_pixel(u + region.x as u32, v + region.y as u32)
                    .0;
                for c in 0..3 {
                    worst = worst.max((i32::from(a[c]) - i32::from(b[c])).abs());
                }
            }
        }
        assert!(worst <= 1, "largest difference {worst} levels");
        let (crop_box, full_box) = (crop.truth.bbox.unwrap(), full.truth.bbox.unwrap());
        assert_eq!(crop_box.x + region.x, full_box.x);
        assert_eq!(crop_box.y + region.y, full_box.y);
    }

    #[test]
    fn samples_have_the_window_aspect_are_deterministic_and_object_free_where_asked() {
        let config = SceneConfig::default();
        let plan = SamplePlan {
            frontal: 3,
            side: 2,
            negatives: 3,
            whole_frame_share: 0.34,
            ..SamplePlan::default()
        };
        let a = generate(&config, &plan, 9).unwrap();
        assert_eq!(
            (a.frontal.len(), a.side.len(), a.negatives.len()),
            (3, 2, 3)
        );
        // At the window's aspect (0.4), within the rounding of the width.
        for image in a.frontal.iter().chain(&a.side) {
            let (w, h) = image.dimensions();
            assert!((f64::from(w) - 0.4 * f64::from(h)).abs() <= 1.0, "{w}x{h}");
        }
        // One whole frame (round(3 * 0.34) = 1), then crops at least 1.5 windows.
        assert_eq!(a.negatives[0].dimensions(), (640, 480));
        for image in &a.negatives[1..] {
            assert!(
                image.width() >= 48 && image.height() >= 120,
                "{:?}",
                image.dimensions()
            );
        }
        assert_eq!(a, generate(&config, &plan, 9).unwrap());
        assert_ne!(a.frontal, generate(&config, &plan, 10).unwrap().frontal);
    }

    #[test]
    fn bad_plans_are_refused() {
        let config = SceneConfig::default();
        for plan in [
            SamplePlan {
                back_share: 1.5,
                ..SamplePlan::default()
            },
            SamplePlan {
                margin_above: 0.7,
                ..SamplePlan::default()
            },
            SamplePlan {
                window: (0, 80),
                ..SamplePlan::default()
            },
        ] {
            assert!(matches!(
                generate(&config, &plan, 1),
                Err(SampleError::BadPlan(_))
            ));
        }
    }
}
