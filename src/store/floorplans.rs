//! Floor plans: one GeoJSON document per site, kept as sent once the API has validated it.

use chrono::Utc;
use serde_json::Value;
use sqlx::SqliteConnection;

use super::error::corrupt_json;
use super::{Store, StoreResult};

/// Sets the site's floor plan on `conn` (the pool's, or an import's transaction).
pub(super) async fn upsert_floorplan(
    conn: &mut SqliteConnection,
    site_id: i64,
    geojson: &Value,
) -> StoreResult<()> {
    sqlx::query(
        "INSERT INTO floorplans (site_id, geojson, updated_at) VALUES ($1, $2, $3)
         ON CONFLICT (site_id) DO UPDATE SET geojson = excluded.geojson,
             updated_at = excluded.updated_at",
    )
    .bind(site_id)
    .bind(geojson.to_string())
    .bind(Utc::now())
    .execute(conn)
    .await?;
    Ok(())
}

impl Store {
    /// Replaces the site's floor plan.
    pub async fn save_floorplan(&self, site_id: i64, geojson: &Value) -> StoreResult<()> {
        upsert_floorplan(&mut *self.pool.acquire().await?, site_id, geojson).await
    }

    /// The site's floor plan, `None` until one is sent.
    pub async fn floorplan(&self, site_id: i64) -> StoreResult<Option<Value>> {
        let text: Option<String> =
            sqlx::query_scalar("SELECT geojson FROM floorplans WHERE site_id = $1")
                .bind(site_id)
                .fetch_optional(&self.pool)
                .await?;
        text.map(|t| serde_json::from_str(&t).map_err(corrupt_json("floorplans", "geojson")))
            .transpose()
    }
}
