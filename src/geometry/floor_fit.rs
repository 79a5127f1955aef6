//! The floor plane estimated from a depth map by RANSAC, for cameras whose extrinsics are not
//! known (or to check them): the camera-frame counterpart of `Camera::floor_in_camera`.

use nalgebra::{Matrix3, Point3, SymmetricEigen, Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use super::depth_view::{DepthView, kinect_v1_depth_sigma_m};
use super::plane::Plane;
use super::rect::PixelRect;
use super::unprojection::UnprojectionTable;

/// RANSAC settings. The inlier band at depth Z is
/// `inlier_base_m + inlier_sigmas * sigma_z(Z)` with the Kinect v1 noise model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorFitParams {
    /// Upper bound on hypotheses; fewer are drawn once `confidence` is reached.
    pub max_iterations: usize,
    /// Probability of having drawn at least one all-inlier sample before stopping early.
    pub confidence: f64,
    pub inlier_base_m: f64,
    pub inlier_sigmas: f64,
    /// Use every `stride`-th pixel in both directions.
    pub stride: u32,
    pub seed: u64,
    /// Expected floor normal ("up") in camera coordinates and the largest angle from it, to
    /// keep RANSAC from choosing a wall. For a roughly level camera, up is `(0, -1, 0)`.
    pub expected_up: Option<Vector3<f64>>,
    pub max_tilt_rad: f64,
    /// Only pixels in this region, e.g. the lower part of the image.
    pub region: Option<PixelRect>,
}

impl Default for FloorFitParams {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            confidence: 0.999,
            inlier_base_m: 0.01,
            inlier_sigmas: 2.0,
            stride: 4,
            seed: 0x7a65_6f5e_17e5_1c47,
            expected_up: Some(Vector3::new(0.0, -1.0, 0.0)),
            max_tilt_rad: 50f64.to_radians(),
            region: None,
        }
    }
}

/// A fitted floor: `plane` in camera coordinates with its normal towards the camera (so the
/// signed distance is the height above the floor), and the share of sampled points on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorFit {
    pub plane: Plane,
    pub inlier_ratio: f64,
    pub inliers: usize,
    pub samples: usize,
}

/// Fewest points worth fitting.
const MIN_POINTS: usize = 30;

/// RANSAC over the depth map's valid pixels (every `stride`-th), least-squares refined.
pub fn fit_floor_plane(
    depth: &DepthView,
    unprojection: &UnprojectionTable,
    params: &FloorFitParams,
) -> Option<FloorFit> {
    let full = PixelRect::new(0, 0, depth.width() as i32, depth.height() as i32);
    let region = params.region.map_or(full, |r| r.intersect(&full));
    let stride = params.stride.max(1) as usize;
    let mut points = Vec::new();
    for v in (region.y..region.bottom()).step_by(stride) {
        for u in (region.x..region.right()).step_by(stride) {
            if let Some(z) = depth.depth_m(u as u32, v as u32) {
                points.push(unprojection.camera_point(u as u32, v as u32, z));
            }
        }
    }
    fit_plane_ransac(&points, params)
}

/// RANSAC plane fit over camera-frame points (depth along z, used for the noise band).
pub fn fit_plane_ransac(points: &[Point3<f64>], params: &FloorFitParams) -> Option<FloorFit> {
    if points.len() < MIN_POINTS {
        return None;
    }
    let bands: Vec<f64> = points
        .iter()
        .map(|p| params.inlier_base_m + params.inlier_sigmas * kinect_v1_depth_sigma_m(p.z))
        .collect();
    let count_inliers = |plane: &Plane| {
        points
            .iter()
            .zip(&bands)
            .filter(|(p, band)| plane.signed_distance(p).abs() <= **band)
            .count()
    };
    let up = params.expected_up.and_then(|u| Unit::try_new(u, 1e-12));
    let min_cos_tilt = params.max_tilt_rad.cos();

    let mut rng = Pcg64::seed_from_u64(params.seed);
    let mut best: Option<(Plane, usize)> = None;
    let mut needed = params.max_iterations;
    let mut iteration = 0;
    while iteration < needed.min(params.max_iterations) {
        iteration += 1;
        let i = rng.gen_range(0..points.len());
        let j = rng.gen_range(0..points.len());
        let k = rng.gen_range(0..points.len());
        let Some(plane) = Plane::through_points(&points[i], &points[j], &points[k]) else {
            continue;
        };
        if let Some(up) = up {
            if plane.normal.dot(&up).abs() < min_cos_tilt {
                continue;
            }
        }
        let inliers = count_inliers(&plane);
        if best.is_none_or(|(_, n)| inliers > n) {
            best = Some((plane, inliers));
            needed = iterations_for_confidence(
                inliers as f64 / points.len() as f64,
                params.confidence,
                params.max_iterations,
            );
        }
    }
    let (mut plane, mut inliers) = best?;
    // Two rounds of least squares on the inliers, then recount.
    for _ in 0..2 {
        let members: Vec<Point3<f64>> = points
            .iter()
            .zip(&bands)
            .filter(|(p, band)| plane.signed_distance(p).abs() <= **band)
            .map(|(p, _)| *p)
            .collect();
        match least_squares_plane(&members) {
            Some(refined) => {
                let refined_count = count_inliers(&refined);
                if refined_count < inliers {
                    break;
                }
                plane = refined;
                inliers = refined_count;
            }
            None => break,
        }
    }
    if inliers < 3 {
        return None;
    }
    // Normal towards the camera: the optical centre (origin) at positive distance.
    if plane.offset < 0.0 {
        plane = plane.flipped();
    }
    Some(FloorFit {
        plane,
        inlier_ratio: inliers as f64 / points.len() as f64,
        inliers,
        samples: points.len(),
    })
}

