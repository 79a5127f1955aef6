//! Survey captures: a tag held still at a reference point while its readings are averaged.

use chrono::{DateTime, Utc};
use serde::Serialize;
use utoipa::ToSchema;

use super::backend::on_pool;
use super::text::decode_text;
use super::{Store, StoreResult, time};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CaptureStatus {
    Recording,
    Done,
    Failed,
}

impl CaptureStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Recording => "recording",
            Self::Done => "done",
            Self::Failed => "failed",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Capture {
    pub id: i64,
    pub site_id: i64,
    pub epc: String,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub survey: String,
    pub duration_ms: i64,
    pub status: CaptureStatus,
    pub reads: i64,
    pub fingerprint_id: Option<i64>,
    /// Why a capture failed, in words.
    pub error: Option<String>,
    pub started_at: DateTime<Utc>,
}

#[derive(Debug, Clone)]
pub struct NewCapture {
    pub epc: String,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub survey: String,
    pub duration_ms: i64,
}

#[derive(sqlx::FromRow)]
struct CaptureRow {
    id: i64,
    site_id: i64,
    epc: String,
    x: f64,
    y: f64,
    z: f64,
    survey: String,
    duration_ms: i64,
    status: String,
    reads: i64,
    fingerprint_id: Option<i64>,
    error: Option<String>,
    started_at: DateTime<Utc>,
}

impl TryFrom<CaptureRow> for Capture {
    type Error = super::StoreError;

    fn try_from(row: CaptureRow) -> StoreResult<Self> {
        Ok(Capture {
            id: row.id,
            site_id: row.site_id,
            epc: row.epc,
            x: row.x,
            y: row.y,
            z: row.z,
            survey: row.survey,
            duration_ms: row.duration_ms,
            status: decode_text("captures", "status", row.status)?,
            reads: row.reads,
            fingerprint_id: row.fingerprint_id,
            error: row.error,
            started_at: row.started_at,
        })
    }
}

const CAPTURE_COLUMNS: &str = "id, site_id, epc, x, y, z, survey, duration_ms, status, reads, fingerprint_id, error, started_at";

impl Store {
    pub async fn create_capture(&self, site_id: i64, capture: &NewCapture) -> StoreResult<Capture> {
        let sql = format!(
            "INSERT INTO captures (site_id, epc, x, y, z, survey, duration_ms, status, started_at)
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9) RETURNING {CAPTURE_COLUMNS}"
        );
        let row = on_pool!(self, |pool| sqlx::query_as::<_, CaptureRow>(&sql)
            .bind(site_id)
            .bind(&capture.epc)
            .bind(capture.x)
            .bind(capture.y)
            .bind(capture.z)
            .bind(&capture.survey)
            .bind(capture.duration_ms)
            .bind(CaptureStatus::Recording)
            .bind(time::now())
            .fetch_one(pool)
            .await?);
        row.try_into()
    }

    pub async fn capture(&self, site_id: i64, id: i64) -> StoreResult<Option<Capture>> {
        let sql = format!("SELECT {CAPTURE_COLUMNS} FROM captures WHERE site_id = $1 AND id = $2");
        on_pool!(self, |pool| sqlx::query_as::<_, CaptureRow>(&sql)
            .bind(site_id)
            .bind(id)
            .fetch_optional(pool)
            .await?)
        .map(Capture::try_from)
        .transpose()
    }

    /// Records how a capture ended.
    pub async fn finish_capture(
        &self,
        id: i64,
        status: CaptureStatus,
        reads: i64,
        fingerprint_id: Option<i64>,
        error: Option<&str>,
    ) -> StoreResult<()> {
        on_pool!(self, |pool| {
            sqlx::query(
                "UPDATE captures SET status = $2, reads = $3, fingerprint_id = $4, error = $5 WHERE id = $1",
            )
            .bind(id)
            .bind(status)
            .bind(reads)
            .bind(fingerprint_id)
            .bind(error)
            .execute(pool)
            .await?;
        });
        Ok(())
    }

    /// Captures still recording, oldest first: the ones a stopped process may have left.
    pub async fn recording_captures(&self) -> StoreResult<Vec<Capture>> {
        let sql = format!("SELECT {CAPTURE_COLUMNS} FROM captures WHERE status = $1 ORDER BY id");
        on_pool!(self, |pool| sqlx::query_as::<_, CaptureRow>(&sql)
            .bind(CaptureStatus::Recording)
            .fetch_all(pool)
            .await?)
        .into_iter()
        .map(Capture::try_from)
        .collect()
    }
}
