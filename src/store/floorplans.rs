//! Floor plans: one GeoJSON document per site, kept as sent once the API has validated it.

use serde_json::Value;

use super::backend::{Tx, on_pool, on_tx};
use super::error::corrupt_json;
use super::{Store, StoreResult, time};

/// Sets the site's floor plan in `tx` (its own, or an import's).
pub(super) async fn upsert_floorplan(
    tx: &mut Tx,
    site_id: i64,
    geojson: &Value,
) -> StoreResult<()> {
    on_tx!(tx, |conn| {
        sqlx::query(
            "INSERT INTO floorplans (site_id, geojson, updated_at) VALUES ($1, $2, $3)
             ON CONFLICT (site_id) DO UPDATE SET geojson = excluded.geojson,
                 updated_at = excluded.updated_at",
        )
        .bind(site_id)
        .bind(geojson.to_string())
        .bind(time::now())
        .execute(conn)
        .await?;
    });
    Ok(())
}

impl Store {
    /// Replaces the site's floor plan.
    pub async fn save_floorplan(&self, site_id: i64, geojson: &Value) -> StoreResult<()> {
        let mut tx = self.pool.begin().await?;
        upsert_floorplan(&mut tx, site_id, geojson).await?;
        tx.commit().await
    }

    /// The site's floor plan, `None` until one is sent.
    pub async fn floorplan(&self, site_id: i64) -> StoreResult<Option<Value>> {
        let text: Option<String> = on_pool!(self, |pool| sqlx::query_scalar(
            "SELECT geojson FROM floorplans WHERE site_id = $1"
        )
        .bind(site_id)
        .fetch_optional(pool)
        .await?);
        text.map(|t| serde_json::from_str(&t).map_err(corrupt_json("floorplans", "geojson")))
            .transpose()
    }
}
