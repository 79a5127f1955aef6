//! Reference tags: objects fixed at a known position, whose readings measure reader drift.

use chrono::{DateTime, Utc};
use serde::Serialize;
use utoipa::ToSchema;

use super::backend::{Tx, on_pool, on_tx};
use super::{Store, StoreResult, time};

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema, sqlx::FromRow)]
pub struct ReferenceTag {
    pub object_id: i64,
    pub x: f64,
    pub y: f64,
    pub created_at: DateTime<Utc>,
}

/// Marks the object as a reference tag at (x, y), or moves the mark, in `tx`.
pub(super) async fn upsert_reference_tag(
    tx: &mut Tx,
    object_id: i64,
    x: f64,
    y: f64,
) -> StoreResult<ReferenceTag> {
    Ok(on_tx!(tx, |conn| sqlx::query_as::<_, ReferenceTag>(
        "INSERT INTO reference_tags (object_id, x, y, created_at) VALUES ($1, $2, $3, $4)
         ON CONFLICT (object_id) DO UPDATE SET x = excluded.x, y = excluded.y
         RETURNING object_id, x, y, created_at",
    )
    .bind(object_id)
    .bind(x)
    .bind(y)
    .bind(time::now())
    .fetch_one(conn)
    .await?))
}

impl Store {
    /// Marks the object as a reference tag at (x, y), or moves the mark.
    pub async fn put_reference_tag(
        &self,
        object_id: i64,
        x: f64,
        y: f64,
    ) -> StoreResult<ReferenceTag> {
        let mut tx = self.pool.begin().await?;
        let reference = upsert_reference_tag(&mut tx, object_id, x, y).await?;
        tx.commit().await?;
        Ok(reference)
    }

    pub async fn reference_tag(&self, object_id: i64) -> StoreResult<Option<ReferenceTag>> {
        Ok(on_pool!(self, |pool| sqlx::query_as::<_, ReferenceTag>(
            "SELECT object_id, x, y, created_at FROM reference_tags WHERE object_id = $1"
        )
        .bind(object_id)
        .fetch_optional(pool)
        .await?))
    }

    /// Whether there was a mark to remove.
    pub async fn delete_reference_tag(&self, object_id: i64) -> StoreResult<bool> {
        let deleted = on_pool!(self, |pool| sqlx::query(
            "DELETE FROM reference_tags WHERE object_id = $1"
        )
        .bind(object_id)
        .execute(pool)
        .await?
        .rows_affected());
        Ok(deleted > 0)
    }

    /// The site's reference tags, by object id.
    pub async fn list_reference_tags(&self, site_id: i64) -> StoreResult<Vec<ReferenceTag>> {
        Ok(on_pool!(self, |pool| sqlx::query_as::<_, ReferenceTag>(
            "SELECT r.object_id, r.x, r.y, r.created_at FROM reference_tags r
             JOIN objects o ON o.id = r.object_id WHERE o.site_id = $1 ORDER BY r.object_id",
        )
        .bind(site_id)
        .fetch_all(pool)
        .await?))
    }
}
