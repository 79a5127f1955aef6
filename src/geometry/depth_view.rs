//! A borrowed, validated view of a 16-bit depth map (docs/ARCHITECTURE.md: raw * scale = Z_cam metres,
//! 0 = no measurement), so a decoded PNG buffer can be used without copying.

use super::error::GeometryError;
use super::rect::PixelRect;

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
}
