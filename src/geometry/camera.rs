//! A calibrated camera: image size, intrinsics and world-to-camera pose, with projection,
//! back-projection and the floor as the camera sees it.

use nalgebra::{Point2, Point3, Unit, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::error::GeometryError;
use super::intrinsics::{Intrinsics, KINECT_V1_RGB, KINECT_V1_RGB_SIZE};
use super::plane::{Plane, Ray};
use super::pose::Pose;

/// Points closer than this to the camera's image plane (Z_cam below it, including everything
/// behind the camera) do not project: their pixel would be unbounded or mirrored.
pub const NEAR_PLANE_M: f64 = 0.01;

/// JSON: `{"width", "height", "intrinsics": {..}, "world_to_camera": {..}}`, the names of the
/// camera resource in the HTTP API (`openapi.yaml`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CameraJson")]
pub struct Camera {
    pub width: u32,
    pub height: u32,
    pub intrinsics: Intrinsics,
    #[serde(rename = "world_to_camera")]
    pub pose: Pose,
}

#[derive(Deserialize)]
struct CameraJson {
    width: u32,
    height: u32,
    intrinsics: Intrinsics,
    world_to_camera: Pose,
}

impl TryFrom<CameraJson> for Camera {
    type Error = GeometryError;

    fn try_from(json: CameraJson) -> Result<Self, Self::Error> {
        Camera::new(
            json.width,
            json.height,
            json.intrinsics,
            json.world_to_camera,
        )
    }
}

impl Camera {
    pub fn new(
        width: u32,
        height: u32,
        intrinsics: Intrinsics,
        pose: Pose,
    ) -> Result<Self, GeometryError> {
        if width == 0 || height == 0 {
            return Err(GeometryError::BadImageSize { width, height });
        }
        intrinsics.validate()?;
        super::pose::validate_rotation(&pose.rotation)?;
        Ok(Self {
            width,
            height,
            intrinsics,
            pose,
        })
    }

    /// A 640 x 480 Kinect v1 RGB camera ([`KINECT_V1_RGB`]) at `pose`.
    pub fn kinect_v1(pose: Pose) -> Self {
        let (width, height) = KINECT_V1_RGB_SIZE;
        Self {
            width,
            height,
            intrinsics: KINECT_V1_RGB,
            pose,
        }
    }

    /// Pixel of a camera-frame point; `None` closer than [`NEAR_PLANE_M`] or behind. The pixel
    /// may lie outside the image.
    pub fn project_camera(&self, camera: &Point3<f64>) -> Option<Point2<f64>> {
        if camera.z.is_nan() || camera.z < NEAR_PLANE_M {
            return None;
        }
        let ideal = Vector2::new(camera.x / camera.z, camera.y / camera.z);
        Some(self.intrinsics.normalized_to_pixel(ideal))
    }

    /// Pixel of a world point; `None` behind the camera (see [`Self::project_camera`]).
    pub fn project_world(&self, world: &Point3<f64>) -> Option<Point2<f64>> {
        self.project_camera(&self.pose.world_to_camera(world))
    }

    /// The camera-frame point seen at pixel `(u, v)` with depth `z_cam_m` along the optical axis
    /// (the depth map's convention), undistorting the pixel first.
    pub fn unproject(&self, u: f64, v: f64, z_cam_m: f64) -> Point3<f64> {
        let n = self.intrinsics.pixel_to_normalized(Point2::new(u, v));
        Point3::new(n.x * z_cam_m, n.y * z_cam_m, z_cam_m)
    }

    /// Like [`Self::unproject`], in world coordinates.
    pub fn backproject(&self, u: f64, v: f64, z_cam_m: f64) -> Point3<f64> {
        self.pose.camera_to_world(&self.unproject(u, v, z_cam_m))
    }

    /// The ray from the optical centre through pixel `(u, v)`, in camera coordinates.
    pub fn pixel_ray_camera(&self, u: f64, v: f64) -> Ray {
        let n = self.intrinsics.pixel_to_normalized(Point2::new(u, v));
        Ray {
            origin: Point3::origin(),
            direction: Unit::new_normalize(Vector3::new(n.x, n.y, 1.0)),
        }
    }

    /// The ray from the optical centre through pixel `(u, v)`, in world coordinates.
    pub fn pixel_ray_world(&self, u: f64, v: f64) -> Ray {
        let ray = self.pixel_ray_camera(u, v);
        Ray {
            origin: self.pose.camera_centre_world(),
            direction: Unit::new_unchecked(self.pose.camera_dir_to_world(&ray.direction)),
        }
    }

    /// Where the ray through `(u, v)` meets the floor z = 0 (world); `None` when the ray does
    /// not go down to it (at or above the horizon).
    pub fn floor_point(&self, u: f64, v: f64) -> Option<Point3<f64>> {
        self.point_at_height(u, v, 0.0)
    }

    /// Where the ray through `(u, v)` meets the horizontal plane `height_m` above the floor
    /// (world); `None` when the ray never reaches it going forward.
    pub fn point_at_height(&self, u: f64, v: f64, height_m: f64) -> Option<Point3<f64>> {
        let ray = self.pixel_ray_world(u, v);
        let plane = Plane::from_coefficients(0.0, 0.0, 1.0, -height_m)?;
        let hit = plane.intersect(&ray)?;
        Some(Point3::new(hit.x, hit.y, height_m))
    }

    /// The image row where an upright object of `height_m` whose top is seen at `(u, v)` meets
    /// the floor: its top's point at that height, dropped to the floor and projected.
    pub fn foot_row_under_top(&self, u: f64, v: f64, height_m: f64) -> Option<f64> {
        let top = self.point_at_height(u, v, height_m)?;
        self.project_world(&Point3::new(top.x, top.y, 0.0))
            .map(|foot| foot.y)
    }

    /// The world floor z = 0 in camera coordinates, normal pointing up (towards the camera when
    /// the camera is above the floor): its signed distance is the height above the floor.
    pub fn floor_in_camera(&self) -> Plane {
        self.pose.plane_to_camera(&Plane::world_floor())
    }

    /// Height of the optical centre above the floor, metres.
    pub fn height_above_floor_m(&self) -> f64 {
        self.pose.camera_centre_world().z
    }

    /// Whether `pixel` lies on the image (pixel centres at integers, so the image spans
    /// `[-0.5, width - 0.5) x [-0.5, height - 0.5)`).
    pub fn contains_pixel(&self, pixel: &Point2<f64>) -> bool {
        pixel.x >= -0.5
            && pixel.y >= -0.5
            && pixel.x < f64::from(self.width) - 0.5
            && pixel.y < f64::from(self.height) - 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::geometry::test_cameras::{horizontal, overhead};

    #[test]
    fn projection_of_known_points() {
        let camera = overhead();
        // Hand computation: world (0.4, 0.2, 0) is camera (0.4, -0.2, 2):
        // u = 500 * 0.2 + 320 = 420, v = 500 * -0.1 + 240 = 190.
        let cases = [
            (Point3::new(0.0, 0.0, 0.0), Some((320.0, 240.0))),
            (Point3::new(0.4, 0.2, 0.0), Some((420.0, 190.0))),
            // Height 1 m: half the distance, twice the offset: u = 500 * 0.4 + 320 = 520.
            (Point3::new(0.4, 0.0, 1.0), Some((520.0, 240.0))),
            // Above the camera: behind it.
            (Point3::new(0.0, 0.0, 3.0), None),
        ];
        for (world, expected) in cases {
            let got = camera.project_world(&world).map(|p| (p.x, p.y));
            match (got, expected) {
                (Some((u, v)), Some((eu, ev))) => {
                    assert!(
                        (u - eu).abs() < 1e-9 && (v - ev).abs() < 1e-9,
                        "{world}: ({u}, {v})"
                    )
                }
                (None, None) => {}
                _ => panic!("{world}: got {got:?}, expected {expected:?}"),
            }
        }
    }

    #[test]
    fn backprojection_and_floor_ray_invert_projection() {
        let pose = Pose::looking_at(
            Point3::new(-0.5, 1.2, 1.5),
            Point3::new(2.4, 1.2, 0.0),
            Vector3::z(),
        )
        .unwrap();
        for distortion in [[0.0; 5], [0.12, -0.25, 0.001, -0.002, 0.05]] {
            let intrinsics = Intrinsics {
                distortion,
                ..KINECT_V1_RGB
            };
            let camera = Camera::new(640, 480, intrinsics, pose).unwrap();
            for world in [Point3::new(2.0, 0.8, 0.0), Point3::new(1.0, 1.9, 0.7)] {
                let pixel = camera.project_world(&world).unwrap();
                let z = camera.pose.world_to_camera(&world).z;
                let back = camera.backproject(pixel.x, pixel.y, z);
                assert!(
                    (back - world).norm() < 1e-9,
                    "{distortion:?} {world}: {back}"
                );
            }
            let floor = Point3::new(3.1, 0.4, 0.0);
            let pixel = camera.project_world(&floor).unwrap();
            let hit = camera.floor_point(pixel.x, pixel.y).unwrap();
            assert!((hit - floor).norm() < 1e-9, "{hit}");
        }
    }

    #[test]
    fn floor_point_of_a_horizontal_camera() {
        let camera = horizontal();
        // Hand computation: v = 400 looks down by 160 / 500 = 0.32 per metre ahead, so it meets
        // the floor 1.5 / 0.32 = 4.6875 m ahead.
        let hit = camera.floor_point(320.0, 400.0).unwrap();
        assert!((hit - Point3::new(0.0, 4.6875, 0.0)).norm() < 1e-9, "{hit}");
        // Above the horizon (v < cy) and on it, the ray never meets the floor.
        assert!(camera.floor_point(320.0, 100.0).is_none());
        assert!(camera.floor_point(320.0, 240.0).is_none());
    }

    #[test]
    fn the_foot_under_a_top_is_where_that_object_stands() {
        let camera = horizontal();
        // A 1 m object 5 m ahead: its top 0.5 m below the eye is seen at v = 240 + 500 * 0.5
        // / 5 = 290, its foot 1.5 m below at v = 240 + 500 * 1.5 / 5 = 390.
        let top = camera.point_at_height(320.0, 290.0, 1.0).unwrap();
        assert!((top - Point3::new(0.0, 5.0, 1.0)).norm() < 1e-9, "{top}");
        let foot = camera.foot_row_under_top(320.0, 290.0, 1.0).unwrap();
        assert!((foot - 390.0).abs() < 1e-9, "{foot}");
        // A top seen above the horizon lies on no plane below the eye ahead.
        assert!(camera.point_at_height(320.0, 200.0, 1.0).is_none());
    }

    #[test]
    fn floor_plane_in_camera_gives_height() {
        let camera = overhead();
        let floor = camera.floor_in_camera();
        // The camera's own centre is 2 m above the floor; a camera point 0.5 m ahead is 1.5 m.
        assert!((floor.signed_distance(&Point3::origin()) - 2.0).abs() < 1e-12);
        assert!((floor.signed_distance(&Point3::new(0.3, 0.1, 0.5)) - 1.5).abs() < 1e-12);
        assert!((camera.height_above_floor_m() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn json_uses_api_names() {
        let camera = overhead();
        let json = serde_json::to_value(camera).unwrap();
        assert!(json.get("world_to_camera").is_some());
        let back: Camera = serde_json::from_value(json).unwrap();
        assert!((back.pose.rotation - camera.pose.rotation).amax() < 1e-15);
        let zero = serde_json::json!({
            "width": 0, "height": 480,
            "intrinsics": {"fx": 1.0, "fy": 1.0, "cx": 0.0, "cy": 0.0},
            "world_to_camera": {"rotation": [[1,0,0],[0,1,0],[0,0,1]], "translation": [0,0,0]}
        });
        assert!(serde_json::from_value::<Camera>(zero).is_err());
    }
}
