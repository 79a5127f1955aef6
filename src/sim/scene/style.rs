//! One seed's room: its furniture, surfaces, light and the guitar's finish, drawn from the
//! seed's random stream.

use nalgebra::Point3;
use rand::Rng;
use rand_pcg::Pcg64Mcg;

use super::distractor::Distractor;
use crate::sim::texture::{Albedo, GuitarFinish, Material};

/// Furniture stands on or just beyond the site, at least this far from the camera.
const FURNITURE_OUTSIDE_SITE_M: f64 = 0.4;
const FURNITURE_CAMERA_CLEARANCE_M: f64 = 0.8;
/// Gap kept between the guitar and furniture; a piece in the guitar's way is left out of
/// that frame (someone moved it).
pub(super) const FURNITURE_GUITAR_CLEARANCE_M: f64 = 0.1;
const FURNITURE_DRAWS: usize = 200;

/// Jitter of a drawn colour, per channel, as a factor.
pub(super) const COLOUR_JITTER: f64 = 0.1;

/// Guitar tops: colour and whether the grain shows (clear finish) or not (paint).
const GUITAR_TOPS: [(Albedo, bool); 6] = [
    ([0.86, 0.66, 0.36], true), // natural spruce
    ([0.62, 0.36, 0.14], true), // amber
    ([0.5, 0.09, 0.07], false), // cherry red
    ([0.09, 0.09, 0.1], false), // black (just above the Kinect's IR floor)
    ([0.85, 0.84, 0.8], false), // white
    ([0.14, 0.24, 0.5], false), // blue
];
const WOOD_SIDE: Albedo = [0.32, 0.16, 0.07];
const BLACK_BACK: Albedo = [0.025, 0.025, 0.03];
/// Instrument cases: black tolex, brown leather, grey fabric.
const CASE_COLOURS: [Albedo; 3] = [[0.04, 0.04, 0.045], [0.3, 0.19, 0.11], [0.3, 0.3, 0.32]];

/// One seed's room: what differs from the paper's. Drawn by [`SceneConfig::for_seed`].
#[derive(Debug, Clone, PartialEq)]
pub struct RoomStyle {
    /// Pieces that stand in every frame (a cabinet, a standing lamp, a second instrument case),
    /// each left out of a frame where the guitar stands in its place.
    pub furniture: Vec<Distractor>,
    pub floor: Material,
    pub walls: Material,
    pub light: LightStyle,
    pub finish: GuitarFinish,
}

/// How a room's light differs from frame to frame's draw: gains on its terms, a colour cast
/// and the direction its window faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightStyle {
    pub ambient_gain: f64,
    pub sun_gain: f64,
    pub lamp_gain: f64,
    pub exposure_gain: f64,
    pub tint: [f64; 3],
    pub sun_azimuth_rad: f64,
}

impl RoomStyle {
    /// Draws a room on and around a `w` x `l` site, keeping clear of the camera at `eye`.
    pub(super) fn draw(rng: &mut Pcg64Mcg, w: f64, l: f64, eye: &Point3<f64>) -> Self {
        let furniture = draw_furniture(rng, w, l, eye);
        let floor = draw_floor(rng);
        let walls = Material::Plaster {
            base: jitter(rng, [0.78, 0.76, 0.7], 0.25),
            skirting_m: rng.gen_range(0.05..0.15),
        };
        let warmth = rng.gen_range(-1.0..1.0);
        let light = LightStyle {
            ambient_gain: rng.gen_range(0.6..1.4),
            sun_gain: rng.gen_range(0.2..1.5),
            lamp_gain: rng.gen_range(0.3..1.5),
            exposure_gain: rng.gen_range(0.8..1.2),
            tint: [1.0 + 0.1 * warmth, 1.0, 1.0 - 0.1 * warmth],
            sun_azimuth_rad: rng.gen_range(0.0..std::f64::consts::TAU),
        };
        let finish = draw_finish(rng);
        Self {
            furniture,
            floor,
            walls,
            light,
            finish,
        }
    }
}

