//! Simulated RGB-D frames of the paper's site: a Kinect v1 at 1.5 m looking over a
//! 4.8 m x 2.4 m floor, a guitar-like target and distractors, rendered by ray casting with
//! Kinect-like depth (noise, range limits, no return from dark surfaces), with ground truth.
//!
//! Deterministic: a scene is a pure function of its config and seed, and a frame of its
//! scene (per-row noise generators seeded from the scene seed, independent of threads).

mod config;
mod distractor;
mod lighting;
mod style;

use image::{ImageBuffer, Luma, RgbImage};
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

pub use config::{PAPER_CAMERA_HEIGHT_M, PAPER_SEED, PAPER_SITE_M, SceneConfig};
pub use distractor::Distractor;
pub use lighting::Lighting;
use style::FURNITURE_GUITAR_CLEARANCE_M;
pub use style::{LightStyle, RoomStyle};

use super::raycast::{GUITAR_HEIGHT_M, GUITAR_WIDTH_M, Hit, Room, Solid};
use super::texture::{GuitarFinish, Material};
use crate::geometry::{Camera, NEAR_PLANE_M, PixelRect};

/// 16-bit depth image as decoded from a PNG.
pub type DepthImage = ImageBuffer<Luma<u16>, Vec<u16>>;

/// Where the guitar stands: base centre on the floor, front facing `(cos yaw, sin yaw, 0)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuitarPlacement {
    pub x: f64,
    pub y: f64,
    pub yaw_rad: f64,
}

/// Which side of the guitar the camera sees (within 45 degrees of the front or back normal).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    Front,
    Side,
    Back,
}

impl View {
    /// The view of a guitar whose front is `off_angle_rad` (0 to pi) from the direction to the
    /// camera.
    pub fn of_off_angle(off_angle_rad: f64) -> Self {
        if off_angle_rad < std::f64::consts::FRAC_PI_4 {
            View::Front
        } else if off_angle_rad > 3.0 * std::f64::consts::FRAC_PI_4 {
            View::Back
        } else {
            View::Side
        }
    }
}

/// Everything about the target in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruth {
    /// Base centre of the guitar on the floor (z = 0), world metres.
    pub position: Point3<f64>,
    pub yaw_rad: f64,
    pub view: View,
    /// Angle between the guitar's front and the direction to the camera, 0 to pi radians.
    pub off_angle_rad: f64,
    /// Box of the guitar's visible pixels; `None` when none is visible.
    pub bbox: Option<PixelRect>,
    /// Box of its silhouette ignoring occluders, within the image.
    pub full_bbox: Option<PixelRect>,
    pub visible_pixels: usize,
    /// Visible guitar pixels that carry a depth measurement.
    pub depth_pixels: usize,
    /// Visible pixels over the silhouette's pixels (1 = unoccluded, 0 = out of view).
    pub visible_fraction: f64,
}

/// A rendered RGB-D frame: depth registered to the RGB pixel grid.
#[derive(Debug, Clone)]
pub struct Frame {
    pub rgb: RgbImage,
    pub depth: DepthImage,
    pub depth_scale_m: f64,
    pub camera: Camera,
    pub truth: GroundTruth,
}

/// Depth unit of the rendered frames: millimetres, as the Kinect SDK.
pub const SIM_DEPTH_SCALE_M: f64 = 0.001;

/// Object ids in the per-pixel id buffer.
const ID_NONE: u8 = 0;
const ID_GUITAR: u8 = 1;
const ID_OTHER: u8 = 2;

/// A simulated scene: fixed geometry and lighting, rendered by [`Scene::render`].
#[derive(Debug, Clone)]
pub struct Scene {
    pub config: SceneConfig,
    pub camera: Camera,
    pub room: Room,
    pub guitar: GuitarPlacement,
    pub distractors: Vec<Distractor>,
    pub lighting: Lighting,
    pub seed: u64,
    solids: Vec<Solid>,
}

