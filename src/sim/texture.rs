//! Procedural surface textures for the simulated scene: albedo as a function of surface
//! coordinates in metres, plus whether the surface returns Kinect depth (dark IR absorbers
//! such as the guitar's black back do not).

/// Linear RGB albedo in [0, 1].
pub type Albedo = [f64; 3];

/// Surfaces of the simulated site. Coordinates passed to [`Material::albedo`] are metres on
/// the surface: `(a, b)` along its two axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Material {
    /// Floor tiles of `tile_m` with grout lines; `base` is the mean tile colour.
    FloorTiles { base: Albedo, tile_m: f64 },
    /// Painted plaster with a dark skirting board below `skirting_m` (b = height).
    Plaster { base: Albedo, skirting_m: f64 },
    /// Cardboard with a tape stripe along b = 0.
    Cardboard { base: Albedo },
    /// Wood with grain along b.
    Wood { base: Albedo },
    /// A flat, slightly mottled colour (fabric, plastic, metal).
    Plain { base: Albedo },
    /// The guitar's front: spruce top with sound hole, rosette, bridge and strings.
    GuitarTop,
    /// The guitar's sides (narrow profile): dark wood with a light binding near the front.
    GuitarSide,
    /// Fretboard and headstock front.
    Fretboard,
    /// The guitar's back: black, returns no depth.
    GuitarBack,
    /// A varied guitar's front: [`Material::GuitarTop`]'s details over its own colour; wood grain
    /// shows through a clear finish and not through paint.
    FinishedTop { base: Albedo, grain: bool },
    /// A varied guitar's sides: its own colour, the binding near the front.
    FinishedSide { base: Albedo },
}

/// A guitar's colour and finish. [`GuitarFinish::PAPER`] is the paper's natural spruce guitar
/// with a black back; a case is one colour all over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuitarFinish {
    pub top: Albedo,
    pub side: Albedo,
    pub back: Albedo,
    /// Clear finish (grain visible) rather than paint.
    pub grain: bool,
    /// An instrument case of the guitar's outline: every face is `top`, no strings or hole.
    pub case: bool,
}

impl GuitarFinish {
    /// Natural top, dark sides, black back: the colours of [`Material::GuitarTop`] and friends.
    pub const PAPER: GuitarFinish = GuitarFinish {
        top: NATURAL_TOP,
        side: DARK_SIDE,
        back: BLACK_BACK,
        grain: true,
        case: false,
    };

    /// The material this finish gives to a guitar face drawn as `paper` on the paper's guitar.
    pub fn skin(&self, paper: Material) -> Material {
        if *self == GuitarFinish::PAPER {
            return paper;
        }
        if self.case {
            return Material::Plain { base: self.top };
        }
        match paper {
            Material::GuitarTop => Material::FinishedTop {
                base: self.top,
                grain: self.grain,
            },
            Material::GuitarSide => Material::FinishedSide { base: self.side },
            Material::GuitarBack => Material::Wood { base: self.back },
            other => other,
        }
    }
}

const NATURAL_TOP: Albedo = [0.86, 0.66, 0.36];
const DARK_SIDE: Albedo = [0.32, 0.16, 0.07];
const BLACK_BACK: Albedo = [0.025, 0.025, 0.03];

/// Albedo (mean of the channels) below which the Kinect's IR pattern is lost: no depth.
pub const DEPTH_ALBEDO_MIN: f64 = 0.06;

