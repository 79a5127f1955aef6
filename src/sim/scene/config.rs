//! The simulated site's fixed properties: the paper's room, and each eval seed's own camera
//! pose and room style.

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::style::RoomStyle;
use crate::geometry::depth_view::{KINECT_V1_DEPTH_NOISE_PER_M, KINECT_V1_DEPTH_RANGE_M};
use crate::geometry::{Camera, Intrinsics, KINECT_V1_RGB, Pose};
use crate::seed::stream_seed;

/// The paper's site (section IV.A): 4.8 m x 2.4 m; world x along the 4.8 m side.
pub const PAPER_SITE_M: (f64, f64) = (4.8, 2.4);

/// The paper's Kinect height, metres.
pub const PAPER_CAMERA_HEIGHT_M: f64 = 1.5;

/// Fixed properties of the simulated site and sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneConfig {
    pub site_width_m: f64,
    pub site_length_m: f64,
    pub width: u32,
    pub height: u32,
    pub intrinsics: Intrinsics,
    /// The Kinect's optical centre and the world point it looks at.
    pub camera_eye: Point3<f64>,
    pub camera_target: Point3<f64>,
    pub depth_range_m: (f64, f64),
    /// sigma_z = this * Z^2 (metres).
    pub depth_noise_per_m: f64,
    /// Surfaces seen at a grazing angle (|cos| below this) return no depth.
    pub grazing_cos_min: f64,
    /// Share of other pixels that randomly lose depth (speckle).
    pub depth_dropout: f64,
    /// Sensor noise of the RGB image, in 8-bit levels.
    pub rgb_noise_levels: f64,
    /// How many distractors a random scene gets (inclusive range).
    pub distractors: (usize, usize),
    /// The room's own furniture, surfaces, light and object; `None` is the paper's room.
    pub style: Option<RoomStyle>,
}

impl Default for SceneConfig {
    fn default() -> Self {
        let (site_width_m, site_length_m) = PAPER_SITE_M;
        Self {
            site_width_m,
            site_length_m,
            width: 640,
            height: 480,
            intrinsics: KINECT_V1_RGB,
            // Behind the short edge, on the site's axis, tilted down about 27 degrees.
            camera_eye: Point3::new(-0.6, site_length_m / 2.0, PAPER_CAMERA_HEIGHT_M),
            camera_target: Point3::new(2.4, site_length_m / 2.0, 0.0),
            depth_range_m: KINECT_V1_DEPTH_RANGE_M,
            depth_noise_per_m: KINECT_V1_DEPTH_NOISE_PER_M,
            grazing_cos_min: 0.08,
            depth_dropout: 0.003,
            rgb_noise_levels: 2.0,
            distractors: (2, 5),
            style: None,
        }
    }
}

/// The seed whose room is the paper's: [`SceneConfig::for_seed`] leaves it as it is.
pub const PAPER_SEED: u64 = 1;

/// Random stream purpose of a seed's room (see [`stream_seed`]); the eval's purposes are small
/// integers, so this one cannot collide with them.
const STREAM_ROOM_STYLE: u64 = 0x0052_4f4f_4d53;

/// Realistic bounds of the Kinect's pose when a seed moves it: on a tripod or a shelf behind
/// the site's short edge, near its axis, aimed at the middle of the floor.
const CAMERA_HEIGHT_RANGE_M: (f64, f64) = (1.3, 1.8);
const CAMERA_BEHIND_EDGE_RANGE_M: (f64, f64) = (0.4, 0.8);
const CAMERA_OFF_AXIS_M: f64 = 0.45;
const CAMERA_AIM_X_RANGE_M: (f64, f64) = (2.0, 2.8);
const CAMERA_AIM_OFF_AXIS_M: f64 = 0.3;

impl SceneConfig {
    /// The room of an eval seed: the paper's for [`PAPER_SEED`]; for any other seed the camera's
    /// pose, the furniture, the surfaces, the light and the guitar's finish drawn from the seed.
    pub fn for_seed(seed: u64) -> Self {
        let paper = Self::default();
        if seed == PAPER_SEED {
            return paper;
        }
        let mut rng = Pcg64Mcg::seed_from_u64(stream_seed(seed, STREAM_ROOM_STYLE, 0));
        let (w, l) = (paper.site_width_m, paper.site_length_m);
        let camera_eye = Point3::new(
            -rng.gen_range(CAMERA_BEHIND_EDGE_RANGE_M.0..CAMERA_BEHIND_EDGE_RANGE_M.1),
            l / 2.0 + rng.gen_range(-CAMERA_OFF_AXIS_M..CAMERA_OFF_AXIS_M),
            rng.gen_range(CAMERA_HEIGHT_RANGE_M.0..CAMERA_HEIGHT_RANGE_M.1),
        );
        let camera_target = Point3::new(
            rng.gen_range(CAMERA_AIM_X_RANGE_M.0..CAMERA_AIM_X_RANGE_M.1),
            l / 2.0 + rng.gen_range(-CAMERA_AIM_OFF_AXIS_M..CAMERA_AIM_OFF_AXIS_M),
            0.0,
        );
        let low = rng.gen_range(0..=2);
        let distractors = (low, low + rng.gen_range(1..=3));
        let style = RoomStyle::draw(&mut rng, w, l, &camera_eye);
        Self {
            camera_eye,
            camera_target,
            distractors,
            style: Some(style),
            ..paper
        }
    }

    pub fn camera(&self) -> Camera {
        let pose = Pose::looking_at(self.camera_eye, self.camera_target, Vector3::z())
            .expect("the camera must not look straight up or down");
        Camera {
            width: self.width,
            height: self.height,
            intrinsics: self.intrinsics,
            pose,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::scene::Distractor;
    use crate::sim::texture::GuitarFinish;

    #[test]
    fn seed_1_keeps_the_paper_room_and_other_seeds_draw_their_own() {
        assert_eq!(SceneConfig::for_seed(PAPER_SEED), SceneConfig::default());
        let paper = SceneConfig::default();
        let mut eyes = Vec::new();
        for seed in 2..40 {
            let config = SceneConfig::for_seed(seed);
            assert_eq!(
                config,
                SceneConfig::for_seed(seed),
                "seed {seed}: deterministic"
            );
            let style = config.style.as_ref().expect("a varied room");
            let eye = config.camera_eye;
            assert!(
                (CAMERA_HEIGHT_RANGE_M.0..CAMERA_HEIGHT_RANGE_M.1).contains(&eye.z),
                "seed {seed}: height {}",
                eye.z
            );
            assert!(eye.x < 0.0 && (eye.y - paper.site_length_m / 2.0).abs() < 0.5);
            // The middle of the site stays in view.
            let centre = Point3::new(paper.site_width_m / 2.0, paper.site_length_m / 2.0, 0.0);
            let pixel = config.camera().project_world(&centre).expect("in front");
            assert!(pixel.x > 0.0 && pixel.x < 640.0 && pixel.y > 0.0 && pixel.y < 480.0);
            assert!(
                style
                    .furniture
                    .iter()
                    .any(|d| matches!(d, Distractor::Case { .. })),
                "seed {seed}: a second instrument case"
            );
            assert_ne!(style.finish, GuitarFinish::PAPER);
            eyes.push((eye.x, eye.y, eye.z));
        }
        eyes.sort_by(|a, b| a.partial_cmp(b).unwrap());
        eyes.dedup();
        assert_eq!(eyes.len(), 38, "every seed its own camera pose");
    }
}
