//! Per-pixel viewing directions, computed once per camera so that per-frame depth work does
//! not run the iterative undistortion for every pixel.

use nalgebra::{Point2, Point3};

use super::intrinsics::Intrinsics;

/// Ideal normalised `(x, y)` for every pixel centre of a `width x height` image: the camera
/// point at depth Z is `(x Z, y Z, Z)`. Stored as f32 (error ~1e-7, far below a pixel).
#[derive(Debug, Clone, PartialEq)]
pub struct UnprojectionTable {
    width: u32,
    height: u32,
    intrinsics: Intrinsics,
    normalized: Vec<[f32; 2]>,
}

impl UnprojectionTable {
    pub fn new(intrinsics: &Intrinsics, width: u32, height: u32) -> Self {
        let mut normalized = Vec::with_capacity(width as usize * height as usize);
        for v in 0..height {
            for u in 0..width {
                let n = intrinsics.pixel_to_normalized(Point2::new(f64::from(u), f64::from(v)));
                normalized.push([n.x as f32, n.y as f32]);
            }
        }
        Self {
            width,
            height,
            intrinsics: *intrinsics,
            normalized,
        }
    }

    /// Whether this table was built for that camera (so a cached table can be reused).
    pub fn matches(&self, intrinsics: &Intrinsics, width: u32, height: u32) -> bool {
        self.width == width && self.height == height && self.intrinsics == *intrinsics
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// Normalised direction of pixel `(u, v)`; panics outside the image.
    #[inline]
    pub fn normalized(&self, u: u32, v: u32) -> [f32; 2] {
        assert!(
            u < self.width && v < self.height,
            "pixel ({u}, {v}) outside the table"
        );
        self.normalized[v as usize * self.width as usize + u as usize]
    }

    /// Camera-frame point of pixel `(u, v)` at depth `z_m` along the optical axis.
    #[inline]
    pub fn camera_point(&self, u: u32, v: u32, z_m: f64) -> Point3<f64> {
        let [x, y] = self.normalized(u, v);
        Point3::new(f64::from(x) * z_m, f64::from(y) * z_m, z_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_agrees_with_direct_undistortion() {
        let lens = Intrinsics::new(
            520.0,
            515.0,
            322.0,
            241.0,
            [-0.25, 0.08, 0.001, 0.0005, 0.0],
        )
        .unwrap();
        let table = UnprojectionTable::new(&lens, 64, 48);
        for &(u, v) in &[(0u32, 0u32), (63, 47), (20, 30)] {
            let direct = lens.pixel_to_normalized(Point2::new(f64::from(u), f64::from(v)));
            let [x, y] = table.normalized(u, v);
            assert!(
                (f64::from(x) - direct.x).abs() < 1e-6 && (f64::from(y) - direct.y).abs() < 1e-6
            );
        }
        assert!(table.matches(&lens, 64, 48));
        assert!(!table.matches(&lens, 64, 49));
    }
}
