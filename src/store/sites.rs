//! Sites: a floor with its localisation settings.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use sqlx::SqliteConnection;

use super::text::decode_text;
use super::{Store, StoreResult};
use crate::rfid::{LocateMethod, Weighting};

/// How a reader heard on one side of a comparison only (the query or the fingerprint) counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MissingMode {
    /// Compare the readers both sides heard, and penalise each one-sided reader.
    #[default]
    Penalty,
    /// Stand the site's `default_rssi_dbm` in for "not heard" on both sides (the paper's rule).
    Fill,
}

impl MissingMode {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Penalty => "penalty",
            Self::Fill => "fill",
        }
    }
}

/// A surveyed floor. `delta_m` is the fixed RoS half-width, or null when derived from the survey.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Site {
    pub id: i64,
    pub name: String,
    pub width_m: f64,
    pub length_m: f64,
    pub default_rssi_dbm: f64,
    pub k: i64,
    /// How the k nearest reference points are averaged.
    pub weighting: Weighting,
    /// How readers heard on one side only are compared.
    pub missing: MissingMode,
    pub window_ms: i64,
    pub delta_m: Option<f64>,
    /// How live RSSI is matched: `wknn` or `field`.
    pub method: LocateMethod,
    /// The tracker's RSSI change threshold, dB; null = the tracker's default.
    pub change_db: Option<f64>,
    /// Whether `default_rssi_dbm` follows the survey (set from it after each import) or was
    /// set by a client.
    pub fill_from_survey: bool,
    pub created_at: DateTime<Utc>,
}

/// A site as stored, its enumerations still text.
#[derive(sqlx::FromRow)]
struct SiteRow {
    id: i64,
    name: String,
    width_m: f64,
    length_m: f64,
    default_rssi_dbm: f64,
    k: i64,
    weighting: String,
    missing: String,
    window_ms: i64,
    delta_m: Option<f64>,
    method: String,
    change_db: Option<f64>,
    fill_from_survey: bool,
    created_at: DateTime<Utc>,
}

impl TryFrom<SiteRow> for Site {
    type Error = super::StoreError;

    fn try_from(row: SiteRow) -> StoreResult<Self> {
        Ok(Site {
            id: row.id,
            name: row.name,
            width_m: row.width_m,
            length_m: row.length_m,
            default_rssi_dbm: row.default_rssi_dbm,
            k: row.k,
            weighting: decode_text("sites", "weighting", row.weighting)?,
            missing: decode_text("sites", "missing", row.missing)?,
            window_ms: row.window_ms,
            delta_m: row.delta_m,
            method: decode_text("sites", "method", row.method)?,
            change_db: row.change_db,
            fill_from_survey: row.fill_from_survey,
            created_at: row.created_at,
        })
    }
}

/// A validated new site.
#[derive(Debug, Clone)]
pub struct NewSite {
    pub name: String,
    pub width_m: f64,
    pub length_m: f64,
    pub default_rssi_dbm: f64,
    pub k: i64,
    pub weighting: Weighting,
    pub missing: MissingMode,
    pub window_ms: i64,
    pub delta_m: Option<f64>,
    pub method: LocateMethod,
    pub change_db: Option<f64>,
    pub fill_from_survey: bool,
}

/// Fields a PATCH may change; `None` leaves a field as it is. `delta_m: Some(None)` clears it.
#[derive(Debug, Clone, Default)]
pub struct SitePatch {
    pub name: Option<String>,
    pub width_m: Option<f64>,
    pub length_m: Option<f64>,
    pub default_rssi_dbm: Option<f64>,
    pub k: Option<i64>,
    pub weighting: Option<Weighting>,
    pub missing: Option<MissingMode>,
    pub window_ms: Option<i64>,
    pub delta_m: Option<Option<f64>>,
    pub method: Option<LocateMethod>,
    pub change_db: Option<Option<f64>>,
}