/// Each channel of `base` scaled by its own factor within 1 +- `spread`.
fn jitter(rng: &mut Pcg64Mcg, base: Albedo, spread: f64) -> Albedo {
    base.map(|c| (c * rng.gen_range(1.0 - spread..1.0 + spread)).clamp(0.0, 1.0))
}

/// Tiles, parquet or carpet, in the room's own colours.
fn draw_floor(rng: &mut Pcg64Mcg) -> Material {
    match rng.gen_range(0..3) {
        0 => {
            let tone = rng.gen_range(0.3..0.75);
            Material::FloorTiles {
                base: jitter(rng, [tone, tone * 0.95, tone * 0.88], 0.15),
                tile_m: rng.gen_range(0.3..0.6),
            }
        }
        1 => Material::Wood {
            base: jitter(rng, [0.55, 0.38, 0.22], 0.3),
        },
        _ => Material::Plain {
            base: jitter(rng, [0.35, 0.33, 0.32], 0.5),
        },
    }
}

/// The guitar's colour and finish: one of [`GUITAR_TOPS`], its sides and back to match.
fn draw_finish(rng: &mut Pcg64Mcg) -> GuitarFinish {
    let (top, grain) = GUITAR_TOPS[rng.gen_range(0..GUITAR_TOPS.len())];
    let top = jitter(rng, top, COLOUR_JITTER);
    let side = if grain {
        jitter(rng, WOOD_SIDE, COLOUR_JITTER)
    } else {
        top
    };
    let back = if rng.gen_bool(0.5) { BLACK_BACK } else { side };
    GuitarFinish {
        top,
        side,
        back,
        grain,
        case: false,
    }
}

/// A cabinet, a standing lamp and an instrument case of the guitar's size, placed apart on or
/// beside the site and clear of the camera.
fn draw_furniture(rng: &mut Pcg64Mcg, w: f64, l: f64, eye: &Point3<f64>) -> Vec<Distractor> {
    let mut pieces: Vec<Distractor> = Vec::new();
    for kind in 0..3 {
        for _ in 0..FURNITURE_DRAWS {
            let x = rng.gen_range(0.0..w + FURNITURE_OUTSIDE_SITE_M);
            let y = rng.gen_range(-FURNITURE_OUTSIDE_SITE_M..l + FURNITURE_OUTSIDE_SITE_M);
            let yaw_rad = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
            let piece = match kind {
                0 => Distractor::Cabinet {
                    x,
                    y,
                    yaw_rad,
                    size: [
                        rng.gen_range(0.3..0.5),
                        rng.gen_range(0.35..0.6),
                        rng.gen_range(0.8..1.3),
                    ],
                    wood: jitter(rng, [0.5, 0.34, 0.2], 0.35),
                },
                1 => Distractor::StandingLamp {
                    x,
                    y,
                    height_m: rng.gen_range(1.2..1.8),
                    shade_radius_m: rng.gen_range(0.12..0.25),
                },
                _ => {
                    let colour = CASE_COLOURS[rng.gen_range(0..CASE_COLOURS.len())];
                    Distractor::Case {
                        x,
                        y,
                        yaw_rad,
                        colour: jitter(rng, colour, COLOUR_JITTER),
                    }
                }
            };
            let r = piece.radius();
            let clear_of_camera = (x - eye.x).hypot(y - eye.y) > r + FURNITURE_CAMERA_CLEARANCE_M;
            let clear_of_others = pieces.iter().all(|d| {
                let (dx, dy) = d.position();
                (x - dx).hypot(y - dy) > r + d.radius() + FURNITURE_GUITAR_CLEARANCE_M
            });
            if clear_of_camera && clear_of_others {
                pieces.push(piece);
                break;
            }
        }
    }
    pieces
}
