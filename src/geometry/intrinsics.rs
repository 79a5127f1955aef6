//! Pinhole intrinsics with Brown–Conrady lens distortion, in OpenCV's conventions.
//!
//! Normalised coordinates are `(X/Z, Y/Z)` of a camera-frame point; pixels follow docs/ARCHITECTURE.md
//! (origin top-left, pixel centres at integer coordinates).

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

use super::error::GeometryError;

/// Kinect v1 RGB camera, 640 x 480: Nicolas Burrus' calibration (the paper's reference [10]),
/// as quoted in docs/ARCHITECTURE.md. Burrus gives no distortion worth modelling at this resolution.
pub const KINECT_V1_RGB: Intrinsics = Intrinsics {
    fx: 529.215,
    fy: 525.564,
    cx: 328.943,
    cy: 267.481,
    distortion: [0.0; 5],
};

/// Image size that goes with [`KINECT_V1_RGB`].
pub const KINECT_V1_RGB_SIZE: (u32, u32) = (640, 480);

/// Iterations of the fixed-point undistortion; it stops earlier once the update is negligible.
/// OpenCV's `undistortPoints` runs a fixed 5; more costs little and converges further for
/// strong distortion.
const UNDISTORT_MAX_ITERATIONS: usize = 20;

/// Update size (in normalised units, ~1e-10 px) below which the undistortion has converged.
const UNDISTORT_TOLERANCE: f64 = 1e-13;

/// Camera matrix and distortion `[k1, k2, p1, p2, k3]` (OpenCV order).
///
/// JSON: `{"fx", "fy", "cx", "cy", "distortion"?}`; `distortion` may be omitted (no distortion),
/// or hold 4 numbers (k3 = 0) or 5. It is always written with 5.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "IntrinsicsJson")]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub distortion: [f64; 5],
}

#[derive(Deserialize)]
struct IntrinsicsJson {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    #[serde(default)]
    distortion: Option<Vec<f64>>,
}

impl TryFrom<IntrinsicsJson> for Intrinsics {
    type Error = GeometryError;

    fn try_from(json: IntrinsicsJson) -> Result<Self, Self::Error> {
        let distortion = match json.distortion {
            None => [0.0; 5],
            Some(values) => match values.as_slice() {
                [k1, k2, p1, p2] => [*k1, *k2, *p1, *p2, 0.0],
                [k1, k2, p1, p2, k3] => [*k1, *k2, *p1, *p2, *k3],
                _ => return Err(GeometryError::BadDistortion { got: values }),
            },
        };
        Intrinsics::new(json.fx, json.fy, json.cx, json.cy, distortion)
    }
}

impl Intrinsics {
    pub fn new(
        fx: f64,
        fy: f64,
        cx: f64,
        cy: f64,
        distortion: [f64; 5],
    ) -> Result<Self, GeometryError> {
        let intrinsics = Self {
            fx,
            fy,
            cx,
            cy,
            distortion,
        };
        intrinsics.validate()?;
        Ok(intrinsics)
    }

    /// Checks what `new` checks, for values built as a struct literal.
    pub fn validate(&self) -> Result<(), GeometryError> {
        if !(self.fx.is_finite() && self.fy.is_finite() && self.fx > 0.0 && self.fy > 0.0) {
            return Err(GeometryError::BadFocalLength {
                fx: self.fx,
                fy: self.fy,
            });
        }
        if !(self.cx.is_finite() && self.cy.is_finite()) {
            return Err(GeometryError::BadPrincipalPoint {
                cx: self.cx,
                cy: self.cy,
            });
        }
        if self.distortion.iter().any(|k| !k.is_finite()) {
            return Err(GeometryError::BadDistortion {
                got: self.distortion.to_vec(),
            });
        }
        Ok(())
    }

    pub fn has_distortion(&self) -> bool {
        self.distortion.iter().any(|&k| k != 0.0)
    }

