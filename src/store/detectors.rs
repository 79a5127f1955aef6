//! Detector training samples and trained models, versioned per object.

use chrono::Utc;
use serde::{Deserialize, Serialize};
use sqlx::Row;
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

/// One uploaded training image.
#[derive(Debug, Clone)]
pub struct Sample {
    pub label: SampleLabel,
    pub image: Vec<u8>,
}

/// Sample counts of an object per label.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, ToSchema)]
pub struct SampleCounts {
    pub frontal: i64,
    pub side: i64,
    pub negative: i64,
}

/// A trained detector version as stored: the model and its summary are JSON documents of the
/// detector service.
#[derive(Debug, Clone)]
pub struct StoredDetector {
    pub version: i64,
    pub model_json: String,
    pub summary_json: String,
}

impl Store {
    /// Stores the samples in one transaction; `(label, width, height, encoded image)`.
    pub async fn add_samples(
        &self,
        object_id: i64,
        samples: &[(SampleLabel, u32, u32, Vec<u8>)],
    ) -> StoreResult<()> {
        let mut tx = self.pool.begin().await?;
        let now = Utc::now();
        for (label, width, height, image) in samples {
            sqlx::query(
                "INSERT INTO detector_samples (object_id, label, width, height, image, created_at)
                 VALUES ($1, $2, $3, $4, $5, $6)",
            )
            .bind(object_id)
            .bind(*label)
            .bind(i64::from(*width))
            .bind(i64::from(*height))
            .bind(image)
            .bind(now)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(())
    }

    pub async fn sample_counts(&self, object_id: i64) -> StoreResult<SampleCounts> {
        let rows = sqlx::query(
            "SELECT label, COUNT(*) AS n FROM detector_samples WHERE object_id = $1 GROUP BY label",
        )
        .bind(object_id)
        .fetch_all(&self.pool)
        .await?;
        let mut counts = SampleCounts::default();
        for row in rows {
            let n: i64 = row.try_get("n")?;
            match decode_text("detector_samples", "label", row.try_get("label")?)? {
                SampleLabel::Frontal => counts.frontal = n,
                SampleLabel::Side => counts.side = n,
                SampleLabel::Negative => counts.negative = n,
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
        let version: i64 = sqlx::query_scalar(
            "INSERT INTO detectors (object_id, version, model_json, summary_json, created_at)
             VALUES ($1, (SELECT COALESCE(MAX(version), 0) + 1 FROM detectors WHERE object_id = $1), $2, $3, $4)
             RETURNING version",
        )
        .bind(object_id)
        .bind(model_json)
        .bind(summary_json)
        .bind(Utc::now())
        .fetch_one(&self.pool)
        .await?;
        Ok(version)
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
