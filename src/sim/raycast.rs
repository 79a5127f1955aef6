//! Ray intersection with the simulated scene's solids: the room (floor, walls, ceiling seen
//! from inside), upright blocks, vertical cylinders and the guitar (extruded ellipses and
//! boxes). Everything stands upright, so each solid has a yaw about z only.

use nalgebra::{Point3, Vector3};

use super::texture::{GuitarFinish, Material};

/// Guitar dimensions, metres: the paper's object is about 0.4 m wide and 1 m tall.
pub const GUITAR_WIDTH_M: f64 = 0.4;
pub const GUITAR_HEIGHT_M: f64 = 1.0;
pub const GUITAR_THICKNESS_M: f64 = 0.1;

/// Rays closer than this to their origin do not hit (self-intersection guard).
const MIN_T: f64 = 1e-6;

/// What a ray hits first on one solid: distance, outward normal (world), material and
/// surface coordinates (metres) for the texture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f64,
    pub normal: Vector3<f64>,
    pub material: Material,
    pub surface: (f64, f64),
}

/// The room's interior: a box from the floor (z = 0) to the ceiling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Room {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
    pub height_m: f64,
    pub floor: Material,
    pub walls: Material,
    pub ceiling: Material,
}

impl Room {
    /// Where a ray from inside leaves the room. `None` only for a ray starting outside.
    pub fn exit(&self, origin: &Point3<f64>, dir: &Vector3<f64>) -> Option<Hit> {
        let mut best: Option<(f64, usize)> = None;
        let bounds = [(self.x0, self.x1), (self.y0, self.y1), (0.0, self.height_m)];
        for (axis, (lo, hi)) in bounds.into_iter().enumerate() {
            let d = dir[axis];
            if d.abs() < 1e-12 {
                continue;
            }
            let t = if d > 0.0 {
                (hi - origin[axis]) / d
            } else {
                (lo - origin[axis]) / d
            };
            if t > MIN_T && best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, axis));
            }
        }
        let (t, axis) = best?;
        let p = origin + dir * t;
        let mut normal = Vector3::zeros();
        normal[axis] = -dir[axis].signum();
        let (material, surface) = match axis {
            2 if dir.z < 0.0 => (self.floor, (p.x, p.y)),
            2 => (self.ceiling, (p.x, p.y)),
            0 => (self.walls, (p.y, p.z)),
            _ => (self.walls, (p.x, p.z)),
        };
        Some(Hit {
            t,
            normal,
            material,
            surface,
        })
    }
}

/// An upright solid's horizontal frame: `base` on the floor, yaw about z.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Frame2 {
    x: f64,
    y: f64,
    cos: f64,
    sin: f64,
}

impl Frame2 {
    fn new(x: f64, y: f64, yaw_rad: f64) -> Self {
        Self {
            x,
            y,
            cos: yaw_rad.cos(),
            sin: yaw_rad.sin(),
        }
    }

    /// World to local: (along the yaw direction, across it, z).
    fn point(&self, p: &Point3<f64>) -> Vector3<f64> {
        let (dx, dy) = (p.x - self.x, p.y - self.y);
        Vector3::new(
            dx * self.cos + dy * self.sin,
            -dx * self.sin + dy * self.cos,
            p.z,
        )
    }

    fn dir(&self, d: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            d.x * self.cos + d.y * self.sin,
            -d.x * self.sin + d.y * self.cos,
            d.z,
        )
    }

    fn dir_to_world(&self, d: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            d.x * self.cos - d.y * self.sin,
            d.x * self.sin + d.y * self.cos,
            d.z,
        )
    }
}

