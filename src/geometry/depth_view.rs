//! A borrowed, validated view of a 16-bit depth map (docs/ARCHITECTURE.md: raw * scale = Z_cam metres,
//! 0 = no measurement), so a decoded PNG buffer can be used without copying.

use super::error::GeometryError;
use super::rect::PixelRect;

/// A row of a hole is at least this share unmeasured (a side view's rim may cover half).
pub const HOLE_ROW_SHARE: f64 = 0.3;
/// Rows of ground under a hole's bottom that [`DepthView::hole_bottom`] needs.
pub const GROUND_ROWS: usize = 2;
/// A ground row is at most this share unmeasured (the sensor's dropout is a few percent).
pub const GROUND_ROW_SHARE: f64 = 0.15;

/// Kinect SDK depth unit: millimetres (docs/ARCHITECTURE.md).
pub const DEFAULT_DEPTH_SCALE_M: f64 = 0.001;

/// Kinect v1 axial depth noise: sigma_z = this * Z^2 (docs/ARCHITECTURE.md; Khoshelham and Elberink,
/// "Accuracy and resolution of Kinect depth data", Sensors 2012: ~1.5 mm at 1 m, 4 cm at 5 m).
pub const KINECT_V1_DEPTH_NOISE_PER_M: f64 = 1.5e-3;

/// Kinect v1 working range, metres (Microsoft Kinect SDK default mode: 0.8 m to 4 m).
pub const KINECT_V1_DEPTH_RANGE_M: (f64, f64) = (0.8, 4.0);

/// Standard deviation of a Kinect v1 depth measurement at `z_m` metres.
pub fn kinect_v1_depth_sigma_m(z_m: f64) -> f64 {
    KINECT_V1_DEPTH_NOISE_PER_M * z_m * z_m
}

#[derive(Debug, Clone, Copy)]
pub struct DepthView<'a> {
    width: u32,
    height: u32,
    scale_m: f64,
    data: &'a [u16],
}

impl<'a> DepthView<'a> {
    /// `data` is row-major, `width * height` values.
    pub fn new(
        width: u32,
        height: u32,
        data: &'a [u16],
        scale_m: f64,
    ) -> Result<Self, GeometryError> {
        if width == 0 || height == 0 {
            return Err(GeometryError::BadImageSize { width, height });
        }
        let expected = width as usize * height as usize;
        if data.len() != expected {
            return Err(GeometryError::DepthSizeMismatch {
                width,
                height,
                expected,
                got: data.len(),
            });
        }
        if !(scale_m.is_finite() && scale_m > 0.0) {
            return Err(GeometryError::BadDepthScale { scale_m });
        }
        Ok(Self {
            width,
            height,
            scale_m,
            data,
        })
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn scale_m(&self) -> f64 {
        self.scale_m
    }

    pub fn raw(&self) -> &'a [u16] {
        self.data
    }

    /// Z along the optical axis in metres, `None` where there is no measurement or outside.
    pub fn depth_m(&self, u: u32, v: u32) -> Option<f64> {
        if u >= self.width || v >= self.height {
            return None;
        }
        let raw = self.data[v as usize * self.width as usize + u as usize];
        (raw != 0).then(|| f64::from(raw) * self.scale_m)
    }

    /// Share of the pixels of `rect` (clipped to the image) with no measurement; `None` when
    /// nothing of it is inside.
    pub fn unmeasured_share(&self, rect: PixelRect) -> Option<f64> {
        let rect = rect.clip(self.width, self.height);
        if rect.is_empty() {
            return None;
        }
        let width = self.width as usize;
        let (x0, x1) = (rect.x as usize, rect.right() as usize);
        let unmeasured: usize = (rect.y as usize..rect.bottom() as usize)
            .map(|v| {
                self.data[v * width + x0..v * width + x1]
                    .iter()
                    .filter(|&&d| d == 0)
                    .count()
            })
            .sum();
        Some(unmeasured as f64 / rect.area() as f64)
    }

