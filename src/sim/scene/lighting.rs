//! A frame's illumination: ambient, a distant sun and a lamp, under a room's light style.

use nalgebra::{Point3, Vector3};
use rand::Rng;
use rand_pcg::Pcg64Mcg;

use super::style::LightStyle;
use crate::sim::texture::Albedo;

/// Frame-to-frame wander of the sun's azimuth around the room's window direction, radians.
const SUN_AZIMUTH_JITTER_RAD: f64 = 0.3;

/// Illumination of one frame (linear units; white surfaces reach ~1 under full light).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    pub ambient: f64,
    /// Direction towards the distant light (unit).
    pub sun_direction: Vector3<f64>,
    pub sun: f64,
    pub lamp_position: Point3<f64>,
    pub lamp: f64,
    /// Colour of the light, per channel.
    pub tint: [f64; 3],
    pub exposure: f64,
}

impl Lighting {
    /// This frame's light in a room of `style`: gains and cast applied, the sun from the
    /// room's window direction (give or take [`SUN_AZIMUTH_JITTER_RAD`]) at the drawn height.
    pub(super) fn styled(mut self, style: &LightStyle, rng: &mut Pcg64Mcg) -> Self {
        self.ambient *= style.ambient_gain;
        self.sun *= style.sun_gain;
        self.lamp *= style.lamp_gain;
        self.exposure *= style.exposure_gain;
        for c in 0..3 {
            self.tint[c] *= style.tint[c];
        }
        let elevation = self.sun_direction.z.clamp(-1.0, 1.0).asin();
        let azimuth =
            style.sun_azimuth_rad + rng.gen_range(-SUN_AZIMUTH_JITTER_RAD..SUN_AZIMUTH_JITTER_RAD);
        self.sun_direction = Vector3::new(
            elevation.cos() * azimuth.cos(),
            elevation.cos() * azimuth.sin(),
            elevation.sin(),
        );
        self
    }

    pub(super) fn random(rng: &mut Pcg64Mcg) -> Self {
        let elevation = rng.gen_range(0.5..1.3f64);
        let azimuth = rng.gen_range(0.0..std::f64::consts::TAU);
        let warmth = rng.gen_range(-1.0..1.0);
        Self {
            ambient: rng.gen_range(0.25..0.5),
            sun_direction: Vector3::new(
                elevation.cos() * azimuth.cos(),
                elevation.cos() * azimuth.sin(),
                elevation.sin(),
            ),
            sun: rng.gen_range(0.3..0.8),
            lamp_position: Point3::new(rng.gen_range(0.0..4.8), rng.gen_range(0.0..2.4), 2.6),
            lamp: rng.gen_range(0.0..0.8),
            tint: [1.0 + 0.08 * warmth, 1.0, 1.0 - 0.08 * warmth],
            exposure: rng.gen_range(0.75..1.25),
        }
    }

    pub(super) fn radiance(
        &self,
        albedo: &Albedo,
        point: &Point3<f64>,
        normal: &Vector3<f64>,
    ) -> [f64; 3] {
        let sun = self.sun * normal.dot(&self.sun_direction).max(0.0);
        let to_lamp = self.lamp_position - point;
        let distance2 = to_lamp.norm_squared();
        let lamp = self.lamp * (normal.dot(&to_lamp) / distance2.sqrt()).max(0.0)
            / (1.0 + distance2 / 4.0);
        let light = (self.ambient + sun + lamp) * self.exposure;
        [0, 1, 2].map(|c| albedo[c] * light * self.tint[c])
    }
}