/// Standard RANSAC stopping rule: log(1 - p) / log(1 - w^3).
fn iterations_for_confidence(inlier_ratio: f64, confidence: f64, cap: usize) -> usize {
    let all_inliers = inlier_ratio.powi(3);
    if all_inliers >= 1.0 - 1e-12 {
        return 1;
    }
    if all_inliers <= 1e-12 {
        return cap;
    }
    let n = (1.0 - confidence).ln() / (1.0 - all_inliers).ln();
    if n.is_finite() {
        (n.ceil() as usize).clamp(1, cap)
    } else {
        cap
    }
}

/// Total least squares: through the centroid, normal along the covariance's smallest axis.
fn least_squares_plane(points: &[Point3<f64>]) -> Option<Plane> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let centroid = points
        .iter()
        .fold(Vector3::zeros(), |acc, p| acc + p.coords)
        / n;
    let mut covariance = Matrix3::zeros();
    for p in points {
        let d = p.coords - centroid;
        covariance += d * d.transpose();
    }
    let eigen = SymmetricEigen::new(covariance);
    let smallest = eigen.eigenvalues.imin();
    let normal = Unit::try_new(eigen.eigenvectors.column(smallest).into_owned(), 1e-12)?;
    Some(Plane {
        normal,
        offset: -normal.dot(&centroid),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    /// Floor 1.5 m below a camera pitched down by `pitch_deg`, plus a wall and clutter.
    fn synthetic_points(pitch_deg: f64, noise_m: f64) -> (Vec<Point3<f64>>, Plane) {
        let pitch = pitch_deg.to_radians();
        // World up in the coordinates of a camera pitched down by p (y down, z forward) is
        // (0, -cos p, -sin p); the floor 1.5 m below is up . X + 1.5 = 0.
        let up = Vector3::new(0.0, -pitch.cos(), -pitch.sin());
        let floor = Plane {
            normal: Unit::new_normalize(up),
            offset: 1.5,
        };
        let mut rng = Pcg64::seed_from_u64(7);
        let mut points = Vec::new();
        // Floor samples: points on the plane in front of the camera.
        let e1 = Vector3::x();
        let e2 = up.cross(&e1).normalize();
        let foot = -up * 1.5;
        while points.len() < 3000 {
            let a = rng.gen_range(-2.0..2.0);
            let b = rng.gen_range(-5.0..5.0);
            let p = Point3::from(foot + e1 * a + e2 * b + up * rng.gen_range(-noise_m..=noise_m));
            if p.z > 0.8 && p.z < 4.0 {
                points.push(p);
            }
        }
        // A wall facing the camera 3.5 m ahead, and random clutter.
        for _ in 0..1500 {
            points.push(Point3::new(
                rng.gen_range(-2.0..2.0),
                rng.gen_range(-1.5..1.0),
                3.5,
            ));
        }
        for _ in 0..500 {
            points.push(Point3::new(
                rng.gen_range(-2.0..2.0),
                rng.gen_range(-1.5..1.5),
                rng.gen_range(1.0..4.0),
            ));
        }
        (points, floor)
    }

    #[test]
    fn finds_the_floor_among_wall_and_clutter() {
        for pitch in [0.0, 20.0, 35.0] {
            let (points, truth) = synthetic_points(pitch, 0.005);
            let fit = fit_plane_ransac(&points, &FloorFitParams::default()).unwrap();
            assert!(
                fit.plane.angle_to(&truth) < 0.5f64.to_radians(),
                "pitch {pitch}"
            );
            assert!(
                (fit.plane.offset - 1.5).abs() < 0.01,
                "pitch {pitch}: {}",
                fit.plane.offset
            );
            // 3000 floor points of 5000; clutter adds a few stray inliers.
            assert!(
                (0.59..0.64).contains(&fit.inlier_ratio),
                "{}",
                fit.inlier_ratio
            );
        }
    }

    #[test]
    fn deterministic_for_a_seed() {
        let (points, _) = synthetic_points(25.0, 0.01);
        let params = FloorFitParams::default();
        let a = fit_plane_ransac(&points, &params).unwrap();
        let b = fit_plane_ransac(&points, &params).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn too_few_points_or_no_plane_near_the_prior() {
        assert!(fit_plane_ransac(&[Point3::origin(); 5], &FloorFitParams::default()).is_none());
        // Only the wall (normal along z) and a prior that forbids it.
        let wall: Vec<_> = (0..200)
            .map(|i| Point3::new(f64::from(i % 20) * 0.1, f64::from(i / 20) * 0.1, 3.0))
            .collect();
        assert!(fit_plane_ransac(&wall, &FloorFitParams::default()).is_none());
        let unconstrained = FloorFitParams {
            expected_up: None,
            ..FloorFitParams::default()
        };
        let fit = fit_plane_ransac(&wall, &unconstrained).unwrap();
        assert!((fit.plane.offset - 3.0).abs() < 1e-9 && fit.inlier_ratio == 1.0);
    }
}