impl Scene {
    /// A random scene: guitar anywhere on the site, any orientation.
    pub fn random(config: &SceneConfig, seed: u64) -> Self {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let guitar = GuitarPlacement {
            x: rng.gen_range(0.2..config.site_width_m - 0.2),
            y: rng.gen_range(0.2..config.site_length_m - 0.2),
            yaw_rad: rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI),
        };
        Self::with_guitar(config, guitar, seed)
    }

    /// A scene with the guitar where given; distractors and lighting drawn from `seed`.
    pub fn with_guitar(config: &SceneConfig, guitar: GuitarPlacement, seed: u64) -> Self {
        let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0x5eed_d157_0000_0001);
        let camera = config.camera();
        let eye = config.camera_eye;
        let count = rng.gen_range(config.distractors.0..=config.distractors.1);
        let style = config.style.as_ref();
        // The room's furniture first, so the clutter keeps clear of it.
        let mut distractors: Vec<Distractor> = style
            .map(|s| {
                s.furniture
                    .iter()
                    .filter(|d| {
                        let (x, y) = d.position();
                        (x - guitar.x).hypot(y - guitar.y)
                            > d.radius() + GUITAR_WIDTH_M / 2.0 + FURNITURE_GUITAR_CLEARANCE_M
                    })
                    .copied()
                    .collect()
            })
            .unwrap_or_default();
        let count = count + distractors.len();
        let mut attempts = 0;
        while distractors.len() < count && attempts < 200 {
            attempts += 1;
            let x = rng.gen_range(-0.3..config.site_width_m + 0.3);
            let y = rng.gen_range(-0.3..config.site_length_m + 0.3);
            let yaw_rad = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
            let candidate = match rng.gen_range(0..4) {
                0 => Distractor::Box {
                    x,
                    y,
                    yaw_rad,
                    size: [
                        rng.gen_range(0.25..0.6),
                        rng.gen_range(0.25..0.6),
                        rng.gen_range(0.2..0.6),
                    ],
                },
                1 => Distractor::Chair {
                    x,
                    y,
                    yaw_rad,
                    black: rng.gen_bool(0.4),
                },
                2 => Distractor::Speaker {
                    x,
                    y,
                    yaw_rad,
                    height_m: rng.gen_range(0.9..1.2),
                },
                _ => Distractor::Lamp { x, y },
            };
            let r = candidate.radius();
            let clear_of_guitar =
                (x - guitar.x).hypot(y - guitar.y) > r + GUITAR_WIDTH_M / 2.0 + 0.3;
            let clear_of_others = distractors.iter().all(|d| {
                let (dx, dy) = d.position();
                (x - dx).hypot(y - dy) > r + d.radius() + 0.1
            });
            let clear_of_camera = (x - eye.x).hypot(y - eye.y) > r + 0.8;
            if clear_of_guitar && clear_of_others && clear_of_camera {
                distractors.push(candidate);
            }
        }
        let mut lighting = Lighting::random(&mut rng);
        let tile_tone = rng.gen_range(0.35..0.65);
        let wall_tone = rng.gen_range(0.6..0.85);
        if let Some(style) = style {
            lighting = lighting.styled(&style.light, &mut rng);
        }
        let paper_floor = Material::FloorTiles {
            base: [tile_tone, tile_tone * 0.95, tile_tone * 0.88],
            tile_m: 0.4,
        };
        let paper_walls = Material::Plaster {
            base: [wall_tone, wall_tone * 0.97, wall_tone * 0.9],
            skirting_m: 0.1,
        };
        let room = Room {
            x0: eye.x.min(0.0) - 1.0,
            x1: config.site_width_m + 1.2,
            y0: -1.0,
            y1: config.site_length_m + 1.0,
            height_m: 2.8,
            floor: style.map_or(paper_floor, |s| s.floor),
            walls: style.map_or(paper_walls, |s| s.walls),
            ceiling: Material::Plain {
                base: [0.9, 0.9, 0.88],
            },
        };
        let mut solids = vec![Solid::Guitar {
            x: guitar.x,
            y: guitar.y,
            yaw_rad: guitar.yaw_rad,
            finish: style.map_or(GuitarFinish::PAPER, |s| s.finish),
        }];
        for d in &distractors {
            d.solids(&mut solids);
        }
        Self {
            config: config.clone(),
            camera,
            room,
            guitar,
            distractors,
            lighting,
            seed,
            solids,
        }
    }

    /// Angle between the guitar's front and the direction to the camera, 0 (face on) to pi
    /// (its back to the camera).
    pub fn off_angle_rad(&self) -> f64 {
        let eye = self.camera.pose.camera_centre_world();
        let to_camera = (eye.y - self.guitar.y).atan2(eye.x - self.guitar.x);
        let angle = (to_camera - self.guitar.yaw_rad).rem_euclid(std::f64::consts::TAU);
        if angle > std::f64::consts::PI {
            std::f64::consts::TAU - angle
        } else {
            angle
        }
    }

    /// Which side of the guitar faces the camera.
    pub fn view(&self) -> View {
        View::of_off_angle(self.off_angle_rad())
    }

    /// Renders the frame: RGB, registered depth (mm) and ground truth.
    pub fn render(&self) -> Frame {
        let (w, h) = (self.config.width as usize, self.config.height as usize);
        let screen_rects: Vec<PixelRect> =
            self.solids.iter().map(|s| self.screen_rect(s)).collect();
        let mut rgb = vec![0u8; w * h * 3];
        let mut depth = vec![0u16; w * h];
        let mut ids = vec![ID_NONE; w * h];
        let mut silhouette = vec![0u8; w * h];
        rgb.par_chunks_mut(w * 3)
            .zip(depth.par_chunks_mut(w))
            .zip(ids.par_chunks_mut(w))
            .zip(silhouette.par_chunks_mut(w))
            .enumerate()
            .for_each(|(v, (((rgb_row, depth_row), id_row), silhouette_row))| {
                self.render_row(v, &screen_rects, rgb_row, depth_row, id_row, silhouette_row);
            });
        let truth = self.ground_truth(&ids, &silhouette, &depth);
        Frame {
            rgb: RgbImage::from_raw(self.config.width, self.config.height, rgb)
                .expect("sized buffer"),
            depth: DepthImage::from_raw(self.config.width, self.config.height, depth)
                .expect("sized buffer"),
            depth_scale_m: SIM_DEPTH_SCALE_M,
            camera: self.camera,
            truth,
        }
    }

    /// The pixels a solid may cover (its bounds projected, 2 px margin); the whole image when a
    /// bound corner is behind the camera.
    fn screen_rect(&self, solid: &Solid) -> PixelRect {
        let (lo, hi) = solid.bounds();
        let full = PixelRect::new(0, 0, self.config.width as i32, self.config.height as i32);
        let (mut u0, mut v0, mut u1, mut v1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for k in 0..8 {
            let corner = Point3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            let camera_point = self.camera.pose.world_to_camera(&corner);
            if camera_point.z < NEAR_PLANE_M {
                return full;
            }
            let Some(p) = self.camera.project_camera(&camera_point) else {
                return full;
            };
            u0 = u0.min(p.x);
            v0 = v0.min(p.y);
            u1 = u1.max(p.x);
            v1 = v1.max(p.y);
        }
        let (x0, y0) = ((u0 - 2.0).floor() as i32, (v0 - 2.0).floor() as i32);
        let (x1, y1) = ((u1 + 3.0).ceil() as i32, (v1 + 3.0).ceil() as i32);
        PixelRect::new(x0, y0, x1 - x0, y1 - y0).intersect(&full)
    }

    fn render_row(
        &self,
        v: usize,
        screen_rects: &[PixelRect],
        rgb_row: &mut [u8],
        depth_row: &mut [u16],
        id_row: &mut [u8],
        silhouette_row: &mut [u8],
    ) {
        let config = &self.config;
        let mut rng = Pcg64Mcg::seed_from_u64(
            self.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                ^ (v as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03),
        );
        let eye = self.camera.pose.camera_centre_world();
        let rotation_t = self.camera.pose.rotation.transpose();
        let vi = v as i32;
        let row_solids: Vec<usize> = (0..self.solids.len())
            .filter(|&k| vi >= screen_rects[k].y && vi < screen_rects[k].bottom())
            .collect();
        let texture_seed = self.seed as u32;
        for u in 0..config.width as usize {
            let n = config
                .intrinsics
                .pixel_to_normalized(nalgebra::Point2::new(u as f64, v as f64));
            let dir_camera = Vector3::new(n.x, n.y, 1.0).normalize();
            let dir = rotation_t * dir_camera;
            let ui = u as i32;
            let mut best: Option<(Hit, u8)> = None;
            for &k in &row_solids {
                let rect = &screen_rects[k];
                if ui < rect.x || ui >= rect.right() {
                    continue;
                }
                if let Some(hit) = self.solids[k].intersect(&eye, &dir) {
                    let id = if k == 0 { ID_GUITAR } else { ID_OTHER };
                    if id == ID_GUITAR {
                        silhouette_row[u] = 1;
                    }
                    if best.is_none_or(|(b, _)| hit.t < b.t) {
                        best = Some((hit, id));
                    }
                }
            }
            let room_hit = self.room.exit(&eye, &dir);
            let (hit, id) = match (best, room_hit) {
                (Some((hit, id)), Some(room)) if hit.t < room.t => (hit, id),
                (Some((hit, id)), None) => (hit, id),
                (_, Some(room)) => (room, ID_NONE),
                (None, None) => {
                    rgb_row[u * 3..u * 3 + 3].copy_from_slice(&[0, 0, 0]);
                    continue;
                }
            };
            id_row[u] = id;
            let point = eye + dir * hit.t;
            let mut normal = hit.normal;
            if normal.dot(&dir) > 0.0 {
                normal = -normal;
            }
            let albedo = hit
                .material
                .albedo(hit.surface.0, hit.surface.1, texture_seed);
            let radiance = self.lighting.radiance(&albedo, &point, &normal);
            for c in 0..3 {
                let noise = triangular(&mut rng) * config.rgb_noise_levels;
                let encoded = encode_srgb(radiance[c]) + noise;
                rgb_row[u * 3 + c] = (encoded.clamp(0.0, 255.0) + 0.5) as u8;
            }
            let z = hit.t * dir_camera.z;
            let cos = normal.dot(&dir).abs();
            let dropout = rng.gen_bool(config.depth_dropout);
            let in_range = z >= config.depth_range_m.0 && z <= config.depth_range_m.1;
            if in_range
                && hit.material.returns_depth(&albedo)
                && cos >= config.grazing_cos_min
                && !dropout
            {
                let sigma = config.depth_noise_per_m * z * z;
                let measured = z + sigma * gaussian(&mut rng);
                depth_row[u] = ((measured / SIM_DEPTH_SCALE_M).clamp(1.0, 65535.0) + 0.5) as u16;
            }
        }
    }

    fn ground_truth(&self, ids: &[u8], silhouette: &[u8], depth: &[u16]) -> GroundTruth {
        let w = self.config.width as usize;
        let mut visible = BoxAccumulator::default();
        let mut full = BoxAccumulator::default();
        let mut depth_pixels = 0;
        for (v, ((id_row, silhouette_row), depth_row)) in ids
            .chunks_exact(w)
            .zip(silhouette.chunks_exact(w))
            .zip(depth.chunks_exact(w))
            .enumerate()
        {
            for u in 0..w {
                if silhouette_row[u] != 0 {
                    full.add(u as i32, v as i32);
                }
                if id_row[u] == ID_GUITAR {
                    visible.add(u as i32, v as i32);
                    if depth_row[u] != 0 {
                        depth_pixels += 1;
                    }
                }
            }
        }
        let off_angle_rad = self.off_angle_rad();
        GroundTruth {
            position: Point3::new(self.guitar.x, self.guitar.y, 0.0),
            yaw_rad: self.guitar.yaw_rad,
            view: View::of_off_angle(off_angle_rad),
            off_angle_rad,
            bbox: visible.rect(),
            full_bbox: full.rect(),
            visible_pixels: visible.count,
            depth_pixels,
            visible_fraction: if full.count == 0 {
                0.0
            } else {
                visible.count as f64 / full.count as f64
            },
        }
    }
}

