//! A point in world coordinates, metres: x and y on the floor, z up with the floor at z = 0.
//! The position part of RFID fixes, vision fixes and location events.

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// World position in metres. Serialises as `{"x", "y", "z"}`; types that carry a position
/// with other fields flatten it, so their JSON keeps `x`, `y` and `z` at the top level.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Position {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Position {
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }

    /// Horizontal distance to `other`, ignoring heights: how far apart two fixes are on the
    /// floor.
    pub fn floor_distance_m(&self, other: &Position) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }
}

impl From<Point3<f64>> for Position {
    fn from(point: Point3<f64>) -> Self {
        Self::new(point.x, point.y, point.z)
    }
}

impl From<Position> for Point3<f64> {
    fn from(position: Position) -> Self {
        Point3::new(position.x, position.y, position.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_distance_ignores_height() {
        // 3-4-5 triangle on the floor, 10 m apart in height.
        let a = Position::new(1.0, 1.0, 0.0);
        let b = Position::new(4.0, 5.0, 10.0);
        assert_eq!(a.floor_distance_m(&b), 5.0);
        assert_eq!(b.floor_distance_m(&a), 5.0);
    }

    #[test]
    fn converts_to_and_from_points_and_serialises_flat() {
        let p = Position::new(1.5, -2.0, 0.25);
        assert_eq!(Position::from(Point3::from(p)), p);
        assert_eq!(
            serde_json::to_string(&p).unwrap(),
            r#"{"x":1.5,"y":-2.0,"z":0.25}"#
        );
    }
}
