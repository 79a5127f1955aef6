//! Processed frames: the pipeline's result per uploaded frame, kept for GET.

use chrono::{DateTime, Utc};
use sqlx::Row;

use super::{Store, StoreResult};

/// Results kept per camera; older frames are pruned as new ones arrive.
pub const FRAMES_KEPT_PER_CAMERA: i64 = 1000;

#[derive(Debug, Clone)]
pub struct StoredFrame {
    pub id: i64,
    pub camera_id: i64,
    pub mode: String,
    pub status: String,
    pub captured_at: DateTime<Utc>,
    pub result_json: Option<String>,
}

impl Store {
    /// Records an accepted frame before it is processed; returns its id.
    pub async fn create_frame(
        &self,
        camera_id: i64,
        mode: &str,
        captured_at: DateTime<Utc>,
    ) -> StoreResult<i64> {
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO frames (camera_id, mode, status, captured_at) VALUES ($1, $2, 'queued', $3) RETURNING id",
        )
        .bind(camera_id)
        .bind(mode)
        .bind(captured_at)
        .fetch_one(&self.pool)
        .await?;
        if id % 100 == 0 {
            sqlx::query("DELETE FROM frames WHERE camera_id = $1 AND id <= $2")
                .bind(camera_id)
                .bind(id - FRAMES_KEPT_PER_CAMERA)
                .execute(&self.pool)
                .await?;
        }
        Ok(id)
    }

    pub async fn finish_frame(&self, id: i64, status: &str, result_json: &str) -> StoreResult<()> {
        sqlx::query("UPDATE frames SET status = $2, result_json = $3 WHERE id = $1")
            .bind(id)
            .bind(status)
            .bind(result_json)
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    pub async fn frame(&self, camera_id: i64, id: i64) -> StoreResult<Option<StoredFrame>> {
        let row = sqlx::query(
            "SELECT id, camera_id, mode, status, captured_at, result_json FROM frames WHERE camera_id = $1 AND id = $2",
        )
        .bind(camera_id)
        .bind(id)
        .fetch_optional(&self.pool)
        .await?;
        row.map(|row| {
            Ok(StoredFrame {
                id: row.try_get("id")?,
                camera_id: row.try_get("camera_id")?,
                mode: row.try_get("mode")?,
                status: row.try_get("status")?,
                captured_at: row.try_get("captured_at")?,
                result_json: row.try_get("result_json")?,
            })
        })
        .transpose()
    }
}