#[derive(Default)]
struct BoxAccumulator {
    count: usize,
    min_u: i32,
    min_v: i32,
    max_u: i32,
    max_v: i32,
}

impl BoxAccumulator {
    fn add(&mut self, u: i32, v: i32) {
        if self.count == 0 {
            (self.min_u, self.min_v, self.max_u, self.max_v) = (u, v, u, v);
        } else {
            self.min_u = self.min_u.min(u);
            self.min_v = self.min_v.min(v);
            self.max_u = self.max_u.max(u);
            self.max_v = self.max_v.max(v);
        }
        self.count += 1;
    }

    fn rect(&self) -> Option<PixelRect> {
        (self.count > 0).then(|| {
            PixelRect::new(
                self.min_u,
                self.min_v,
                self.max_u - self.min_u + 1,
                self.max_v - self.min_v + 1,
            )
        })
    }
}

/// Levels of the gamma lookup table over linear [0, 1].
const GAMMA_LEVELS: usize = 4096;

/// 8-bit display value (gamma 2.2) of a linear intensity, by table: `powf` per channel
/// would dominate the frame time.
fn encode_srgb(linear: f64) -> f64 {
    static TABLE: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        (0..=GAMMA_LEVELS)
            .map(|i| (255.0 * (i as f64 / GAMMA_LEVELS as f64).powf(1.0 / 2.2)) as f32)
            .collect()
    });
    let index = (linear.clamp(0.0, 1.0) * GAMMA_LEVELS as f64 + 0.5) as usize;
    f64::from(table[index])
}

