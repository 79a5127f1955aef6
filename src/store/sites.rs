//! Sites: a floor with its localisation settings.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::backend::{Tx, on_pool, on_tx};
use super::text::decode_text;
use super::{Store, StoreResult, time};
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

/// Inserts a site in `tx` (its own, or an import's).
pub(super) async fn insert_site(tx: &mut Tx, site: &NewSite) -> StoreResult<Site> {
    let sql = format!(
        "INSERT INTO sites (name, width_m, length_m, default_rssi_dbm, k, weighting, missing, window_ms, delta_m, method, change_db, fill_from_survey, created_at)
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13) RETURNING {SITE_COLUMNS}"
    );
    let row = on_tx!(tx, |conn| sqlx::query_as::<_, SiteRow>(&sql)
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
        .bind(time::now())
        .fetch_one(conn)
        .await?);
    row.try_into()
}

impl Store {
    pub async fn create_site(&self, site: &NewSite) -> StoreResult<Site> {
        let mut tx = self.pool.begin().await?;
        let site = insert_site(&mut tx, site).await?;
        tx.commit().await?;
        Ok(site)
    }

    pub async fn list_sites(&self) -> StoreResult<Vec<Site>> {
        let sql = format!("SELECT {SITE_COLUMNS} FROM sites ORDER BY id");
        on_pool!(self, |pool| sqlx::query_as::<_, SiteRow>(&sql)
            .fetch_all(pool)
            .await?)
        .into_iter()
        .map(Site::try_from)
        .collect()
    }

    pub async fn site(&self, id: i64) -> StoreResult<Option<Site>> {
        let sql = format!("SELECT {SITE_COLUMNS} FROM sites WHERE id = $1");
        on_pool!(self, |pool| sqlx::query_as::<_, SiteRow>(&sql)
            .bind(id)
            .fetch_optional(pool)
            .await?)
        .map(Site::try_from)
        .transpose()
    }

    /// Writes every field of `site` (the caller has applied and validated a patch).
    pub async fn update_site(&self, site: &Site) -> StoreResult<Site> {
        let sql = format!(
            "UPDATE sites SET name = $2, width_m = $3, length_m = $4, default_rssi_dbm = $5, k = $6,
                 weighting = $7, missing = $8, window_ms = $9, delta_m = $10, method = $11,
                 change_db = $12, fill_from_survey = $13
             WHERE id = $1 RETURNING {SITE_COLUMNS}"
        );
        let row = on_pool!(self, |pool| sqlx::query_as::<_, SiteRow>(&sql)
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
            .fetch_one(pool)
            .await?);
        row.try_into()
    }

    /// Deletes the site and, by cascade, everything in it. Returns whether it existed.
    pub async fn delete_site(&self, id: i64) -> StoreResult<bool> {
        let deleted = on_pool!(self, |pool| sqlx::query("DELETE FROM sites WHERE id = $1")
            .bind(id)
            .execute(pool)
            .await?
            .rows_affected());
        Ok(deleted > 0)
    }
}

#[cfg(test)]
mod tests {
    use super::super::StoreError;
    use super::super::test_backends::{backend_tests, new_site};
    use super::*;

    /// Floats that decimal text would round, and both flags.
    async fn a_site_reads_back_as_written(store: &Store) {
        let mut new = new_site("hall");
        new.width_m = 0.1 + 0.2;
        new.length_m = 1.0 / 3.0;
        new.default_rssi_dbm = -87.123_456_789_012_34;
        new.delta_m = Some(f64::MIN_POSITIVE);
        new.change_db = Some(1e300);
        new.weighting = Weighting::Paper;
        new.missing = MissingMode::Fill;
        new.method = LocateMethod::Field;
        new.fill_from_survey = false;
        let created = store.create_site(&new).await.unwrap();
        assert_eq!(created.width_m.to_bits(), (0.1f64 + 0.2).to_bits());
        assert_eq!(created.length_m.to_bits(), (1.0f64 / 3.0).to_bits());
        assert_eq!(created.delta_m, Some(f64::MIN_POSITIVE));
        assert_eq!(created.change_db, Some(1e300));
        assert!(!created.fill_from_survey);
        assert_eq!(created.created_at.timestamp_subsec_nanos() % 1000, 0);
        assert_eq!(store.site(created.id).await.unwrap(), Some(created.clone()));
        assert_eq!(
            store.list_sites().await.unwrap(),
            std::slice::from_ref(&created)
        );

        let mut changed = created.clone();
        changed.fill_from_survey = true;
        changed.delta_m = None;
        changed.k = i64::MAX;
        changed.window_ms = i64::MIN;
        let updated = store.update_site(&changed).await.unwrap();
        assert_eq!(updated, changed);
        assert_eq!(store.site(created.id).await.unwrap(), Some(changed));
    }

    async fn a_second_site_of_the_same_name_is_a_conflict(store: &Store) {
        store.create_site(&new_site("hall")).await.unwrap();
        let refused = store.create_site(&new_site("hall")).await.unwrap_err();
        assert!(
            matches!(
                refused,
                StoreError::Conflict("a site with this name already exists")
            ),
            "{refused:?}"
        );
        // Names are compared as stored: another case is another name, on both backends.
        store.create_site(&new_site("Hall")).await.unwrap();
        let mut renamed = store.create_site(&new_site("kitchen")).await.unwrap();
        renamed.name = "hall".into();
        assert!(matches!(
            store.update_site(&renamed).await,
            Err(StoreError::Conflict(_))
        ));
    }

    backend_tests!(
        a_site_reads_back_as_written,
        a_second_site_of_the_same_name_is_a_conflict
    );
}
