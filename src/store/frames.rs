//! Processed frames: the pipeline's result per uploaded frame, kept for GET.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use sqlx::Row;

use super::text::decode_text;
use super::{Store, StoreResult};
use crate::fusion::pipeline::Mode;

/// Results kept per camera; older frames are pruned as new ones arrive.
const FRAMES_KEPT_PER_CAMERA: i64 = 1000;
/// Pruning runs once every this many frames, not on every insert.
const PRUNE_EVERY_FRAMES: i64 = 100;

/// Where a frame is in the pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrameStatus {
    Queued,
    Done,
    Failed,
}

impl FrameStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Queued => "queued",
            Self::Done => "done",
            Self::Failed => "failed",
        }
    }
}

/// An accepted frame as stored: its result once processed.
#[derive(Debug, Clone)]
pub struct StoredFrame {
    pub mode: Mode,
    pub status: FrameStatus,
    pub captured_at: DateTime<Utc>,
    pub result_json: Option<String>,
}

impl Store {
    /// Records an accepted frame before it is processed; returns its id.
    pub async fn create_frame(
        &self,
        camera_id: i64,
        mode: Mode,
        captured_at: DateTime<Utc>,
    ) -> StoreResult<i64> {
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO frames (camera_id, mode, status, captured_at) VALUES ($1, $2, $3, $4) RETURNING id",
        )
        .bind(camera_id)
        .bind(mode)
        .bind(FrameStatus::Queued)
        .bind(captured_at)
        .fetch_one(&self.pool)
        .await?;
        if id % PRUNE_EVERY_FRAMES == 0 {
            sqlx::query("DELETE FROM frames WHERE camera_id = $1 AND id <= $2")
                .bind(camera_id)
                .bind(id - FRAMES_KEPT_PER_CAMERA)
                .execute(&self.pool)
                .await?;
        }
        Ok(id)
    }

    pub async fn finish_frame(
        &self,
        id: i64,
        status: FrameStatus,
        result_json: &str,
    ) -> StoreResult<()> {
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
            "SELECT mode, status, captured_at, result_json FROM frames WHERE camera_id = $1 AND id = $2",
        )
        .bind(camera_id)
        .bind(id)
        .fetch_optional(&self.pool)
        .await?;
        row.map(|row| {
            Ok(StoredFrame {
                mode: decode_text("frames", "mode", row.try_get("mode")?)?,
                status: decode_text("frames", "status", row.try_get("status")?)?,
                captured_at: row.try_get("captured_at")?,
                result_json: row.try_get("result_json")?,
            })
        })
        .transpose()
    }

    /// The result of the camera's newest processed frame (done or failed), for a page that
    /// opens between frames; None before any.
    pub async fn latest_finished_frame(&self, camera_id: i64) -> StoreResult<Option<String>> {
        Ok(sqlx::query_scalar(
            "SELECT result_json FROM frames WHERE camera_id = $1 AND result_json IS NOT NULL ORDER BY id DESC LIMIT 1",
        )
        .bind(camera_id)
        .fetch_optional(&self.pool)
        .await?)
    }
}