    /// The bottom edge (one past the last row) of a hole standing on measured ground inside
    /// `rect`: the lowest row with at least [`HOLE_ROW_SHARE`] of its pixels unmeasured whose
    /// next [`GROUND_ROWS`] rows are at most [`GROUND_ROW_SHARE`] unmeasured. An object that
    /// returns no depth is such a hole, and the floor it stands on is measured up to its foot.
    pub fn hole_bottom(&self, rect: PixelRect) -> Option<i32> {
        let rect = rect.clip(self.width, self.height);
        if rect.is_empty() {
            return None;
        }
        let width = self.width as usize;
        let (x0, x1) = (rect.x as usize, rect.right() as usize);
        let share = |v: i32| {
            let row = &self.data[v as usize * width + x0..v as usize * width + x1];
            row.iter().filter(|&&d| d == 0).count() as f64 / row.len() as f64
        };
        let shares: Vec<f64> = (rect.y..rect.bottom()).map(share).collect();
        (0..shares.len().saturating_sub(GROUND_ROWS))
            .rev()
            .find(|&i| {
                shares[i] >= HOLE_ROW_SHARE
                    && shares[i + 1..=i + GROUND_ROWS]
                        .iter()
                        .all(|&s| s <= GROUND_ROW_SHARE)
            })
            .map(|i| rect.y + i as i32 + 1)
    }

    /// Fraction of pixels that hold a measurement.
    pub fn valid_fraction(&self) -> f64 {
        let valid = self.data.iter().filter(|&&d| d != 0).count();
        valid as f64 / self.data.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookups_and_validation() {
        let data = [0u16, 1500, 2000, 0, 4000, 65535];
        let view = DepthView::new(3, 2, &data, 0.001).unwrap();
        assert_eq!(view.depth_m(0, 0), None);
        assert_eq!(view.depth_m(1, 0), Some(1.5));
        assert_eq!(view.depth_m(1, 1), Some(4.0));
        assert_eq!(view.depth_m(3, 0), None);
        assert!((view.valid_fraction() - 4.0 / 6.0).abs() < 1e-12);
        assert!(matches!(
            DepthView::new(4, 2, &data, 0.001),
            Err(GeometryError::DepthSizeMismatch {
                expected: 8,
                got: 6,
                ..
            })
        ));
        assert!(DepthView::new(3, 2, &data, 0.0).is_err());
    }

    #[test]
    fn unmeasured_share_counts_holes_inside_the_clipped_rect() {
        let data = [0u16, 1500, 2000, 0, 4000, 65535];
        let view = DepthView::new(3, 2, &data, 0.001).unwrap();
        assert_eq!(
            view.unmeasured_share(PixelRect::new(0, 0, 3, 2)),
            Some(2.0 / 6.0)
        );
        // The left column holds both holes.
        assert_eq!(
            view.unmeasured_share(PixelRect::new(-5, 0, 6, 2)),
            Some(1.0)
        );
        assert_eq!(view.unmeasured_share(PixelRect::new(1, 0, 9, 9)), Some(0.0));
        assert_eq!(view.unmeasured_share(PixelRect::new(3, 0, 2, 2)), None);
    }

    #[test]
    fn a_hole_ends_where_measured_ground_begins() {
        // 4 wide, 8 tall: a hole in rows 1-4 (columns 1-2), measured ground below, and an
        // unmeasured row 7 at the bottom (beyond the range) that has no ground under it.
        let mut data = vec![1000u16; 32];
        for v in 1..=4 {
            data[v * 4 + 1] = 0;
            data[v * 4 + 2] = 0;
        }
        data[7 * 4..].fill(0);
        let view = DepthView::new(4, 8, &data, 0.001).unwrap();
        assert_eq!(view.hole_bottom(PixelRect::new(0, 0, 4, 8)), Some(5));
        // Without two ground rows under it inside the rect, the hole's bottom is unknown.
        assert_eq!(view.hole_bottom(PixelRect::new(0, 0, 4, 6)), None);
        // No hole at all.
        assert_eq!(view.hole_bottom(PixelRect::new(0, 5, 4, 2)), None);
    }
}
