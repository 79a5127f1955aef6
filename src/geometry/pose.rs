//! The camera's extrinsics: the rigid transform from world coordinates (z up, the floor at
//! z = 0) to OpenCV camera coordinates (x right, y down, z forward).

use nalgebra::{Matrix3, Point3, Rotation3, Unit, Vector3};
use serde::{Deserialize, Serialize};

use super::error::GeometryError;
use super::plane::Plane;

/// How far `R^T R` may stray from the identity, and `det R` from +1, for `R` to count as a
/// rotation. Calibration tools print about 9 significant digits, well inside this.
pub const ROTATION_TOLERANCE: f64 = 1e-6;

/// `X_cam = rotation * X_world + translation` (what `cv2.solvePnP` returns, `R` from `rvec`).
///
/// JSON: `{"rotation": [[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]],
/// "translation": [tx, ty, tz]}`: the rotation as three rows (row-major), metres for the
/// translation. Deserialising validates the rotation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PoseJson", into = "PoseJson")]
pub struct Pose {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

#[derive(Serialize, Deserialize)]
struct PoseJson {
    rotation: [[f64; 3]; 3],
    translation: [f64; 3],
}

impl TryFrom<PoseJson> for Pose {
    type Error = GeometryError;

    fn try_from(json: PoseJson) -> Result<Self, Self::Error> {
        let r = json.rotation;
        let rotation = Matrix3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        );
        Pose::new(rotation, Vector3::from(json.translation))
    }
}

impl From<Pose> for PoseJson {
    fn from(pose: Pose) -> Self {
        let r = pose.rotation;
        PoseJson {
            rotation: [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]),
            translation: pose.translation.into(),
        }
    }
}

/// Checks that `rotation` is orthonormal with determinant +1 (not a reflection), within
/// [`ROTATION_TOLERANCE`].
pub fn validate_rotation(rotation: &Matrix3<f64>) -> Result<(), GeometryError> {
    let orthogonality_error = (rotation.transpose() * rotation - Matrix3::identity()).amax();
    let determinant = rotation.determinant();
    let finite = rotation.iter().all(|v| v.is_finite());
    if !finite
        || orthogonality_error.is_nan()
        || orthogonality_error > ROTATION_TOLERANCE
        || (determinant - 1.0).abs() > ROTATION_TOLERANCE
    {
        return Err(GeometryError::NotARotation {
            orthogonality_error,
            determinant,
            tolerance: ROTATION_TOLERANCE,
        });
    }
    Ok(())
}

impl Pose {
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Result<Self, GeometryError> {
        validate_rotation(&rotation)?;
        if translation.iter().any(|v| !v.is_finite()) {
            return Err(GeometryError::BadTranslation {
                translation: translation.into(),
            });
        }
        Ok(Self {
            rotation,
            translation,
        })
    }

    /// From OpenCV's Rodrigues vector (axis times angle in radians) and translation.
    pub fn from_rodrigues(rvec: Vector3<f64>, tvec: Vector3<f64>) -> Result<Self, GeometryError> {
        Self::new(*Rotation3::from_scaled_axis(rvec).matrix(), tvec)
    }

    /// A camera at `eye` (world) whose optical axis points at `target`, image "up" towards
    /// `world_up`. Returns `None` when the view direction is degenerate (zero or parallel to up).
    pub fn looking_at(
        eye: Point3<f64>,
        target: Point3<f64>,
        world_up: Vector3<f64>,
    ) -> Option<Self> {
        let forward = Unit::try_new(target - eye, 1e-12)?;
        // OpenCV axes: x right, y down, z forward; right = forward x up.
        let right = Unit::try_new(forward.cross(&world_up), 1e-12)?;
        let down = forward.cross(&right);
        let rotation =
            Matrix3::from_rows(&[right.transpose(), down.transpose(), forward.transpose()]);
        let translation = -(rotation * eye.coords);
        Some(Self {
            rotation,
            translation,
        })
    }

    /// A world frame built from the floor as the camera sees it (e.g. a RANSAC fit, normal up):
    /// origin on the floor below the camera, z up, x along the camera's x axis laid on the
    /// floor. `None` when the camera's x axis is perpendicular to the floor.
    pub fn from_camera_floor(floor: &Plane) -> Option<Self> {
        let up = floor.normal.into_inner();
        let x_axis = Unit::try_new(Vector3::x() - up * up.x, 1e-9)?;
        let y_axis = up.cross(&x_axis);
        // Columns: the world axes in camera coordinates.
        let rotation = Matrix3::from_columns(&[x_axis.into_inner(), y_axis, up]);
        let camera_centre_world = Vector3::new(0.0, 0.0, floor.offset);
        Some(Self {
            rotation,
            translation: -(rotation * camera_centre_world),
        })
    }

    /// A world plane in camera coordinates.
    pub fn plane_to_camera(&self, plane: &Plane) -> Plane {
        plane.transformed(&self.rotation, &self.translation)
    }

