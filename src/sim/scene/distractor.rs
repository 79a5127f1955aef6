//! Clutter and furniture on the floor, and the solids each is made of.

use crate::sim::raycast::{GUITAR_WIDTH_M, Solid};
use crate::sim::texture::{Albedo, GuitarFinish, Material};

/// Height of a standing lamp's shade, metres.
const LAMP_SHADE_HEIGHT_M: f64 = 0.25;

/// Clutter and furniture that stand on the floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distractor {
    /// A cardboard box of `size` (x, y, z) metres.
    Box {
        x: f64,
        y: f64,
        yaw_rad: f64,
        size: [f64; 3],
    },
    /// A chair; a black seat and back return no depth.
    Chair {
        x: f64,
        y: f64,
        yaw_rad: f64,
        black: bool,
    },
    /// A tall narrow loudspeaker cabinet, about the guitar's height.
    Speaker {
        x: f64,
        y: f64,
        yaw_rad: f64,
        height_m: f64,
    },
    /// A floor lamp: base, 1.6 m pole, shade.
    Lamp { x: f64, y: f64 },
    /// A wooden cabinet of `size` (x, y, z) metres, about the guitar's height.
    Cabinet {
        x: f64,
        y: f64,
        yaw_rad: f64,
        size: [f64; 3],
        wood: Albedo,
    },
    /// A standing lamp of a room's own height and shade.
    StandingLamp {
        x: f64,
        y: f64,
        height_m: f64,
        shade_radius_m: f64,
    },
    /// A second instrument case: the guitar's outline and size in one colour.
    Case {
        x: f64,
        y: f64,
        yaw_rad: f64,
        colour: Albedo,
    },
}

impl Distractor {
    pub(super) fn position(&self) -> (f64, f64) {
        match *self {
            Distractor::Box { x, y, .. }
            | Distractor::Chair { x, y, .. }
            | Distractor::Speaker { x, y, .. }
            | Distractor::Lamp { x, y }
            | Distractor::Cabinet { x, y, .. }
            | Distractor::StandingLamp { x, y, .. }
            | Distractor::Case { x, y, .. } => (x, y),
        }
    }

    /// Footprint radius, metres.
    pub(super) fn radius(&self) -> f64 {
        match *self {
            Distractor::Box { size, .. } => size[0].hypot(size[1]) / 2.0,
            Distractor::Chair { .. } => 0.33,
            Distractor::Speaker { .. } => 0.22,
            Distractor::Lamp { .. } => 0.2,
            Distractor::Cabinet { size, .. } => size[0].hypot(size[1]) / 2.0,
            Distractor::StandingLamp { shade_radius_m, .. } => shade_radius_m,
            Distractor::Case { .. } => GUITAR_WIDTH_M / 2.0,
        }
    }

    pub(super) fn solids(&self, out: &mut Vec<Solid>) {
        match *self {
            Distractor::Box {
                x,
                y,
                yaw_rad,
                size,
            } => out.push(Solid::Block {
                x,
                y,
                yaw_rad,
                half_x: size[0] / 2.0,
                half_y: size[1] / 2.0,
                z0: 0.0,
                z1: size[2],
                material: Material::Cardboard {
                    base: [0.62, 0.45, 0.28],
                },
            }),
            Distractor::Chair {
                x,
                y,
                yaw_rad,
                black,
            } => {
                let seat = if black {
                    Material::Plain {
                        base: [0.03, 0.03, 0.035],
                    }
                } else {
                    Material::Wood {
                        base: [0.55, 0.38, 0.22],
                    }
                };
                let frame = Material::Plain {
                    base: [0.35, 0.35, 0.37],
                };
                let (c, s) = (yaw_rad.cos(), yaw_rad.sin());
                let at = |a: f64, b: f64| (x + a * c - b * s, y + a * s + b * c);
                out.push(Solid::Block {
                    x,
                    y,
                    yaw_rad,
                    half_x: 0.22,
                    half_y: 0.22,
                    z0: 0.42,
                    z1: 0.46,
                    material: seat,
                });
                for (a, b) in [(-0.19, -0.19), (-0.19, 0.19), (0.19, -0.19), (0.19, 0.19)] {
                    let (lx, ly) = at(a, b);
                    out.push(Solid::Block {
                        x: lx,
                        y: ly,
                        yaw_rad,
                        half_x: 0.02,
                        half_y: 0.02,
                        z0: 0.0,
                        z1: 0.42,
                        material: frame,
                    });
                }
                let (bx, by) = at(-0.2, 0.0);
                out.push(Solid::Block {
                    x: bx,
                    y: by,
                    yaw_rad,
                    half_x: 0.02,
                    half_y: 0.22,
                    z0: 0.46,
                    z1: 0.9,
                    material: seat,
                });
            }
            Distractor::Speaker {
                x,
                y,
                yaw_rad,
                height_m,
            } => out.push(Solid::Block {
                x,
                y,
                yaw_rad,
                half_x: 0.15,
                half_y: 0.14,
                z0: 0.0,
                z1: height_m,
                material: Material::Plain {
                    base: [0.16, 0.15, 0.15],
                },
            }),
            Distractor::Lamp { x, y } => {
                let metal = Material::Plain {
                    base: [0.6, 0.6, 0.62],
                };
                out.push(Solid::Cylinder {
                    x,
                    y,
                    radius: 0.15,
                    z0: 0.0,
                    z1: 0.03,
                    material: metal,
                });
                out.push(Solid::Cylinder {
                    x,
                    y,
                    radius: 0.015,
                    z0: 0.03,
                    z1: 1.4,
                    material: metal,
                });
                out.push(Solid::Cylinder {
                    x,
                    y,
                    radius: 0.2,
                    z0: 1.4,
                    z1: 1.65,
                    material: Material::Plain {
                        base: [0.9, 0.85, 0.7],
                    },
                });
            }
            Distractor::Cabinet {
                x,
                y,
                yaw_rad,
                size,
                wood,
            } => out.push(Solid::Block {
                x,
                y,
                yaw_rad,
                half_x: size[0] / 2.0,
                half_y: size[1] / 2.0,
                z0: 0.0,
                z1: size[2],
                material: Material::Wood { base: wood },
            }),
            Distractor::StandingLamp {
                x,
                y,
                height_m,
                shade_radius_m,
            } => {
                let metal = Material::Plain {
                    base: [0.3, 0.3, 0.32],
                };
                let shade_z0 = height_m - LAMP_SHADE_HEIGHT_M;
                out.push(Solid::Cylinder {
                    x,
                    y,
                    radius: shade_radius_m * 0.8,
                    z0: 0.0,
                    z1: 0.03,
                    material: metal,
                });
                out.push(Solid::Cylinder {
                    x,
                    y,
                    radius: 0.015,
                    z0: 0.03,
                    z1: shade_z0,
                    material: metal,
                });
                out.push(Solid::Cylinder {
                    x,
                    y,
                    radius: shade_radius_m,
                    z0: shade_z0,
                    z1: height_m,
                    material: Material::Plain {
                        base: [0.92, 0.88, 0.78],
                    },
                });
            }
            Distractor::Case {
                x,
                y,
                yaw_rad,
                colour,
            } => out.push(Solid::Guitar {
                x,
                y,
                yaw_rad,
                finish: GuitarFinish {
                    top: colour,
                    side: colour,
                    back: colour,
                    grain: false,
                    case: true,
                },
            }),
        }
    }
}
