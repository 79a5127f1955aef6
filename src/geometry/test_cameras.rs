//! Cameras with hand-computable projections, shared by the geometry tests: f = 500 px and the
//! principal point at the centre of a 640x480 image.

use nalgebra::{Point3, Vector3};

use super::{Camera, Intrinsics, Pose};

fn with_pose(pose: Pose) -> Camera {
    let intrinsics = Intrinsics::new(500.0, 500.0, 320.0, 240.0, [0.0; 5]).unwrap();
    Camera::new(640, 480, intrinsics, pose).unwrap()
}

/// 2 m above the origin, looking straight down; image up is world +y.
pub fn overhead() -> Camera {
    with_pose(Pose::looking_at(Point3::new(0.0, 0.0, 2.0), Point3::origin(), Vector3::y()).unwrap())
}

/// 1.5 m above the origin, looking horizontally along +y.
pub fn horizontal() -> Camera {
    with_pose(
        Pose::looking_at(
            Point3::new(0.0, 0.0, 1.5),
            Point3::new(0.0, 1.0, 1.5),
            Vector3::z(),
        )
        .unwrap(),
    )
}