    /// Applies the lens model to ideal normalised coordinates (what `cv2.projectPoints` does
    /// between the perspective division and the camera matrix).
    pub fn distort_normalized(&self, ideal: Vector2<f64>) -> Vector2<f64> {
        let [k1, k2, p1, p2, k3] = self.distortion;
        let (x, y) = (ideal.x, ideal.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let xy2 = 2.0 * x * y;
        Vector2::new(
            x * radial + p1 * xy2 + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + p2 * xy2,
        )
    }

    /// Inverts [`Self::distort_normalized`] by OpenCV's fixed-point iteration
    /// (`undistortPoints`), run until the update is negligible.
    pub fn undistort_normalized(&self, distorted: Vector2<f64>) -> Vector2<f64> {
        if !self.has_distortion() {
            return distorted;
        }
        let [k1, k2, p1, p2, k3] = self.distortion;
        let (x0, y0) = (distorted.x, distorted.y);
        let (mut x, mut y) = (x0, y0);
        for _ in 0..UNDISTORT_MAX_ITERATIONS {
            let r2 = x * x + y * y;
            let inverse_radial = 1.0 / (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)));
            let delta_x = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
            let delta_y = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
            let next_x = (x0 - delta_x) * inverse_radial;
            let next_y = (y0 - delta_y) * inverse_radial;
            let step = (next_x - x).abs().max((next_y - y).abs());
            x = next_x;
            y = next_y;
            if step < UNDISTORT_TOLERANCE {
                break;
            }
        }
        Vector2::new(x, y)
    }

    /// Pixel of ideal (undistorted) normalised coordinates.
    pub fn normalized_to_pixel(&self, ideal: Vector2<f64>) -> Point2<f64> {
        let d = self.distort_normalized(ideal);
        Point2::new(self.fx * d.x + self.cx, self.fy * d.y + self.cy)
    }

    /// Ideal normalised coordinates of a pixel: the direction `(x, y, 1)` it looks along.
    pub fn pixel_to_normalized(&self, pixel: Point2<f64>) -> Vector2<f64> {
        let distorted = Vector2::new((pixel.x - self.cx) / self.fx, (pixel.y - self.cy) / self.fy);
        self.undistort_normalized(distorted)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_distortion(distortion: [f64; 5]) -> Intrinsics {
        Intrinsics::new(500.0, 500.0, 320.0, 240.0, distortion).unwrap()
    }

    #[test]
    fn distortion_of_known_points() {
        // Hand computation of the Brown–Conrady formulas.
        let cases = [
            // k1 = 0.1 at (0.5, 0): r2 = 0.25, radial = 1.025 -> (0.5125, 0).
            ([0.1, 0.0, 0.0, 0.0, 0.0], (0.5, 0.0), (0.5125, 0.0)),
            // k2 = 0.2 at (0, 0.5): r4 = 0.0625, radial = 1.0125 -> (0, 0.50625).
            ([0.0, 0.2, 0.0, 0.0, 0.0], (0.0, 0.5), (0.0, 0.50625)),
            // k3 = 1 at (1, 0): r6 = 1, radial = 2 -> (2, 0).
            ([0.0, 0.0, 0.0, 0.0, 1.0], (1.0, 0.0), (2.0, 0.0)),
            // p1 = 0.01 at (0.2, 0.1): x += 2 p1 x y = 0.0004; y += p1 (r2 + 2 y^2) = 0.0007.
            ([0.0, 0.0, 0.01, 0.0, 0.0], (0.2, 0.1), (0.2004, 0.1007)),
            // p2 = 0.01 at (0.2, 0.1): x += p2 (r2 + 2 x^2) = 0.0013; y += 2 p2 x y = 0.0004.
            ([0.0, 0.0, 0.0, 0.01, 0.0], (0.2, 0.1), (0.2013, 0.1004)),
        ];
        for (distortion, (x, y), (ex, ey)) in cases {
            let d = with_distortion(distortion).distort_normalized(Vector2::new(x, y));
            assert!(
                (d.x - ex).abs() < 1e-12 && (d.y - ey).abs() < 1e-12,
                "{distortion:?}: {d}"
            );
        }
    }

    #[test]
    fn undistortion_inverts_distortion() {
        // Round trip: a moderate barrel lens, points out to the corners of a 640x480 image.
        let lens = with_distortion([-0.28, 0.07, 0.001, -0.0005, 0.0]);
        for &(x, y) in &[(0.0, 0.0), (0.3, -0.2), (-0.6, 0.45), (0.64, 0.48)] {
            let ideal = Vector2::new(x, y);
            let back = lens.undistort_normalized(lens.distort_normalized(ideal));
            assert!((back - ideal).norm() < 1e-9, "({x}, {y}) -> {back}");
        }
    }

    #[test]
    fn pixel_round_trip_without_distortion_is_exact_pinhole() {
        // Hand computation: (u - cx) / fx for the Kinect default.
        let k = KINECT_V1_RGB;
        let n = k.pixel_to_normalized(Point2::new(328.943 + 200.0, 267.481 - 100.0));
        assert!((n.x - 200.0 / 529.215).abs() < 1e-12);
        assert!((n.y + 100.0 / 525.564).abs() < 1e-12);
        let p = k.normalized_to_pixel(n);
        assert!((p.x - 528.943).abs() < 1e-9 && (p.y - 167.481).abs() < 1e-9);
    }

    #[test]
    fn json_accepts_four_or_five_coefficients_and_rejects_others() {
        let none: Intrinsics =
            serde_json::from_str(r#"{"fx":500,"fy":501,"cx":320,"cy":240}"#).unwrap();
        assert_eq!(none.distortion, [0.0; 5]);
        let four: Intrinsics = serde_json::from_str(
            r#"{"fx":500,"fy":501,"cx":320,"cy":240,"distortion":[0.1,0.2,0.3,0.4]}"#,
        )
        .unwrap();
        assert_eq!(four.distortion, [0.1, 0.2, 0.3, 0.4, 0.0]);
        let three = serde_json::from_str::<Intrinsics>(
            r#"{"fx":500,"fy":501,"cx":320,"cy":240,"distortion":[0.1,0.2,0.3]}"#,
        );
        assert!(three.unwrap_err().to_string().contains("4 or 5"));
        let negative = serde_json::from_str::<Intrinsics>(r#"{"fx":-5,"fy":501,"cx":0,"cy":0}"#);
        assert!(negative.unwrap_err().to_string().contains("focal"));
        let written = serde_json::to_value(four).unwrap();
        assert_eq!(written["distortion"].as_array().unwrap().len(), 5);
    }
}
