//! The geometry layer's errors: each says what is wrong with the calibration or data given.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeometryError {
    #[error("focal lengths must be finite and positive, got fx = {fx}, fy = {fy}")]
    BadFocalLength { fx: f64, fy: f64 },

    #[error("the principal point must be finite, got cx = {cx}, cy = {cy}")]
    BadPrincipalPoint { cx: f64, cy: f64 },

    #[error("distortion must be 4 or 5 finite numbers [k1, k2, p1, p2, k3?], got {got:?}")]
    BadDistortion { got: Vec<f64> },

    #[error(
        "rotation is not a proper rotation matrix: max |R^T R - I| = {orthogonality_error:.3e}, \
         det = {determinant:.9} (tolerance {tolerance:e})"
    )]
    NotARotation {
        orthogonality_error: f64,
        determinant: f64,
        tolerance: f64,
    },

    #[error("translation must be finite, got {translation:?}")]
    BadTranslation { translation: [f64; 3] },

    #[error("image size must be positive, got {width} x {height}")]
    BadImageSize { width: u32, height: u32 },

    #[error("depth map of {width} x {height} needs {expected} values, got {got}")]
    DepthSizeMismatch {
        width: u32,
        height: u32,
        expected: usize,
        got: usize,
    },

    #[error("depth scale must be finite and positive, got {scale_m} m per unit")]
    BadDepthScale { scale_m: f64 },

    #[error("floor plan: {at}: {problem}")]
    BadFloorPlan { at: String, problem: String },
}
