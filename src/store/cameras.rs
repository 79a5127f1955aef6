//! Cameras: an RGB-D sensor's intrinsics and its pose in the site.

use chrono::{DateTime, Utc};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::backend::{Tx, on_pool, on_tx};
use super::error::corrupt_json;
use super::{Store, StoreResult, time};
use crate::geometry::{self, GeometryError, Intrinsics, Pose};

/// Pinhole intrinsics in pixels with optional Brown-Conrady distortion [k1, k2, p1, p2, k3].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CameraIntrinsics {
    #[schema(exclusive_minimum = 0.0)]
    pub fx: f64,
    #[schema(exclusive_minimum = 0.0)]
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// [k1, k2, p1, p2, k3].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Vec<f64>>, min_items = 5, max_items = 5)]
    pub distortion: Option<[f64; 5]>,
}

/// Three numbers: a row of a rotation, or a translation (for the schema).
pub struct Triple;

impl utoipa::PartialSchema for Triple {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, Type};
        ArrayBuilder::new()
            .items(ObjectBuilder::new().schema_type(Type::Number))
            .min_items(Some(3))
            .max_items(Some(3))
            .into()
    }
}

impl ToSchema for Triple {}

/// X_cam = R X_world + t (OpenCV's solvePnP convention); `rotation` is row-major.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WorldToCamera {
    /// Three rows of an orthonormal matrix with determinant +1.
    #[schema(value_type = Vec<Triple>, min_items = 3, max_items = 3)]
    pub rotation: [[f64; 3]; 3],
    #[schema(value_type = Triple)]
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

/// A camera as stored, its calibration still JSON.
#[derive(sqlx::FromRow)]
struct CameraRow {
    id: i64,
    site_id: i64,
    name: String,
    width: i64,
    height: i64,
    intrinsics_json: String,
    pose_json: String,
    depth_scale_m: f64,
    created_at: DateTime<Utc>,
}

impl TryFrom<CameraRow> for StoredCamera {
    type Error = super::StoreError;

    fn try_from(row: CameraRow) -> StoreResult<Self> {
        Ok(StoredCamera {
            id: row.id,
            site_id: row.site_id,
            name: row.name,
            width: row.width as u32,
            height: row.height as u32,
            intrinsics: serde_json::from_str(&row.intrinsics_json)
                .map_err(corrupt_json("cameras", "intrinsics_json"))?,
            world_to_camera: serde_json::from_str(&row.pose_json)
                .map_err(corrupt_json("cameras", "pose_json"))?,
            depth_scale_m: row.depth_scale_m,
            created_at: row.created_at,
        })
    }
}

/// Inserts a camera in `tx` (its own, or an import's).
pub(super) async fn insert_camera(
    tx: &mut Tx,
    site_id: i64,
    camera: &NewCamera,
) -> StoreResult<StoredCamera> {
    let sql = format!(
        "INSERT INTO cameras (site_id, name, width, height, intrinsics_json, pose_json, depth_scale_m, created_at)
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8) RETURNING {CAMERA_COLUMNS}"
    );
    let row = on_tx!(tx, |conn| sqlx::query_as::<_, CameraRow>(&sql)
        .bind(site_id)
        .bind(&camera.name)
        .bind(i64::from(camera.width))
        .bind(i64::from(camera.height))
        .bind(serde_json::to_string(&camera.intrinsics).expect("numbers serialise"))
        .bind(serde_json::to_string(&camera.world_to_camera).expect("numbers serialise"))
        .bind(camera.depth_scale_m)
        .bind(time::now())
        .fetch_one(conn)
        .await?);
    row.try_into()
}

impl Store {
    pub async fn create_camera(
        &self,
        site_id: i64,
        camera: &NewCamera,
    ) -> StoreResult<StoredCamera> {
        let mut tx = self.pool.begin().await?;
        let camera = insert_camera(&mut tx, site_id, camera).await?;
        tx.commit().await?;
        Ok(camera)
    }

    pub async fn list_cameras(&self, site_id: i64) -> StoreResult<Vec<StoredCamera>> {
        let sql = format!("SELECT {CAMERA_COLUMNS} FROM cameras WHERE site_id = $1 ORDER BY id");
        on_pool!(self, |pool| sqlx::query_as::<_, CameraRow>(&sql)
            .bind(site_id)
            .fetch_all(pool)
            .await?)
        .into_iter()
        .map(StoredCamera::try_from)
        .collect()
    }

    pub async fn camera(&self, id: i64) -> StoreResult<Option<StoredCamera>> {
        let sql = format!("SELECT {CAMERA_COLUMNS} FROM cameras WHERE id = $1");
        on_pool!(self, |pool| sqlx::query_as::<_, CameraRow>(&sql)
            .bind(id)
            .fetch_optional(pool)
            .await?)
        .map(StoredCamera::try_from)
        .transpose()
    }

    pub async fn delete_camera(&self, id: i64) -> StoreResult<bool> {
        let deleted = on_pool!(self, |pool| sqlx::query(
            "DELETE FROM cameras WHERE id = $1"
        )
        .bind(id)
        .execute(pool)
        .await?
        .rows_affected());
        Ok(deleted > 0)
    }
}