impl Material {
    /// Albedo at surface coordinates `(a, b)` metres; `seed` varies the noise between scenes.
    pub fn albedo(&self, a: f64, b: f64, seed: u32) -> Albedo {
        match *self {
            Material::FloorTiles { base, tile_m } => {
                let (ia, ib) = (floor_fast(a / tile_m), floor_fast(b / tile_m));
                let (fa, fb) = (a / tile_m - ia, b / tile_m - ib);
                let grout = 0.012 / tile_m;
                if fa < grout || fb < grout {
                    return scale(base, 0.55);
                }
                let tile_shade = 0.9 + 0.2 * hash2(ia as i64, ib as i64, seed);
                let speckle = 0.92 + 0.16 * fbm(a * 9.0, b * 9.0, seed ^ 0x51, 2);
                scale(base, tile_shade * speckle)
            }
            Material::Plaster { base, skirting_m } => {
                if b < skirting_m {
                    return [0.18, 0.15, 0.13];
                }
                let mottle = 0.9 + 0.2 * fbm(a * 2.0, b * 2.0, seed ^ 0x77, 3);
                scale(base, mottle)
            }
            Material::Cardboard { base } => {
                if b.abs() < 0.025 {
                    return [0.62, 0.55, 0.42];
                }
                let fibre = 0.9 + 0.2 * fbm(a * 30.0, b * 4.0, seed ^ 0x13, 2);
                scale(base, fibre)
            }
            Material::Wood { base } => scale(base, wood_grain(a, b, seed)),
            Material::Plain { base } => scale(base, 0.95 + 0.1 * fbm(a * 6.0, b * 6.0, seed, 2)),
            Material::GuitarTop => guitar_top(a, b, seed, NATURAL_TOP, true),
            Material::FinishedTop { base, grain } => guitar_top(a, b, seed, base, grain),
            Material::GuitarSide => guitar_side(a, b, seed, DARK_SIDE),
            Material::FinishedSide { base } => guitar_side(a, b, seed, base),
            Material::Fretboard => {
                // b: height; frets every ~3 cm, strings lighter.
                let fret = (b * 33.0).fract() < 0.08;
                if is_string(a) {
                    [0.75, 0.75, 0.72]
                } else if fret {
                    [0.6, 0.58, 0.5]
                } else {
                    [0.12, 0.07, 0.05]
                }
            }
            Material::GuitarBack => BLACK_BACK,
        }
    }

    /// Whether the surface reflects the Kinect's IR pattern (dark absorbers do not).
    pub fn returns_depth(&self, albedo: &Albedo) -> bool {
        !matches!(self, Material::GuitarBack) && luminance(albedo) >= DEPTH_ALBEDO_MIN
    }
}

/// The guitar's front in body coordinates: `a` across (0 on the axis), `b` height above the
/// floor. The sound hole, rosette and bridge positions match the body drawn by the scene.
fn guitar_top(a: f64, b: f64, seed: u32, base: Albedo, grain: bool) -> Albedo {
    let hole = a.hypot(b - GUITAR_SOUND_HOLE_Z_M);
    if hole < 0.045 {
        return [0.03, 0.02, 0.02];
    }
    if hole < 0.06 {
        return if hole < 0.05 {
            [0.1, 0.06, 0.03]
        } else {
            [0.75, 0.7, 0.55]
        };
    }
    if is_string(a) && b > 0.155 {
        return [0.8, 0.8, 0.78];
    }
    if a.abs() < 0.075 && (0.14..0.17).contains(&b) {
        return [0.15, 0.08, 0.04];
    }
    if !grain {
        return scale(base, PAINT_SHADE);
    }
    scale(base, 0.9 + 0.1 * wood_grain(a * 0.5, b, seed))
}

/// A painted top's shade: its mean under the clear finish's grain (0.9 + 0.1 x grain ~ 0.97).
const PAINT_SHADE: f64 = 0.97;

/// A guitar's side: `a` along the outline, `b` across the thickness (0 at the front face).
fn guitar_side(a: f64, b: f64, seed: u32, base: Albedo) -> Albedo {
    if b < 0.006 {
        [0.85, 0.8, 0.68]
    } else {
        scale(base, wood_grain(a * 3.0, b, seed))
    }
}

/// Height of the sound hole's centre on the guitar, metres.
pub const GUITAR_SOUND_HOLE_Z_M: f64 = 0.43;

/// Six strings 8 mm apart across the axis, each 3 mm wide.
fn is_string(a: f64) -> bool {
    let k = (a / 0.008 + 2.5).round();
    (0.0..=5.0).contains(&k) && (a - (k - 2.5) * 0.008).abs() < 0.0015
}

fn wood_grain(a: f64, b: f64, seed: u32) -> f64 {
    let warp = fbm(a * 3.0, b * 0.7, seed ^ 0x99, 3);
    let rings = ((a * 60.0 + warp * 6.0).sin() * 0.5 + 0.5).powf(3.0);
    0.85 + 0.2 * rings
}

pub fn luminance(c: &Albedo) -> f64 {
    (c[0] + c[1] + c[2]) / 3.0
}

