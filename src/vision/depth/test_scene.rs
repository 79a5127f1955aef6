//! A ray-cast Kinect scene for the depth tests: a floor, a wall and boxes.

use nalgebra::{Point3, Vector3};

use super::{AxisDepth, ObjectSize};
use crate::geometry::{Camera, PixelRect, Pose};

/// An axis-aligned box in world coordinates; `dark_band` (heights) returns no depth, like the
/// black parts of the paper's guitar.
pub(super) struct WorldBox {
    pub(super) min: Point3<f64>,
    pub(super) max: Point3<f64>,
    pub(super) dark_band: Option<(f64, f64)>,
}

pub(super) fn kinect_camera() -> Camera {
    let pose = Pose::looking_at(
        Point3::new(-0.5, 1.2, 1.5),
        Point3::new(2.4, 1.2, 0.0),
        Vector3::z(),
    )
    .unwrap();
    Camera::kinect_v1(pose)
}

/// Ray casting of a floor (z = 0), a wall at x = 4 and the boxes: depth in mm along the
/// optical axis, 0 where nothing is hit or a dark band is hit.
pub(super) fn render(camera: &Camera, boxes: &[WorldBox]) -> Vec<u16> {
    let eye = camera.pose.camera_centre_world();
    let mut depth = vec![0u16; (camera.width * camera.height) as usize];
    for v in 0..camera.height {
        for u in 0..camera.width {
            let ray = camera.pixel_ray_world(f64::from(u), f64::from(v));
            let d = ray.direction.into_inner();
            let mut best = f64::INFINITY;
            let mut dark = false;
            if d.z < 0.0 {
                best = -eye.z / d.z;
            }
            if d.x > 0.0 {
                best = best.min((4.0 - eye.x) / d.x);
            }
            for b in boxes {
                let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
                for k in 0..3 {
                    let (a, c) = ((b.min[k] - eye[k]) / d[k], (b.max[k] - eye[k]) / d[k]);
                    t0 = t0.max(a.min(c));
                    t1 = t1.min(a.max(c));
                }
                if t0 <= t1 && t0 < best {
                    best = t0;
                    let z = eye.z + d.z * t0;
                    dark = b.dark_band.is_some_and(|(lo, hi)| (lo..hi).contains(&z));
                }
            }
            if best.is_finite() && !dark {
                let z_cam = camera.pose.world_to_camera(&ray.at(best)).z;
                depth[(v * camera.width + u) as usize] = (z_cam * 1000.0).round() as u16;
            }
        }
    }
    depth
}

pub(super) fn projected_box(camera: &Camera, b: &WorldBox) -> PixelRect {
    let mut us = Vec::new();
    let mut vs = Vec::new();
    for &x in &[b.min.x, b.max.x] {
        for &y in &[b.min.y, b.max.y] {
            for &z in &[b.min.z, b.max.z] {
                let p = camera.project_world(&Point3::new(x, y, z)).unwrap();
                us.push(p.x);
                vs.push(p.y);
            }
        }
    }
    let (u0, u1) = (
        us.iter().cloned().fold(f64::MAX, f64::min),
        us.iter().cloned().fold(f64::MIN, f64::max),
    );
    let (v0, v1) = (
        vs.iter().cloned().fold(f64::MAX, f64::min),
        vs.iter().cloned().fold(f64::MIN, f64::max),
    );
    PixelRect::new(
        u0.round() as i32,
        v0.round() as i32,
        (u1 - u0).round() as i32,
        (v1 - v0).round() as i32,
    )
}

/// A 0.4 m wide, 0.1 m thick, 1 m tall upright object centred on (2, 1.2), facing the
/// camera, with an unmeasured band at 0.45..0.55 m that splits it in two.
pub(super) fn guitar_box() -> WorldBox {
    WorldBox {
        min: Point3::new(1.95, 1.0, 0.0),
        max: Point3::new(2.05, 1.4, 1.0),
        dark_band: Some((0.45, 0.55)),
    }
}

pub(super) const GUITAR: ObjectSize = ObjectSize {
    width_m: 0.4,
    height_m: 1.0,
};

/// [`guitar_box`]'s axis: 0.05 m behind its 0.1 m thick front, 0.2 m behind its side.
pub(super) const GUITAR_AXIS: AxisDepth = AxisDepth {
    face_on_m: 0.05,
    edge_on_m: 0.2,
};