/// Zero-mean, unit-variance triangular noise (sum of two uniforms): cheap sensor noise.
fn triangular(rng: &mut Pcg64Mcg) -> f64 {
    let (a, b): (f64, f64) = (rng.r#gen(), rng.r#gen());
    (a + b - 1.0) * 6f64.sqrt()
}

/// Standard normal sample (Box–Muller).
fn gaussian(rng: &mut Pcg64Mcg) -> f64 {
    let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
    let u2: f64 = rng.r#gen();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The guitar's (width, height) in metres, for callers that size the object (`ObjectSize`).
pub const GUITAR_SIZE_M: (f64, f64) = (GUITAR_WIDTH_M, GUITAR_HEIGHT_M);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_from_the_guitar_yaw() {
        // The default camera is at (-0.6, 1.2): from a guitar at (2, 1.2) it lies along -x.
        let config = SceneConfig {
            distractors: (0, 0),
            ..SceneConfig::default()
        };
        let cases = [
            (std::f64::consts::PI, View::Front),
            (std::f64::consts::PI - 0.6, View::Front),
            (std::f64::consts::FRAC_PI_2, View::Side),
            (-std::f64::consts::FRAC_PI_2, View::Side),
            (0.0, View::Back),
            (0.5, View::Back),
        ];
        for (yaw_rad, expected) in cases {
            let scene = Scene::with_guitar(
                &config,
                GuitarPlacement {
                    x: 2.0,
                    y: 1.2,
                    yaw_rad,
                },
                0,
            );
            assert_eq!(scene.view(), expected, "yaw {yaw_rad}");
        }
    }

    #[test]
    fn random_scenes_keep_distractors_clear_of_the_guitar() {
        let config = SceneConfig::default();
        for seed in 0..50 {
            let scene = Scene::random(&config, seed);
            let g = scene.guitar;
            assert!((0.0..=config.site_width_m).contains(&g.x));
            assert!((0.0..=config.site_length_m).contains(&g.y));
            let n = scene.distractors.len();
            assert!(n <= config.distractors.1, "seed {seed}: {n}");
            for d in &scene.distractors {
                let (x, y) = d.position();
                assert!(
                    (x - g.x).hypot(y - g.y) > d.radius() + GUITAR_WIDTH_M / 2.0,
                    "seed {seed}"
                );
            }
        }
    }

    /// FNV-1a over a frame's RGB and depth bytes.
    fn frame_hash(frame: &Frame) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let depth_bytes = frame.depth.as_raw().iter().flat_map(|d| d.to_le_bytes());
        for b in frame.rgb.as_raw().iter().copied().chain(depth_bytes) {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
        h
    }

    #[test]
    fn the_paper_scene_is_pinned() {
        // Seed 1's scene (the paper's) must not change: these hashes were taken before the
        // per-seed variations were added.
        let config = SceneConfig::default();
        let placed = Scene::with_guitar(
            &config,
            GuitarPlacement {
                x: 2.5,
                y: 1.2,
                yaw_rad: std::f64::consts::PI,
            },
            11,
        )
        .render();
        let random = Scene::random(&config, 3).render();
        let hashes = (frame_hash(&placed), frame_hash(&random));
        assert_eq!(hashes, (0x3f99_b4db_b577_ff53, 0xe4d5_1142_9f57_eb1a));
    }

    #[test]
    fn furniture_in_the_guitars_way_is_left_out_of_that_frame() {
        for seed in 2..12 {
            let config = SceneConfig::for_seed(seed);
            let furniture = &config.style.as_ref().unwrap().furniture;
            for (k, piece) in furniture.iter().enumerate() {
                let (x, y) = piece.position();
                let on_it = GuitarPlacement { x, y, yaw_rad: 0.0 };
                let scene = Scene::with_guitar(&config, on_it, seed * 100 + k as u64);
                assert!(!scene.distractors.contains(piece), "seed {seed}");
                for d in &scene.distractors {
                    let (dx, dy) = d.position();
                    assert!((dx - x).hypot(dy - y) > d.radius() + GUITAR_WIDTH_M / 2.0);
                }
                // Elsewhere the piece stands.
                let away = GuitarPlacement {
                    x: x + 2.0 * (piece.radius() + GUITAR_WIDTH_M + 0.5),
                    y,
                    yaw_rad: 0.0,
                };
                let scene = Scene::with_guitar(&config, away, seed);
                assert!(scene.distractors.contains(piece), "seed {seed}");
            }
        }
    }

    #[test]
    fn a_varied_room_renders_its_own_guitar_and_surfaces() {
        let placement = GuitarPlacement {
            x: 2.5,
            y: 1.2,
            yaw_rad: std::f64::consts::PI,
        };
        let paper = Scene::with_guitar(&SceneConfig::default(), placement, 11).render();
        let config = SceneConfig::for_seed(5);
        let varied = Scene::with_guitar(&config, placement, 11).render();
        assert!(varied.truth.visible_pixels > 1000);
        assert_ne!(paper.rgb, varied.rgb);
        assert_ne!(paper.camera, varied.camera);
        // The case is drawn with the guitar's outline and its own colour.
        let case = config
            .style
            .as_ref()
            .unwrap()
            .furniture
            .iter()
            .find_map(|d| match *d {
                Distractor::Case { colour, .. } => Some(colour),
                _ => None,
            })
            .unwrap();
        let mut solids = Vec::new();
        Distractor::Case {
            x: 0.0,
            y: 0.0,
            yaw_rad: 0.0,
            colour: case,
        }
        .solids(&mut solids);
        let hit = solids[0]
            .intersect(&Point3::new(3.0, 0.0, 0.2), &-Vector3::x())
            .expect("the case's front");
        assert_eq!(hit.material, Material::Plain { base: case });
    }

    #[test]
    fn gamma_table_and_noise() {
        assert_eq!(encode_srgb(0.0), 0.0);
        assert_eq!(encode_srgb(1.0), 255.0);
        // Hand computation: 0.5^(1/2.2) = 0.7297 -> 186.
        assert!((encode_srgb(0.5) - 186.08).abs() < 0.2);
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let samples: Vec<f64> = (0..20_000).map(|_| triangular(&mut rng)).collect();
        let variance = samples.iter().map(|s| s * s).sum::<f64>() / samples.len() as f64;
        assert!((variance - 1.0).abs() < 0.05, "{variance}");
    }
}