fn scale(c: Albedo, k: f64) -> Albedo {
    [
        (c[0] * k).clamp(0.0, 1.0),
        (c[1] * k).clamp(0.0, 1.0),
        (c[2] * k).clamp(0.0, 1.0),
    ]
}

/// Deterministic hash of a lattice point to [0, 1).
pub fn hash2(i: i64, j: i64, seed: u32) -> f64 {
    let mut h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ u64::from(seed).wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 33;
    h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    h ^= h >> 33;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Smooth value noise in [0, 1).
fn value_noise(x: f64, y: f64, seed: u32) -> f64 {
    let (xi, yi) = (floor_fast(x), floor_fast(y));
    let (fx, fy) = (x - xi, y - yi);
    let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
    let (i, j) = (xi as i64, yi as i64);
    let top = lerp(hash2(i, j, seed), hash2(i + 1, j, seed), sx);
    let bottom = lerp(hash2(i, j + 1, seed), hash2(i + 1, j + 1, seed), sx);
    lerp(top, bottom, sy)
}

/// Fractal sum of value noise, normalised to [0, 1).
fn fbm(x: f64, y: f64, seed: u32, octaves: u32) -> f64 {
    let (mut sum, mut amplitude, mut total, mut frequency) = (0.0, 1.0, 0.0, 1.0);
    for octave in 0..octaves {
        sum += amplitude * value_noise(x * frequency, y * frequency, seed.wrapping_add(octave));
        total += amplitude;
        amplitude *= 0.5;
        frequency *= 2.0;
    }
    sum / total
}

/// `floor` without the libm call (x86-64 without SSE4.1 has no rounding instruction);
/// valid for |x| < 2^63.
#[inline]
fn floor_fast(x: f64) -> f64 {
    let truncated = x as i64 as f64;
    if truncated > x {
        truncated - 1.0
    } else {
        truncated
    }
}

fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_deterministic_and_bounded() {
        for k in 0..200 {
            let (x, y) = (f64::from(k) * 0.37, f64::from(k) * -0.91);
            let n = fbm(x, y, 3, 4);
            assert!((0.0..1.0).contains(&n));
            assert_eq!(n, fbm(x, y, 3, 4));
        }
        assert_ne!(hash2(1, 2, 3), hash2(1, 2, 4));
        for x in [-2.5, -2.0, -0.1, 0.0, 0.3, 7.0, 7.9] {
            assert_eq!(floor_fast(x), f64::floor(x), "{x}");
        }
    }

    #[test]
    fn finishes_skin_the_guitar_faces() {
        for face in [
            Material::GuitarTop,
            Material::GuitarSide,
            Material::GuitarBack,
            Material::Fretboard,
        ] {
            assert_eq!(GuitarFinish::PAPER.skin(face), face);
        }
        let red = GuitarFinish {
            top: [0.5, 0.1, 0.1],
            side: [0.5, 0.1, 0.1],
            back: [0.3, 0.16, 0.07],
            grain: false,
            case: false,
        };
        let top = red.skin(Material::GuitarTop);
        assert_eq!(
            top,
            Material::FinishedTop {
                base: red.top,
                grain: false
            }
        );
        // The sound hole stays; paint hides the grain.
        assert!(!top.returns_depth(&top.albedo(0.0, GUITAR_SOUND_HOLE_Z_M, 1)));
        assert_eq!(top.albedo(0.15, 0.25, 1), top.albedo(0.15, 0.3, 2));
        // A wooden back returns depth; the fretboard is the paper's.
        let back = red.skin(Material::GuitarBack);
        assert!(back.returns_depth(&back.albedo(0.0, 0.5, 1)));
        assert_eq!(red.skin(Material::Fretboard), Material::Fretboard);
        let case = GuitarFinish { case: true, ..red };
        assert_eq!(
            case.skin(Material::Fretboard),
            Material::Plain { base: red.top }
        );
    }

    #[test]
    fn guitar_back_and_sound_hole_return_no_depth() {
        let back = Material::GuitarBack;
        assert!(!back.returns_depth(&back.albedo(0.0, 0.5, 1)));
        let top = Material::GuitarTop;
        let hole = top.albedo(0.0, GUITAR_SOUND_HOLE_Z_M, 1);
        assert!(!top.returns_depth(&hole));
        let wood = top.albedo(0.15, 0.25, 1);
        assert!(top.returns_depth(&wood) && luminance(&wood) > 0.4);
    }
}
