//! Processed frames: the pipeline's result per uploaded frame, kept for GET.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use super::backend::on_pool;
use super::text::decode_text;
use super::{Store, StoreResult, time};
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
        let id: i64 = on_pool!(self, |pool| {
            sqlx::query_scalar(
                "INSERT INTO frames (camera_id, mode, status, captured_at) VALUES ($1, $2, $3, $4) RETURNING id",
            )
            .bind(camera_id)
            .bind(mode)
            .bind(FrameStatus::Queued)
            .bind(time::stored(captured_at))
            .fetch_one(pool)
            .await?
        });
        if id % PRUNE_EVERY_FRAMES == 0 {
            on_pool!(self, |pool| {
                sqlx::query("DELETE FROM frames WHERE camera_id = $1 AND id <= $2")
                    .bind(camera_id)
                    .bind(id - FRAMES_KEPT_PER_CAMERA)
                    .execute(pool)
                    .await?;
            });
        }
        Ok(id)
    }

    pub async fn finish_frame(
        &self,
        id: i64,
        status: FrameStatus,
        result_json: &str,
    ) -> StoreResult<()> {
        on_pool!(self, |pool| {
            sqlx::query("UPDATE frames SET status = $2, result_json = $3 WHERE id = $1")
                .bind(id)
                .bind(status)
                .bind(result_json)
                .execute(pool)
                .await?;
        });
        Ok(())
    }

    pub async fn frame(&self, camera_id: i64, id: i64) -> StoreResult<Option<StoredFrame>> {
        let row: Option<(String, String, DateTime<Utc>, Option<String>)> = on_pool!(self, |pool| {
            sqlx::query_as(
                "SELECT mode, status, captured_at, result_json FROM frames WHERE camera_id = $1 AND id = $2",
            )
            .bind(camera_id)
            .bind(id)
            .fetch_optional(pool)
            .await?
        });
        row.map(|(mode, status, captured_at, result_json)| {
            Ok(StoredFrame {
                mode: decode_text("frames", "mode", mode)?,
                status: decode_text("frames", "status", status)?,
                captured_at,
                result_json,
            })
        })
        .transpose()
    }

    /// The result of the camera's newest processed frame (done or failed), for a page that
    /// opens between frames; None before any.
    pub async fn latest_finished_frame(&self, camera_id: i64) -> StoreResult<Option<String>> {
        Ok(on_pool!(self, |pool| sqlx::query_scalar(
            "SELECT result_json FROM frames WHERE camera_id = $1 AND result_json IS NOT NULL
             ORDER BY id DESC LIMIT 1",
        )
        .bind(camera_id)
        .fetch_optional(pool)
        .await?))
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_backends::{backend_tests, new_site};
    use super::super::{CameraIntrinsics, NewCamera, WorldToCamera};
    use super::*;

    async fn a_camera(store: &Store) -> i64 {
        let site = store.create_site(&new_site("home")).await.unwrap().id;
        let camera = NewCamera {
            name: "cam".into(),
            width: 640,
            height: 480,
            intrinsics: CameraIntrinsics {
                fx: 525.0,
                fy: 525.0,
                cx: 319.5,
                cy: 239.5,
                distortion: Some([0.1, -0.2, 0.001, 0.002, 0.0]),
            },
            world_to_camera: WorldToCamera {
                rotation: [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
                translation: [-2.0, 1.5, 0.5],
            },
            depth_scale_m: 0.001,
        };
        store.create_camera(site, &camera).await.unwrap().id
    }

    fn at(text: &str) -> DateTime<Utc> {
        DateTime::parse_from_rfc3339(text)
            .unwrap()
            .with_timezone(&Utc)
    }

    /// A capture time reads back to the microsecond on both backends, whatever the
    /// precision sent, before 1970 and far ahead too.
    async fn capture_times_read_back_to_the_microsecond(store: &Store) {
        let camera = a_camera(store).await;
        for (sent, read) in [
            (
                "2026-03-04T05:06:07.123456789Z",
                "2026-03-04T05:06:07.123456Z",
            ),
            ("2026-03-04T05:06:07+02:00", "2026-03-04T03:06:07Z"),
            ("1969-07-20T20:17:40.000000999Z", "1969-07-20T20:17:40Z"),
            ("2199-12-31T23:59:59.999999Z", "2199-12-31T23:59:59.999999Z"),
        ] {
            let id = store
                .create_frame(camera, Mode::Rgb, at(sent))
                .await
                .unwrap();
            let frame = store.frame(camera, id).await.unwrap().unwrap();
            assert_eq!(frame.captured_at, at(read), "{sent}");
            assert_eq!(frame.status, FrameStatus::Queued);
            assert_eq!(frame.mode, Mode::Rgb);
            assert_eq!(frame.result_json, None);
        }
    }

    async fn a_finished_frame_keeps_its_result(store: &Store) {
        let camera = a_camera(store).await;
        let id = store
            .create_frame(camera, Mode::Fused, Utc::now())
            .await
            .unwrap();
        let result = r#"{"detections": [], "timings_ms": {"hog": 1.25}, "note": "ünïcode ✓"}"#;
        store
            .finish_frame(id, FrameStatus::Done, result)
            .await
            .unwrap();
        let frame = store.frame(camera, id).await.unwrap().unwrap();
        assert_eq!(frame.status, FrameStatus::Done);
        assert_eq!(frame.result_json.as_deref(), Some(result));
        assert!(store.frame(camera + 1, id).await.unwrap().is_none());
    }

    backend_tests!(
        capture_times_read_back_to_the_microsecond,
        a_finished_frame_keeps_its_result
    );
}