impl SitePatch {
    pub fn apply(self, site: &mut Site) {
        let SitePatch {
            name,
            width_m,
            length_m,
            default_rssi_dbm,
            k,
            weighting,
            missing,
            window_ms,
            delta_m,
            method,
            change_db,
        } = self;
        if let Some(v) = name {
            site.name = v;
        }
        if let Some(v) = width_m {
            site.width_m = v;
        }
        if let Some(v) = length_m {
            site.length_m = v;
        }
        if let Some(v) = default_rssi_dbm {
            site.default_rssi_dbm = v;
            site.fill_from_survey = false;
        }
        if let Some(v) = k {
            site.k = v;
        }
        if let Some(v) = weighting {
            site.weighting = v;
        }
        if let Some(v) = missing {
            site.missing = v;
        }
        if let Some(v) = window_ms {
            site.window_ms = v;
        }
        if let Some(v) = delta_m {
            site.delta_m = v;
        }
        if let Some(v) = method {
            site.method = v;
        }
        if let Some(v) = change_db {
            site.change_db = v;
        }
    }
}

const SITE_COLUMNS: &str = "id, name, width_m, length_m, default_rssi_dbm, k, weighting, missing, window_ms, delta_m, method, change_db, fill_from_survey, created_at";

/// Inserts a site on `conn` (the pool's, or an import's transaction).
pub(super) async fn insert_site(conn: &mut SqliteConnection, site: &NewSite) -> StoreResult<Site> {
    let row = sqlx::query_as::<_, SiteRow>(&format!(
            "INSERT INTO sites (name, width_m, length_m, default_rssi_dbm, k, weighting, missing, window_ms, delta_m, method, change_db, fill_from_survey, created_at)
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13) RETURNING {SITE_COLUMNS}"
        ))
        .bind(&site.name)
        .bind(site.width_m)
        .bind(site.length_m)
        .bind(site.default_rssi_dbm)
        .bind(site.k)
        .bind(site.weighting)
        .bind(site.missing)
        .bind(site.window_ms)
        .bind(site.delta_m)
        .bind(site.method)
        .bind(site.change_db)
        .bind(site.fill_from_survey)
        .bind(Utc::now())
        .fetch_one(conn)
        .await?;
    row.try_into()
}

impl Store {
    pub async fn create_site(&self, site: &NewSite) -> StoreResult<Site> {
        insert_site(&mut *self.pool.acquire().await?, site).await
    }

    pub async fn list_sites(&self) -> StoreResult<Vec<Site>> {
        sqlx::query_as::<_, SiteRow>(&format!("SELECT {SITE_COLUMNS} FROM sites ORDER BY id"))
            .fetch_all(&self.pool)
            .await?
            .into_iter()
            .map(Site::try_from)
            .collect()
    }

    pub async fn site(&self, id: i64) -> StoreResult<Option<Site>> {
        sqlx::query_as::<_, SiteRow>(&format!("SELECT {SITE_COLUMNS} FROM sites WHERE id = $1"))
            .bind(id)
            .fetch_optional(&self.pool)
            .await?
            .map(Site::try_from)
            .transpose()
    }

    /// Writes every field of `site` (the caller has applied and validated a patch).
    pub async fn update_site(&self, site: &Site) -> StoreResult<Site> {
        let row = sqlx::query_as::<_, SiteRow>(&format!(
            "UPDATE sites SET name = $2, width_m = $3, length_m = $4, default_rssi_dbm = $5, k = $6,
                 weighting = $7, missing = $8, window_ms = $9, delta_m = $10, method = $11,
                 change_db = $12, fill_from_survey = $13
             WHERE id = $1 RETURNING {SITE_COLUMNS}"
        ))
        .bind(site.id)
        .bind(&site.name)
        .bind(site.width_m)
        .bind(site.length_m)
        .bind(site.default_rssi_dbm)
        .bind(site.k)
        .bind(site.weighting)
        .bind(site.missing)
        .bind(site.window_ms)
        .bind(site.delta_m)
        .bind(site.method)
        .bind(site.change_db)
        .bind(site.fill_from_survey)
        .fetch_one(&self.pool)
        .await?;
        row.try_into()
    }

    /// Deletes the site and, by cascade, everything in it. Returns whether it existed.
    pub async fn delete_site(&self, id: i64) -> StoreResult<bool> {
        let result = sqlx::query("DELETE FROM sites WHERE id = $1")
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(result.rows_affected() > 0)
    }
}
