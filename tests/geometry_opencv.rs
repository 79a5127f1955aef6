//! The camera model against OpenCV 4.14 (cv2.Rodrigues, cv2.projectPoints,
//! cv2.undistortPointsIter); fixture from tests/fixtures/geometry/generate.py.

use nalgebra::{Point2, Point3, Vector3};
use serde::Deserialize;
use tagsight::geometry::{Camera, Intrinsics, Pose};

#[derive(Deserialize)]
struct Fixture {
    opencv: String,
    cameras: Vec<CameraCase>,
}

#[derive(Deserialize)]
struct CameraCase {
    name: String,
    intrinsics: Intrinsics,
    rvec: [f64; 3],
    tvec: [f64; 3],
    rotation: [[f64; 3]; 3],
    world_points: Vec<[f64; 3]>,
    projected_pixels: Vec<[f64; 2]>,
    query_pixels: Vec<[f64; 2]>,
    undistorted_normalized: Vec<[f64; 2]>,
}

fn fixture() -> Fixture {
    let text = include_str!("fixtures/geometry/opencv_projection.json");
    serde_json::from_str(text).expect("fixture parses")
}

fn camera_of(case: &CameraCase) -> Camera {
    let pose = Pose::from_rodrigues(Vector3::from(case.rvec), Vector3::from(case.tvec)).unwrap();
    Camera::new(640, 480, case.intrinsics, pose).unwrap()
}

#[test]
fn rodrigues_matches_opencv() {
    let fixture = fixture();
    assert_eq!(fixture.opencv, "4.14.0.94");
    for case in &fixture.cameras {
        let camera = camera_of(case);
        for (i, row) in case.rotation.iter().enumerate() {
            for (j, &value) in row.iter().enumerate() {
                assert!(
                    (camera.pose.rotation[(i, j)] - value).abs() < 1e-12,
                    "{}: R[{i}][{j}]",
                    case.name
                );
            }
        }
    }
}

#[test]
fn project_points_matches_opencv() {
    for case in &fixture().cameras {
        let camera = camera_of(case);
        for (world, expected) in case.world_points.iter().zip(&case.projected_pixels) {
            let pixel = camera.project_world(&Point3::from(*world)).unwrap();
            let error = (pixel - Point2::from(*expected)).norm();
            assert!(
                error < 1e-9,
                "{}: {world:?} -> {pixel} vs {expected:?}",
                case.name
            );
        }
    }
}

#[test]
fn undistort_points_matches_opencv() {
    for case in &fixture().cameras {
        for (pixel, expected) in case.query_pixels.iter().zip(&case.undistorted_normalized) {
            let n = case.intrinsics.pixel_to_normalized(Point2::from(*pixel));
            // In pixels: the difference scaled by the focal length.
            let error_px = ((n.x - expected[0]) * case.intrinsics.fx)
                .hypot((n.y - expected[1]) * case.intrinsics.fy);
            assert!(
                error_px < 1e-6,
                "{}: {pixel:?} off by {error_px} px",
                case.name
            );
        }
    }
}

#[test]
fn backprojection_round_trips_opencv_pixels() {
    for case in &fixture().cameras {
        let camera = camera_of(case);
        for (world, pixel) in case.world_points.iter().zip(&case.projected_pixels) {
            let world = Point3::from(*world);
            let z = camera.pose.world_to_camera(&world).z;
            let back = camera.backproject(pixel[0], pixel[1], z);
            assert!(
                (back - world).norm() < 1e-6,
                "{}: {world} -> {back}",
                case.name
            );
        }
    }
}
