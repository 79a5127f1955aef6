//! Fingerprints: the mean RSSI per reader measured at a reference point.

use std::collections::BTreeMap;

use chrono::{DateTime, Utc};
use serde::Serialize;
use sqlx::Row;
use utoipa::ToSchema;

use super::error::corrupt_json;
use super::{Store, StoreResult};

/// The survey a fingerprint belongs to unless it names one.
pub const DEFAULT_SURVEY: &str = "default";

/// RSSI per reader name in dBm; `None` = the reader did not hear the tag.
pub type RssiByReader = BTreeMap<String, Option<f64>>;

/// One reference point of a survey.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Fingerprint {
    pub id: i64,
    pub site_id: i64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub survey: String,
    #[schema(value_type = BTreeMap<String, Option<f64>>)]
    pub rssi: RssiByReader,
    #[schema(value_type = Option<BTreeMap<String, Option<f64>>>)]
    pub rssi_std: Option<RssiByReader>,
    pub samples: Option<i64>,
    pub created_at: DateTime<Utc>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct NewFingerprint {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub survey: String,
    pub rssi: RssiByReader,
    pub rssi_std: Option<RssiByReader>,
    pub samples: Option<i64>,
}

const INSERT_FINGERPRINT: &str = "INSERT INTO fingerprints (site_id, x, y, z, survey, rssi_json, rssi_std_json, samples, created_at)
     VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9) RETURNING id";

const FINGERPRINT_COLUMNS: &str =
    "id, site_id, x, y, z, survey, rssi_json, rssi_std_json, samples, created_at";

fn to_json(map: &RssiByReader) -> String {
    serde_json::to_string(map).expect("a map of strings to numbers serialises")
}

fn from_row(row: &sqlx::sqlite::SqliteRow) -> StoreResult<Fingerprint> {
    let parse = |column: &'static str, text: &str| {
        serde_json::from_str::<RssiByReader>(text).map_err(corrupt_json("fingerprints", column))
    };
    let rssi_std: Option<String> = row.try_get("rssi_std_json")?;
    Ok(Fingerprint {
        id: row.try_get("id")?,
        site_id: row.try_get("site_id")?,
        x: row.try_get("x")?,
        y: row.try_get("y")?,
        z: row.try_get("z")?,
        survey: row.try_get("survey")?,
        rssi: parse("rssi_json", row.try_get("rssi_json")?)?,
        rssi_std: rssi_std
            .as_deref()
            .map(|text| parse("rssi_std_json", text))
            .transpose()?,
        samples: row.try_get("samples")?,
        created_at: row.try_get("created_at")?,
    })
}

impl Store {
    /// Inserts all fingerprints in one transaction: all of them land, or none.
    pub async fn insert_fingerprints(
        &self,
        site_id: i64,
        fingerprints: &[NewFingerprint],
    ) -> StoreResult<Vec<Fingerprint>> {
        let mut tx = self.pool.begin().await?;
        let created_at = Utc::now();
        let mut stored = Vec::with_capacity(fingerprints.len());
        for fp in fingerprints {
            let id: i64 = sqlx::query_scalar(INSERT_FINGERPRINT)
                .bind(site_id)
                .bind(fp.x)
                .bind(fp.y)
                .bind(fp.z)
                .bind(&fp.survey)
                .bind(to_json(&fp.rssi))
                .bind(fp.rssi_std.as_ref().map(to_json))
                .bind(fp.samples)
                .bind(created_at)
                .fetch_one(&mut *tx)
                .await?;
            stored.push(Fingerprint {
                id,
                site_id,
                x: fp.x,
                y: fp.y,
                z: fp.z,
                survey: fp.survey.clone(),
                rssi: fp.rssi.clone(),
                rssi_std: fp.rssi_std.clone(),
                samples: fp.samples,
                created_at,
            });
        }
        tx.commit().await?;
        Ok(stored)
    }

    /// The site's fingerprints, optionally of one survey, in insertion order.
    pub async fn list_fingerprints(
        &self,
        site_id: i64,
        survey: Option<&str>,
    ) -> StoreResult<Vec<Fingerprint>> {
        let rows = match survey {
            Some(survey) => {
                sqlx::query(&format!(
                    "SELECT {FINGERPRINT_COLUMNS} FROM fingerprints WHERE site_id = $1 AND survey = $2 ORDER BY id"
                ))
                .bind(site_id)
                .bind(survey)
                .fetch_all(&self.pool)
                .await?
            }
            None => {
                sqlx::query(&format!(
                    "SELECT {FINGERPRINT_COLUMNS} FROM fingerprints WHERE site_id = $1 ORDER BY id"
                ))
                .bind(site_id)
                .fetch_all(&self.pool)
                .await?
            }
        };
        rows.iter().map(from_row).collect()
    }

    pub async fn fingerprint(&self, site_id: i64, id: i64) -> StoreResult<Option<Fingerprint>> {
        let row = sqlx::query(&format!(
            "SELECT {FINGERPRINT_COLUMNS} FROM fingerprints WHERE site_id = $1 AND id = $2"
        ))
        .bind(site_id)
        .bind(id)
        .fetch_optional(&self.pool)
        .await?;
        row.as_ref().map(from_row).transpose()
    }

    pub async fn delete_fingerprint(&self, site_id: i64, id: i64) -> StoreResult<bool> {
        let result = sqlx::query("DELETE FROM fingerprints WHERE site_id = $1 AND id = $2")
            .bind(site_id)
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(result.rows_affected() > 0)
    }
}