/// Entry and exit of a ray through the slab `lo <= o + t d <= hi`.
fn slab(o: f64, d: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if d.abs() < 1e-12 {
        return (lo..=hi)
            .contains(&o)
            .then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (a, b) = ((lo - o) / d, (hi - o) / d);
    Some((a.min(b), a.max(b)))
}

/// Intersection of a local-frame ray with an axis-aligned box; entry distance and the axis
/// of the entry face.
fn box_entry(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    lo: &Vector3<f64>,
    hi: &Vector3<f64>,
) -> Option<(f64, usize)> {
    let (mut t0, mut t1, mut axis) = (f64::NEG_INFINITY, f64::INFINITY, 0);
    for k in 0..3 {
        let (a, b) = slab(o[k], d[k], lo[k], hi[k])?;
        if a > t0 {
            t0 = a;
            axis = k;
        }
        t1 = t1.min(b);
    }
    (t0 <= t1 && t0 > MIN_T).then_some((t0, axis))
}

/// A solid that stands upright in the room.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solid {
    /// A box: footprint `2 half_x x 2 half_y` around (x, y) turned by `yaw_rad`, from `z0` to `z1`.
    Block {
        x: f64,
        y: f64,
        yaw_rad: f64,
        half_x: f64,
        half_y: f64,
        z0: f64,
        z1: f64,
        material: Material,
    },
    /// A vertical cylinder around (x, y) from `z0` to `z1`.
    Cylinder {
        x: f64,
        y: f64,
        radius: f64,
        z0: f64,
        z1: f64,
        material: Material,
    },
    /// The guitar standing at (x, y), its front facing the direction `yaw_rad`, in `finish`
    /// (a case of the same outline when the finish says so).
    Guitar {
        x: f64,
        y: f64,
        yaw_rad: f64,
        finish: GuitarFinish,
    },
}

/// One part of the guitar in its local frame (out = towards the front, across, up).
struct GuitarPart {
    /// Ellipse (centre across, centre up, semi-axes) or rectangle (across and up ranges).
    section: Section,
    out: (f64, f64),
    front: Material,
}

enum Section {
    Ellipse { a: f64, u: f64, ra: f64, ru: f64 },
    Rect { a: (f64, f64), u: (f64, f64) },
}

const HALF_THICKNESS: f64 = GUITAR_THICKNESS_M / 2.0;

/// Lower bout, upper bout, neck, headstock: 0.4 m wide, 1.0 m tall, 0.1 m deep body.
const GUITAR_PARTS: [GuitarPart; 4] = [
    GuitarPart {
        section: Section::Ellipse {
            a: 0.0,
            u: 0.19,
            ra: 0.2,
            ru: 0.19,
        },
        out: (-HALF_THICKNESS, HALF_THICKNESS),
        front: Material::GuitarTop,
    },
    GuitarPart {
        section: Section::Ellipse {
            a: 0.0,
            u: 0.5,
            ra: 0.15,
            ru: 0.16,
        },
        out: (-HALF_THICKNESS, HALF_THICKNESS),
        front: Material::GuitarTop,
    },
    GuitarPart {
        section: Section::Rect {
            a: (-0.025, 0.025),
            u: (0.6, 0.9),
        },
        out: (-0.02, 0.04),
        front: Material::Fretboard,
    },
    GuitarPart {
        section: Section::Rect {
            a: (-0.045, 0.045),
            u: (0.9, GUITAR_HEIGHT_M),
        },
        out: (-0.01, 0.03),
        front: Material::Wood {
            base: [0.25, 0.12, 0.05],
        },
    },
];

impl Solid {
    /// World axis-aligned bounds, for screen-space culling.
    pub fn bounds(&self) -> (Point3<f64>, Point3<f64>) {
        match *self {
            Solid::Block {
                x,
                y,
                half_x,
                half_y,
                z0,
                z1,
                ..
            } => {
                let r = half_x.hypot(half_y);
                (Point3::new(x - r, y - r, z0), Point3::new(x + r, y + r, z1))
            }
            Solid::Cylinder {
                x,
                y,
                radius,
                z0,
                z1,
                ..
            } => (
                Point3::new(x - radius, y - radius, z0),
                Point3::new(x + radius, y + radius, z1),
            ),
            Solid::Guitar { x, y, .. } => {
                let r = (GUITAR_WIDTH_M / 2.0).hypot(HALF_THICKNESS);
                (
                    Point3::new(x - r, y - r, 0.0),
                    Point3::new(x + r, y + r, GUITAR_HEIGHT_M),
                )
            }
        }
    }

