//! Fingerprints: the mean RSSI per reader measured at a reference point.

use std::collections::BTreeMap;

use chrono::{DateTime, Utc};
use serde::Serialize;
use utoipa::ToSchema;

use super::backend::{Tx, on_pool, on_tx};
use super::error::corrupt_json;
use super::{Store, StoreResult, time};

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

/// A fingerprint as stored, its maps still JSON.
#[derive(sqlx::FromRow)]
struct FingerprintRow {
    id: i64,
    site_id: i64,
    x: f64,
    y: f64,
    z: f64,
    survey: String,
    rssi_json: String,
    rssi_std_json: Option<String>,
    samples: Option<i64>,
    created_at: DateTime<Utc>,
}

impl TryFrom<FingerprintRow> for Fingerprint {
    type Error = super::StoreError;

    fn try_from(row: FingerprintRow) -> StoreResult<Self> {
        let parse = |column: &'static str, text: &str| {
            serde_json::from_str::<RssiByReader>(text).map_err(corrupt_json("fingerprints", column))
        };
        Ok(Fingerprint {
            id: row.id,
            site_id: row.site_id,
            x: row.x,
            y: row.y,
            z: row.z,
            survey: row.survey,
            rssi: parse("rssi_json", &row.rssi_json)?,
            rssi_std: row
                .rssi_std_json
                .as_deref()
                .map(|text| parse("rssi_std_json", text))
                .transpose()?,
            samples: row.samples,
            created_at: row.created_at,
        })
    }
}

/// Inserts fingerprints in `tx`.
pub(super) async fn insert_all(
    tx: &mut Tx,
    site_id: i64,
    fingerprints: &[NewFingerprint],
) -> StoreResult<Vec<Fingerprint>> {
    let created_at = time::now();
    let mut stored = Vec::with_capacity(fingerprints.len());
    for fp in fingerprints {
        let id: i64 = on_tx!(&mut *tx, |conn| sqlx::query_scalar(INSERT_FINGERPRINT)
            .bind(site_id)
            .bind(fp.x)
            .bind(fp.y)
            .bind(fp.z)
            .bind(&fp.survey)
            .bind(to_json(&fp.rssi))
            .bind(fp.rssi_std.as_ref().map(to_json))
            .bind(fp.samples)
            .bind(created_at)
            .fetch_one(conn)
            .await?);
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
    Ok(stored)
}

impl Store {
    /// Inserts all fingerprints in one transaction: all of them land, or none.
    pub async fn insert_fingerprints(
        &self,
        site_id: i64,
        fingerprints: &[NewFingerprint],
    ) -> StoreResult<Vec<Fingerprint>> {
        let mut tx = self.pool.begin().await?;
        let stored = insert_all(&mut tx, site_id, fingerprints).await?;
        tx.commit().await?;
        Ok(stored)
    }

    /// The site's fingerprints, optionally of one survey, in insertion order.
    pub async fn list_fingerprints(
        &self,
        site_id: i64,
        survey: Option<&str>,
    ) -> StoreResult<Vec<Fingerprint>> {
        let sql = format!(
            "SELECT {FINGERPRINT_COLUMNS} FROM fingerprints
             WHERE site_id = $1 AND ($2 IS NULL OR survey = $2) ORDER BY id"
        );
        on_pool!(self, |pool| sqlx::query_as::<_, FingerprintRow>(&sql)
            .bind(site_id)
            .bind(survey)
            .fetch_all(pool)
            .await?)
        .into_iter()
        .map(Fingerprint::try_from)
        .collect()
    }

    pub async fn fingerprint(&self, site_id: i64, id: i64) -> StoreResult<Option<Fingerprint>> {
        let sql = format!(
            "SELECT {FINGERPRINT_COLUMNS} FROM fingerprints WHERE site_id = $1 AND id = $2"
        );
        on_pool!(self, |pool| sqlx::query_as::<_, FingerprintRow>(&sql)
            .bind(site_id)
            .bind(id)
            .fetch_optional(pool)
            .await?)
        .map(Fingerprint::try_from)
        .transpose()
    }

    pub async fn delete_fingerprint(&self, site_id: i64, id: i64) -> StoreResult<bool> {
        let deleted = on_pool!(self, |pool| sqlx::query(
            "DELETE FROM fingerprints WHERE site_id = $1 AND id = $2"
        )
        .bind(site_id)
        .bind(id)
        .execute(pool)
        .await?
        .rows_affected());
        Ok(deleted > 0)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_backends::{backend_tests, new_site};
    use super::*;

    fn fingerprint(survey: &str, rssi: &[(&str, Option<f64>)]) -> NewFingerprint {
        NewFingerprint {
            x: 0.4,
            y: 1.2,
            z: 0.0,
            survey: survey.into(),
            rssi: rssi.iter().map(|(r, v)| ((*r).to_owned(), *v)).collect(),
            rssi_std: Some(BTreeMap::from([(
                "r1".to_owned(),
                Some(0.123_456_789_012_345),
            )])),
            samples: Some(40),
        }
    }

    /// Unheard readers stay null, and a survey filter keeps to its survey.
    async fn fingerprints_read_back_by_survey(store: &Store) {
        let site = store.create_site(&new_site("home")).await.unwrap().id;
        let stored = store
            .insert_fingerprints(
                site,
                &[
                    fingerprint("north", &[("r1", Some(-61.5)), ("r2", None)]),
                    fingerprint(DEFAULT_SURVEY, &[("r1", Some(-120.0))]),
                ],
            )
            .await
            .unwrap();
        assert_eq!(store.list_fingerprints(site, None).await.unwrap(), stored);
        assert_eq!(
            store.list_fingerprints(site, Some("north")).await.unwrap(),
            std::slice::from_ref(&stored[0])
        );
        assert!(
            store
                .list_fingerprints(site, Some("south"))
                .await
                .unwrap()
                .is_empty()
        );
        assert_eq!(stored[0].rssi["r2"], None);
        assert_eq!(
            store.fingerprint(site, stored[1].id).await.unwrap(),
            Some(stored[1].clone())
        );
        assert!(
            store
                .fingerprint(site + 1, stored[1].id)
                .await
                .unwrap()
                .is_none()
        );
    }

    backend_tests!(fingerprints_read_back_by_survey);
}
