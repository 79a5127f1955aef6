//! The image pyramid of `detectMultiScale`: level scales and OpenCV's bit-exact bilinear resize.

pub mod fast;
mod resize;
#[cfg(target_arch = "x86_64")]
mod x86_64;

pub use fast::FastScratch;
pub use resize::{ResizeScratch, resize_linear_exact};

/// OpenCV's `HOGDescriptor::nlevels` default (`DEFAULT_NLEVELS`).
pub const OPENCV_MAX_LEVELS: usize = 64;
/// OpenCV's `detectMultiScale` default scale step.
pub const OPENCV_SCALE_STEP: f64 = 1.05;

/// OpenCV's `cvRound` (round half to even, as `_mm_cvtsd_si32` does).
#[inline]
pub fn cv_round(value: f64) -> i64 {
    value.round_ties_even() as i64
}

/// The scales of `detectMultiScale`'s levels for an image of `size`: 1, step, step^2, ... (by
/// repeated multiplication, as OpenCV does) while the scaled image still holds a `window`.
pub fn level_scales(
    size: (usize, usize),
    window: (usize, usize),
    step: f64,
    max_levels: usize,
) -> Vec<f64> {
    let mut scales = Vec::new();
    let mut scale = 1.0f64;
    for _ in 0..max_levels {
        let (w, h) = level_size(size, scale);
        if w < window.0 || h < window.1 {
            break;
        }
        scales.push(scale);
        if step <= 1.0 {
            break;
        }
        scale *= step;
    }
    scales
}

/// The size of the level at `scale`: `cvRound(size / scale)`.
pub fn level_size(size: (usize, usize), scale: f64) -> (usize, usize) {
    (
        cv_round(size.0 as f64 / scale).max(0) as usize,
        cv_round(size.1 as f64 / scale).max(0) as usize,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_count_for_the_paper_window() {
        // 37 levels for a 32x80 window at 640x480 with scale 1.05, as OpenCV builds them.
        let scales = level_scales((640, 480), (32, 80), OPENCV_SCALE_STEP, OPENCV_MAX_LEVELS);
        assert_eq!(scales.len(), 37);
        assert_eq!(scales[0], 1.0);
        assert!((scales[36] - 1.05f64.powi(36)).abs() < 1e-9);
        // A scale step of 1 (or less) means a single level.
        assert_eq!(level_scales((640, 480), (32, 80), 1.0, 64), vec![1.0]);
        // An image smaller than the window has none.
        assert!(level_scales((20, 60), (32, 80), 1.05, 64).is_empty());
    }
}
