//! Cameras: an RGB-D sensor's intrinsics and its pose in the site.

use chrono::{DateTime, Utc};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use sqlx::Row;
use utoipa::ToSchema;

use super::error::corrupt_json;
use super::{Store, StoreResult};
use crate::geometry::{self, GeometryError, Intrinsics, Pose};

/// Pinhole intrinsics in pixels with optional Brown-Conrady distortion [k1, k2, p1, p2, k3].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CameraIntrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distortion: Option<[f64; 5]>,
}

/// X_cam = R X_world + t (OpenCV's solvePnP convention); `rotation` is row-major.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WorldToCamera {
    pub rotation: [[f64; 3]; 3],
    pub translation: [f64; 3],
}

// Stored as given; the geometry layer's `geometry::Camera` is built from it by `model`.
/// A calibrated RGB-D camera of a site.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(as = Camera)]
pub struct StoredCamera {
    pub id: i64,
    pub site_id: i64,
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub intrinsics: CameraIntrinsics,
    pub world_to_camera: WorldToCamera,
    /// Metres per depth unit (0.001 for Kinect millimetres).
    pub depth_scale_m: f64,
    pub created_at: DateTime<Utc>,
}

#[derive(Debug, Clone)]
pub struct NewCamera {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub intrinsics: CameraIntrinsics,
    pub world_to_camera: WorldToCamera,
    pub depth_scale_m: f64,
}

/// The geometry layer's camera for a calibration, validated: the model must never see an
/// invalid rotation.
fn camera_model(
    width: u32,
    height: u32,
    intrinsics: &CameraIntrinsics,
    world_to_camera: &WorldToCamera,
) -> Result<geometry::Camera, GeometryError> {
    let i = intrinsics;
    let intrinsics = Intrinsics::new(i.fx, i.fy, i.cx, i.cy, i.distortion.unwrap_or([0.0; 5]))?;
    let r = world_to_camera.rotation;
    let rotation = Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    );
    let pose = Pose::new(rotation, Vector3::from(world_to_camera.translation))?;
    geometry::Camera::new(width, height, intrinsics, pose)
}

impl NewCamera {
    /// The camera model, or what is wrong with the calibration given.
    pub fn model(&self) -> Result<geometry::Camera, GeometryError> {
        camera_model(
            self.width,
            self.height,
            &self.intrinsics,
            &self.world_to_camera,
        )
    }
}

impl StoredCamera {
    /// The camera model (validated again: stored data is trusted, but checked all the same).
    pub fn model(&self) -> Result<geometry::Camera, GeometryError> {
        camera_model(
            self.width,
            self.height,
            &self.intrinsics,
            &self.world_to_camera,
        )
    }
}

const CAMERA_COLUMNS: &str =
    "id, site_id, name, width, height, intrinsics_json, pose_json, depth_scale_m, created_at";

fn camera_from_row(row: &sqlx::sqlite::SqliteRow) -> StoreResult<StoredCamera> {
    Ok(StoredCamera {
        id: row.try_get("id")?,
        site_id: row.try_get("site_id")?,
        name: row.try_get("name")?,
        width: row.try_get::<i64, _>("width")? as u32,
        height: row.try_get::<i64, _>("height")? as u32,
        intrinsics: serde_json::from_str(row.try_get("intrinsics_json")?)
            .map_err(corrupt_json("cameras", "intrinsics_json"))?,
        world_to_camera: serde_json::from_str(row.try_get("pose_json")?)
            .map_err(corrupt_json("cameras", "pose_json"))?,
        depth_scale_m: row.try_get("depth_scale_m")?,
        created_at: row.try_get("created_at")?,
    })
}

impl Store {
    pub async fn create_camera(
        &self,
        site_id: i64,
        camera: &NewCamera,
    ) -> StoreResult<StoredCamera> {
        let row = sqlx::query(&format!(
            "INSERT INTO cameras (site_id, name, width, height, intrinsics_json, pose_json, depth_scale_m, created_at)
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8) RETURNING {CAMERA_COLUMNS}"
        ))
        .bind(site_id)
        .bind(&camera.name)
        .bind(i64::from(camera.width))
        .bind(i64::from(camera.height))
        .bind(serde_json::to_string(&camera.intrinsics).expect("numbers serialise"))
        .bind(serde_json::to_string(&camera.world_to_camera).expect("numbers serialise"))
        .bind(camera.depth_scale_m)
        .bind(Utc::now())
        .fetch_one(&self.pool)
        .await?;
        camera_from_row(&row)
    }

    pub async fn list_cameras(&self, site_id: i64) -> StoreResult<Vec<StoredCamera>> {
        let rows = sqlx::query(&format!(
            "SELECT {CAMERA_COLUMNS} FROM cameras WHERE site_id = $1 ORDER BY id"
        ))
        .bind(site_id)
        .fetch_all(&self.pool)
        .await?;
        rows.iter().map(camera_from_row).collect()
    }

    pub async fn camera(&self, id: i64) -> StoreResult<Option<StoredCamera>> {
        let row = sqlx::query(&format!(
            "SELECT {CAMERA_COLUMNS} FROM cameras WHERE id = $1"
        ))
        .bind(id)
        .fetch_optional(&self.pool)
        .await?;
        row.as_ref().map(camera_from_row).transpose()
    }

    pub async fn delete_camera(&self, id: i64) -> StoreResult<bool> {
        let result = sqlx::query("DELETE FROM cameras WHERE id = $1")
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(result.rows_affected() > 0)
    }
}