    pub fn world_to_camera(&self, world: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation * world.coords + self.translation)
    }

    pub fn camera_to_world(&self, camera: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation.transpose() * (camera.coords - self.translation))
    }

    /// A direction (not a point) from camera to world axes.
    pub fn camera_dir_to_world(&self, camera_dir: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.transpose() * camera_dir
    }

    /// The camera's optical centre in world coordinates: `-R^T t`.
    pub fn camera_centre_world(&self) -> Point3<f64> {
        Point3::from(-(self.rotation.transpose() * self.translation))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_validation_table() {
        let identity = Matrix3::identity();
        let mirror = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let scaled = identity * 1.001;
        // Rounded to 7 decimals as a calibration file would print: still a rotation.
        let printed = Matrix3::new(
            0.8660254, -0.5, 0.0, //
            0.5, 0.8660254, 0.0, //
            0.0, 0.0, 1.0,
        );
        let cases: [(&str, Matrix3<f64>, bool); 4] = [
            ("identity", identity, true),
            ("30 degrees about z, 7 decimals (error 7e-9)", printed, true),
            ("reflection: det = -1", mirror, false),
            ("scaled by 1.001: not orthonormal", scaled, false),
        ];
        for (name, r, ok) in cases {
            assert_eq!(validate_rotation(&r).is_ok(), ok, "{name}");
        }
        let err = validate_rotation(&mirror).unwrap_err().to_string();
        assert!(err.contains("det = -1"), "{err}");
    }

    #[test]
    fn looking_at_gives_opencv_axes() {
        // Hand computation: a camera at (0, 0, 1.5) looking along +y (horizontal): camera x is
        // world +x, camera y (down) is world -z, camera z is world +y.
        let pose = Pose::looking_at(
            Point3::new(0.0, 0.0, 1.5),
            Point3::new(0.0, 5.0, 1.5),
            Vector3::z(),
        )
        .unwrap();
        validate_rotation(&pose.rotation).unwrap();
        let p = pose.world_to_camera(&Point3::new(1.0, 2.0, 0.5));
        // Relative to the eye (1, 2, -1): right 1, down 1, forward 2.
        assert!((p - Point3::new(1.0, 1.0, 2.0)).norm() < 1e-12, "{p}");
        assert!((pose.camera_centre_world() - Point3::new(0.0, 0.0, 1.5)).norm() < 1e-12);
        assert!(
            Pose::looking_at(Point3::origin(), Point3::new(0.0, 0.0, 2.0), Vector3::z()).is_none()
        );
    }

    #[test]
    fn world_camera_round_trip() {
        let pose = Pose::from_rodrigues(Vector3::new(0.3, -1.2, 0.5), Vector3::new(0.1, 1.4, 2.0))
            .unwrap();
        let world = Point3::new(1.2, -0.4, 3.3);
        let back = pose.camera_to_world(&pose.world_to_camera(&world));
        assert!((back - world).norm() < 1e-12);
    }

    #[test]
    fn frame_from_the_camera_floor_reproduces_it() {
        // A camera 1.5 m up, pitched 30 degrees down: up in its frame is (0, -cos, -sin).
        let pitch = 30f64.to_radians();
        let floor = Plane::from_coefficients(0.0, -pitch.cos(), -pitch.sin(), 1.5).unwrap();
        let pose = Pose::from_camera_floor(&floor).unwrap();
        validate_rotation(&pose.rotation).unwrap();
        let again = pose.plane_to_camera(&Plane::world_floor());
        assert!((again.normal.into_inner() - floor.normal.into_inner()).norm() < 1e-12);
        assert!((again.offset - 1.5).abs() < 1e-12);
        assert!((pose.camera_centre_world() - Point3::new(0.0, 0.0, 1.5)).norm() < 1e-12);
    }

    #[test]
    fn rodrigues_quarter_turn_about_z() {
        // Hand computation: rvec = (0, 0, pi/2) maps x to y: R = [[0,-1,0],[1,0,0],[0,0,1]].
        let pose = Pose::from_rodrigues(
            Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
            Vector3::zeros(),
        )
        .unwrap();
        let expected = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        assert!((pose.rotation - expected).amax() < 1e-12);
    }

    #[test]
    fn json_is_row_major_and_validated() {
        let json = r#"{"rotation":[[0,-1,0],[1,0,0],[0,0,1]],"translation":[1,2,3]}"#;
        let pose: Pose = serde_json::from_str(json).unwrap();
        // Row 0 is [0, -1, 0]: element (0, 1) is -1.
        assert_eq!(pose.rotation[(0, 1)], -1.0);
        assert_eq!(pose.translation, Vector3::new(1.0, 2.0, 3.0));
        let written = serde_json::to_string(&pose).unwrap();
        assert_eq!(
            written,
            r#"{"rotation":[[0.0,-1.0,0.0],[1.0,0.0,0.0],[0.0,0.0,1.0]],"translation":[1.0,2.0,3.0]}"#
        );
        let bad = r#"{"rotation":[[1,0,0],[0,1,0],[0,0,-1]],"translation":[0,0,0]}"#;
        let err = serde_json::from_str::<Pose>(bad).unwrap_err().to_string();
        assert!(err.contains("not a proper rotation"), "{err}");
    }
}
