//! The latest location of every object, so a restart still answers "where is my X".

use chrono::{DateTime, Utc};
use serde::Serialize;
use utoipa::ToSchema;

use super::{Store, StoreResult};

/// An object's location in world coordinates (metres), with where it came from.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema, sqlx::FromRow)]
pub struct StoredLocation {
    pub object_id: i64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub error_m: f64,
    /// `rfid`, `depth` or `rgb`.
    pub source: String,
    pub timestamp: DateTime<Utc>,
    pub frame_id: Option<i64>,
    pub camera_id: Option<i64>,
}

const LOCATION_COLUMNS: &str =
    "object_id, x, y, z, error_m, source, timestamp, frame_id, camera_id";

impl Store {
    pub async fn save_location(&self, location: &StoredLocation) -> StoreResult<()> {
        sqlx::query(
            "INSERT INTO object_locations (object_id, x, y, z, error_m, source, timestamp, frame_id, camera_id)
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9)
             ON CONFLICT (object_id) DO UPDATE SET x = excluded.x, y = excluded.y, z = excluded.z,
                 error_m = excluded.error_m, source = excluded.source, timestamp = excluded.timestamp,
                 frame_id = excluded.frame_id, camera_id = excluded.camera_id",
        )
        .bind(location.object_id)
        .bind(location.x)
        .bind(location.y)
        .bind(location.z)
        .bind(location.error_m)
        .bind(&location.source)
        .bind(location.timestamp)
        .bind(location.frame_id)
        .bind(location.camera_id)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    pub async fn location(&self, object_id: i64) -> StoreResult<Option<StoredLocation>> {
        Ok(sqlx::query_as::<_, StoredLocation>(&format!(
            "SELECT {LOCATION_COLUMNS} FROM object_locations WHERE object_id = $1"
        ))
        .bind(object_id)
        .fetch_optional(&self.pool)
        .await?)
    }

    pub async fn site_locations(&self, site_id: i64) -> StoreResult<Vec<StoredLocation>> {
        Ok(sqlx::query_as::<_, StoredLocation>(&format!(
            "SELECT {LOCATION_COLUMNS} FROM object_locations
             WHERE object_id IN (SELECT id FROM objects WHERE site_id = $1)"
        ))
        .bind(site_id)
        .fetch_all(&self.pool)
        .await?)
    }
}
