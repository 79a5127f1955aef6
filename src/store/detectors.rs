//! Detector training samples and trained models, versioned per object.

use chrono::Utc;
use serde::{Deserialize, Serialize};
use sqlx::{Row, SqliteConnection};
use utoipa::ToSchema;

use super::text::decode_text;
use super::{Store, StoreResult};

/// What a training image shows: the object from the front or the side, or not the object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SampleLabel {
    Frontal,
    Side,
    Negative,
}

impl SampleLabel {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Frontal => "frontal",
            Self::Side => "side",
            Self::Negative => "negative",
        }
    }
}

/// Where a training image came from: uploaded, or cut from a live frame (drawn by an operator,
/// an accepted proposal, or a whole frame in which the object's tag was heard out of view).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleOrigin {
    Upload,
    Drawn,
    Proposal,
    HeardElsewhere,
}

impl SampleOrigin {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Upload => "upload",
            Self::Drawn => "drawn",
            Self::Proposal => "proposal",
            Self::HeardElsewhere => "heard_elsewhere",
        }
    }
}

/// One uploaded training image.
#[derive(Debug, Clone)]
pub struct Sample {
    pub label: SampleLabel,
    pub image: Vec<u8>,
}

/// Sample counts of an object per label, and how many of them came from live frames.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, ToSchema)]
pub struct SampleCounts {
    pub frontal: i64,
    pub side: i64,
    pub negative: i64,
    pub from_frames: FrameSampleCounts,
}

/// Samples cut from live frames, by how (each is also counted under its label).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, ToSchema)]
pub struct FrameSampleCounts {
    /// Boxes an operator drew on a frame.
    pub drawn: i64,
    /// RFID-assisted proposals an operator accepted.
    pub proposal: i64,
    /// Whole frames taken as negatives while the object's tag was heard out of the camera's view.
    pub heard_elsewhere: i64,
}

/// A trained detector version as stored: the model and its summary are JSON documents of the
/// detector service.
#[derive(Debug, Clone)]
pub struct StoredDetector {
    pub version: i64,
    pub model_json: String,
    pub summary_json: String,
}

/// Inserts the object's next detector version on `conn` (the pool's, or an import's
/// transaction) and returns its version number.
pub(super) async fn insert_detector(
    conn: &mut SqliteConnection,
    object_id: i64,
    model_json: &str,
    summary_json: &str,
) -> StoreResult<i64> {
    Ok(sqlx::query_scalar(
        "INSERT INTO detectors (object_id, version, model_json, summary_json, created_at)
         VALUES ($1, (SELECT COALESCE(MAX(version), 0) + 1 FROM detectors WHERE object_id = $1), $2, $3, $4)
         RETURNING version",
    )
    .bind(object_id)
    .bind(model_json)
    .bind(summary_json)
    .bind(Utc::now())
    .fetch_one(conn)
    .await?)
}

impl Store {
    /// Stores the samples, all of one origin, in one transaction; `(label, width, height,
    /// encoded image)`.
    pub async fn add_samples(
        &self,
        object_id: i64,
        origin: SampleOrigin,
        samples: &[(SampleLabel, u32, u32, Vec<u8>)],
    ) -> StoreResult<()> {
        let mut tx = self.pool.begin().await?;
        let now = Utc::now();
        for (label, width, height, image) in samples {
            sqlx::query(
                "INSERT INTO detector_samples (object_id, label, width, height, image, created_at, origin)
                 VALUES ($1, $2, $3, $4, $5, $6, $7)",
            )
            .bind(object_id)
            .bind(*label)
            .bind(i64::from(*width))
            .bind(i64::from(*height))
            .bind(image)
            .bind(now)
            .bind(origin)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(())
    }

    pub async fn sample_counts(&self, object_id: i64) -> StoreResult<SampleCounts> {
        let rows = sqlx::query(
            "SELECT label, origin, COUNT(*) AS n FROM detector_samples WHERE object_id = $1
             GROUP BY label, origin",
        )
        .bind(object_id)
        .fetch_all(&self.pool)
        .await?;
        let mut counts = SampleCounts::default();
        for row in rows {
            let n: i64 = row.try_get("n")?;
            match decode_text("detector_samples", "label", row.try_get("label")?)? {
                SampleLabel::Frontal => counts.frontal += n,
                SampleLabel::Side => counts.side += n,
                SampleLabel::Negative => counts.negative += n,
            }
            let from_frames = &mut counts.from_frames;
            match decode_text("detector_samples", "origin", row.try_get("origin")?)? {
                SampleOrigin::Upload => {}
                SampleOrigin::Drawn => from_frames.drawn += n,
                SampleOrigin::Proposal => from_frames.proposal += n,
                SampleOrigin::HeardElsewhere => from_frames.heard_elsewhere += n,
            }
        }
        Ok(counts)
    }

    pub async fn samples(&self, object_id: i64) -> StoreResult<Vec<Sample>> {
        let rows = sqlx::query(
            "SELECT label, image FROM detector_samples WHERE object_id = $1 ORDER BY id",
        )
        .bind(object_id)
        .fetch_all(&self.pool)
        .await?;
        rows.iter()
            .map(|row| {
                Ok(Sample {
                    label: decode_text("detector_samples", "label", row.try_get("label")?)?,
                    image: row.try_get("image")?,
                })
            })
            .collect()
    }

    /// Stores a new version of the object's detector and returns its version number.
    pub async fn save_detector(
        &self,
        object_id: i64,
        model_json: &str,
        summary_json: &str,
    ) -> StoreResult<i64> {
        insert_detector(
            &mut *self.pool.acquire().await?,
            object_id,
            model_json,
            summary_json,
        )
        .await
    }
    /// The newest detector of the object.
    pub async fn latest_detector(&self, object_id: i64) -> StoreResult<Option<StoredDetector>> {
        let row = sqlx::query(
            "SELECT version, model_json, summary_json FROM detectors
             WHERE object_id = $1 ORDER BY version DESC LIMIT 1",
        )
        .bind(object_id)
        .fetch_optional(&self.pool)
        .await?;
        row.map(|row| {
            Ok(StoredDetector {
                version: row.try_get("version")?,
                model_json: row.try_get("model_json")?,
                summary_json: row.try_get("summary_json")?,
            })
        })
        .transpose()
    }
}
