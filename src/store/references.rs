//! Reference tags: objects fixed at a known position, whose readings measure reader drift.

use chrono::{DateTime, Utc};
use serde::Serialize;
use sqlx::{Row, SqliteConnection};
use utoipa::ToSchema;

use super::{Store, StoreResult};

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ReferenceTag {
    pub object_id: i64,
    pub x: f64,
    pub y: f64,
    pub created_at: DateTime<Utc>,
}

fn reference_from_row(row: &sqlx::sqlite::SqliteRow) -> StoreResult<ReferenceTag> {
    Ok(ReferenceTag {
        object_id: row.try_get("object_id")?,
        x: row.try_get("x")?,
        y: row.try_get("y")?,
        created_at: row.try_get("created_at")?,
    })
}

/// Marks the object as a reference tag at (x, y), or moves the mark, on `conn`.
pub(super) async fn upsert_reference_tag(
    conn: &mut SqliteConnection,
    object_id: i64,
    x: f64,
    y: f64,
) -> StoreResult<ReferenceTag> {
    let row = sqlx::query(
        "INSERT INTO reference_tags (object_id, x, y, created_at) VALUES ($1, $2, $3, $4)
         ON CONFLICT (object_id) DO UPDATE SET x = excluded.x, y = excluded.y
         RETURNING object_id, x, y, created_at",
    )
    .bind(object_id)
    .bind(x)
    .bind(y)
    .bind(Utc::now())
    .fetch_one(&mut *conn)
    .await?;
    reference_from_row(&row)
}

impl Store {
    /// Marks the object as a reference tag at (x, y), or moves the mark.
    pub async fn put_reference_tag(
        &self,
        object_id: i64,
        x: f64,
        y: f64,
    ) -> StoreResult<ReferenceTag> {
        upsert_reference_tag(&mut *self.pool.acquire().await?, object_id, x, y).await
    }

    pub async fn reference_tag(&self, object_id: i64) -> StoreResult<Option<ReferenceTag>> {
        sqlx::query("SELECT object_id, x, y, created_at FROM reference_tags WHERE object_id = $1")
            .bind(object_id)
            .fetch_optional(&self.pool)
            .await?
            .as_ref()
            .map(reference_from_row)
            .transpose()
    }

    /// Whether there was a mark to remove.
    pub async fn delete_reference_tag(&self, object_id: i64) -> StoreResult<bool> {
        let result = sqlx::query("DELETE FROM reference_tags WHERE object_id = $1")
            .bind(object_id)
            .execute(&self.pool)
            .await?;
        Ok(result.rows_affected() > 0)
    }

    /// The site's reference tags, by object id.
    pub async fn list_reference_tags(&self, site_id: i64) -> StoreResult<Vec<ReferenceTag>> {
        let rows = sqlx::query(
            "SELECT r.object_id, r.x, r.y, r.created_at FROM reference_tags r
             JOIN objects o ON o.id = r.object_id WHERE o.site_id = $1 ORDER BY r.object_id",
        )
        .bind(site_id)
        .fetch_all(&self.pool)
        .await?;
        rows.iter().map(reference_from_row).collect()
    }
}
