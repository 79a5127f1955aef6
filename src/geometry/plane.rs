//! Planes as `n . X + d = 0` with a unit normal, and the floor plane seen from a camera.

use nalgebra::{Matrix3, Point3, Unit, Vector3};

/// `normal . X + offset = 0`, `normal` of unit length. The signed distance is positive on the
/// side the normal points to; for a floor, the normal points up, so it is the height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub normal: Unit<Vector3<f64>>,
    pub offset: f64,
}

/// A ray `origin + s * direction`, `s >= 0`, `direction` of unit length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: Point3<f64>,
    pub direction: Unit<Vector3<f64>>,
}

impl Ray {
    pub fn at(&self, s: f64) -> Point3<f64> {
        self.origin + self.direction.into_inner() * s
    }
}

impl Plane {
    /// The world floor, z = 0, normal up.
    pub fn world_floor() -> Self {
        Self {
            normal: Vector3::z_axis(),
            offset: 0.0,
        }
    }

    /// `a X + b Y + c Z + d = 0` (the paper's eq. 1) normalised; `None` when (a, b, c) is zero.
    pub fn from_coefficients(a: f64, b: f64, c: f64, d: f64) -> Option<Self> {
        let v = Vector3::new(a, b, c);
        let norm = v.norm();
        if !(norm > 1e-12 && norm.is_finite() && d.is_finite()) {
            return None;
        }
        Some(Self {
            normal: Unit::new_unchecked(v / norm),
            offset: d / norm,
        })
    }

    /// The plane through three points, normal by the right-hand rule (p0, p1, p2);
    /// `None` when they are collinear.
    pub fn through_points(p0: &Point3<f64>, p1: &Point3<f64>, p2: &Point3<f64>) -> Option<Self> {
        let normal = Unit::try_new((p1 - p0).cross(&(p2 - p0)), 1e-12)?;
        Some(Self {
            normal,
            offset: -normal.dot(&p0.coords),
        })
    }

    pub fn signed_distance(&self, point: &Point3<f64>) -> f64 {
        self.normal.dot(&point.coords) + self.offset
    }

    /// The same plane with the normal reversed.
    pub fn flipped(&self) -> Self {
        Self {
            normal: -self.normal,
            offset: -self.offset,
        }
    }

    /// Where the ray meets the plane; `None` when parallel or the plane lies behind the origin.
    pub fn intersect(&self, ray: &Ray) -> Option<Point3<f64>> {
        let along = self.normal.dot(&ray.direction);
        if along.abs() < 1e-12 {
            return None;
        }
        let s = -self.signed_distance(&ray.origin) / along;
        (s >= 0.0).then(|| ray.at(s))
    }

    /// Angle between the normals in radians, ignoring their sign.
    pub fn angle_to(&self, other: &Plane) -> f64 {
        self.normal.dot(&other.normal).abs().min(1.0).acos()
    }

    /// This plane in the frame where a point `X` is `rotation * X + translation` (for a camera
    /// pose, the plane in camera coordinates: see `Pose::plane_to_camera`).
    ///
    /// From `X = R^T (X' - t)`: `n . X + d = (R n) . X' + d - (R n) . t`.
    pub fn transformed(&self, rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> Self {
        let normal = Unit::new_normalize(rotation * self.normal.into_inner());
        Self {
            normal,
            offset: self.offset - normal.dot(translation),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_and_intersection() {
        // Hand computation: plane 2z - 4 = 0 is z = 2; the point (1, 1, 5) is 3 above it.
        let plane = Plane::from_coefficients(0.0, 0.0, 2.0, -4.0).unwrap();
        assert!((plane.signed_distance(&Point3::new(1.0, 1.0, 5.0)) - 3.0).abs() < 1e-12);
        let ray = Ray {
            origin: Point3::new(0.0, 0.0, 5.0),
            direction: Unit::new_normalize(Vector3::new(1.0, 0.0, -1.0)),
        };
        // Going down at 45 degrees from height 5 reaches z = 2 after 3 along x.
        let hit = plane.intersect(&ray).unwrap();
        assert!((hit - Point3::new(3.0, 0.0, 2.0)).norm() < 1e-12);
        let away = Ray {
            origin: ray.origin,
            direction: Unit::new_normalize(Vector3::new(1.0, 0.0, 1.0)),
        };
        assert!(plane.intersect(&away).is_none());
        assert!(Plane::from_coefficients(0.0, 0.0, 0.0, 1.0).is_none());
    }

    #[test]
    fn through_points_right_hand_rule() {
        // (0,0,0), (1,0,0), (0,1,0): normal x cross y = +z.
        let plane = Plane::through_points(
            &Point3::origin(),
            &Point3::new(1.0, 0.0, 0.0),
            &Point3::new(0.0, 1.0, 0.0),
        )
        .unwrap();
        assert!((plane.normal.into_inner() - Vector3::z()).norm() < 1e-12);
        let p = Point3::new(2.0, 0.0, 0.0);
        assert!(Plane::through_points(&Point3::origin(), &p, &(p * 2.0)).is_none());
    }
}