    pub fn intersect(&self, origin: &Point3<f64>, dir: &Vector3<f64>) -> Option<Hit> {
        match *self {
            Solid::Block {
                x,
                y,
                yaw_rad,
                half_x,
                half_y,
                z0,
                z1,
                material,
            } => {
                let frame = Frame2::new(x, y, yaw_rad);
                let (o, d) = (frame.point(origin), frame.dir(dir));
                let lo = Vector3::new(-half_x, -half_y, z0);
                let hi = Vector3::new(half_x, half_y, z1);
                let (t, axis) = box_entry(&o, &d, &lo, &hi)?;
                let p = o + d * t;
                let mut n = Vector3::zeros();
                n[axis] = -d[axis].signum();
                let mid = (z0 + z1) / 2.0;
                let surface = match axis {
                    0 => (p.y, p.z - mid),
                    1 => (p.x, p.z - mid),
                    _ => (p.x, p.y),
                };
                Some(Hit {
                    t,
                    normal: frame.dir_to_world(&n),
                    material,
                    surface,
                })
            }
            Solid::Cylinder {
                x,
                y,
                radius,
                z0,
                z1,
                material,
            } => cylinder(origin, dir, x, y, radius, z0, z1, material),
            Solid::Guitar {
                x,
                y,
                yaw_rad,
                finish,
            } => guitar(origin, dir, x, y, yaw_rad).map(|hit| Hit {
                material: finish.skin(hit.material),
                ..hit
            }),
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn cylinder(
    origin: &Point3<f64>,
    dir: &Vector3<f64>,
    x: f64,
    y: f64,
    radius: f64,
    z0: f64,
    z1: f64,
    material: Material,
) -> Option<Hit> {
    let (ox, oy) = (origin.x - x, origin.y - y);
    let a = dir.x * dir.x + dir.y * dir.y;
    let b = ox * dir.x + oy * dir.y;
    let c = ox * ox + oy * oy - radius * radius;
    let (s0, s1) = if a < 1e-12 {
        if c > 0.0 {
            return None;
        }
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        let disc = b * b - a * c;
        if disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        ((-b - root) / a, (-b + root) / a)
    };
    let (h0, h1) = slab(origin.z, dir.z, z0, z1)?;
    let (t0, t1) = (s0.max(h0), s1.min(h1));
    if t0 > t1 || t0 <= MIN_T {
        return None;
    }
    let p = origin + dir * t0;
    if h0 >= s0 {
        let normal = Vector3::new(0.0, 0.0, -dir.z.signum());
        return Some(Hit {
            t: t0,
            normal,
            material,
            surface: (p.x - x, p.y - y),
        });
    }
    let normal = Vector3::new(p.x - x, p.y - y, 0.0) / radius;
    let angle = (p.y - y).atan2(p.x - x);
    Some(Hit {
        t: t0,
        normal,
        material,
        surface: (angle * radius, p.z),
    })
}

fn guitar(origin: &Point3<f64>, dir: &Vector3<f64>, x: f64, y: f64, yaw_rad: f64) -> Option<Hit> {
    let frame = Frame2::new(x, y, yaw_rad);
    // Local axes: 0 = out (front direction), 1 = across, 2 = up.
    let (o, d) = (frame.point(origin), frame.dir(dir));
    let mut best: Option<Hit> = None;
    for part in &GUITAR_PARTS {
        let Some((o0, o1)) = slab(o.x, d.x, part.out.0, part.out.1) else {
            continue;
        };
        // The section's interval and, for a side hit, its local normal (across, up).
        let (s0, s1, side_normal) = match part.section {
            Section::Ellipse { a, u, ra, ru } => {
                let (x0, y0) = ((o.y - a) / ra, (o.z - u) / ru);
                let (dx, dy) = (d.y / ra, d.z / ru);
                let qa = dx * dx + dy * dy;
                let qb = x0 * dx + y0 * dy;
                let qc = x0 * x0 + y0 * y0 - 1.0;
                if qa < 1e-12 {
                    if qc > 0.0 {
                        continue;
                    }
                    (f64::NEG_INFINITY, f64::INFINITY, (0.0, 0.0))
                } else {
                    let disc = qb * qb - qa * qc;
                    if disc < 0.0 {
                        continue;
                    }
                    let root = disc.sqrt();
                    let s0 = (-qb - root) / qa;
                    let (hx, hy) = (x0 + dx * s0, y0 + dy * s0);
                    (s0, (-qb + root) / qa, (hx / ra, hy / ru))
                }
            }
            Section::Rect { a, u } => {
                let Some((a0, a1)) = slab(o.y, d.y, a.0, a.1) else {
                    continue;
                };
                let Some((u0, u1)) = slab(o.z, d.z, u.0, u.1) else {
                    continue;
                };
                if a0 > u0 {
                    (a0, a1.min(u1), (-d.y.signum(), 0.0))
                } else {
                    (u0, a1.min(u1), (0.0, -d.z.signum()))
                }
            }
        };
        let (t0, t1) = (o0.max(s0), o1.min(s1));
        if t0 > t1 || t0 <= MIN_T || best.is_some_and(|b| b.t <= t0) {
            continue;
        }
        let p = o + d * t0;
        let hit = if o0 >= s0 {
            // Through the front or the back face.
            let front = d.x < 0.0;
            let local = Vector3::new(if front { 1.0 } else { -1.0 }, 0.0, 0.0);
            let material = if front {
                part.front
            } else {
                Material::GuitarBack
            };
            Hit {
                t: t0,
                normal: frame.dir_to_world(&local),
                material,
                surface: (p.y, p.z),
            }
        } else {
            let local = Vector3::new(0.0, side_normal.0, side_normal.1).normalize();
            let from_front = part.out.1 - p.x;
            Hit {
                t: t0,
                normal: frame.dir_to_world(&local),
                material: Material::GuitarSide,
                surface: (p.z, from_front),
            }
        };
        best = Some(hit);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guitar_front_side_and_back_hits() {
        let g = Solid::Guitar {
            x: 0.0,
            y: 0.0,
            yaw_rad: 0.0,
            finish: GuitarFinish::PAPER,
        };
        // Facing +x: a ray from x = 3 towards -x at height 0.2 meets the front at x = 0.05.
        let hit = g
            .intersect(&Point3::new(3.0, 0.0, 0.2), &-Vector3::x())
            .unwrap();
        assert!((hit.t - 2.95).abs() < 1e-12 && hit.material == Material::GuitarTop);
        assert!((hit.normal - Vector3::x()).norm() < 1e-12);
        // From behind: the black back at x = -0.05.
        let hit = g
            .intersect(&Point3::new(-3.0, 0.0, 0.2), &Vector3::x())
            .unwrap();
        assert!((hit.t - 2.95).abs() < 1e-12 && hit.material == Material::GuitarBack);
        // From the side (+y) at the lower bout's centre height: its rim at y = 0.2.
        let hit = g
            .intersect(&Point3::new(0.0, 3.0, 0.19), &-Vector3::y())
            .unwrap();
        assert!((hit.t - 2.8).abs() < 1e-9 && hit.material == Material::GuitarSide);
        // Above the headstock: nothing.
        assert!(
            g.intersect(&Point3::new(3.0, 0.0, 1.05), &-Vector3::x())
                .is_none()
        );
        // Beside the neck at 0.8 m: nothing (the neck is 5 cm wide).
        assert!(
            g.intersect(&Point3::new(3.0, 0.1, 0.8), &-Vector3::x())
                .is_none()
        );
    }

    #[test]
    fn block_cylinder_and_room() {
        let block = Solid::Block {
            x: 2.0,
            y: 0.0,
            yaw_rad: std::f64::consts::FRAC_PI_4,
            half_x: 0.5,
            half_y: 0.5,
            z0: 0.0,
            z1: 1.0,
            material: Material::Plain { base: [0.5; 3] },
        };
        // A square turned 45 degrees shows its corner at x = 2 - 0.5 sqrt 2.
        let hit = block
            .intersect(&Point3::new(0.0, 0.0, 0.5), &Vector3::x())
            .unwrap();
        assert!((hit.t - (2.0 - 0.5 * 2f64.sqrt())).abs() < 1e-9);
        let pole = Solid::Cylinder {
            x: 2.0,
            y: 0.0,
            radius: 0.1,
            z0: 0.0,
            z1: 1.6,
            material: Material::Plain { base: [0.5; 3] },
        };
        let hit = pole
            .intersect(&Point3::new(0.0, 0.0, 1.0), &Vector3::x())
            .unwrap();
        assert!((hit.t - 1.9).abs() < 1e-12 && (hit.normal + Vector3::x()).norm() < 1e-12);
        let room = Room {
            x0: -1.0,
            x1: 6.0,
            y0: -1.0,
            y1: 3.0,
            height_m: 2.8,
            floor: Material::Plain { base: [0.4; 3] },
            walls: Material::Plain { base: [0.7; 3] },
            ceiling: Material::Plain { base: [0.9; 3] },
        };
        // Straight down from 1.5 m: the floor after 1.5 m.
        let hit = room
            .exit(&Point3::new(0.0, 0.0, 1.5), &-Vector3::z())
            .unwrap();
        assert!((hit.t - 1.5).abs() < 1e-12 && hit.material == room.floor);
        let hit = room
            .exit(&Point3::new(0.0, 0.0, 1.5), &Vector3::x())
            .unwrap();
        assert!((hit.t - 6.0).abs() < 1e-12 && hit.material == room.walls);
    }
}
