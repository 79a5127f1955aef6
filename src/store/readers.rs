//! Readers: the antennas whose RSSI make up a fingerprint's dimensions.

use serde::Serialize;
use sqlx::SqliteConnection;
use utoipa::ToSchema;

use super::{Store, StoreResult};

/// A fixed antenna at world position (x, y, z) metres.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema, sqlx::FromRow)]
pub struct Reader {
    pub id: i64,
    pub site_id: i64,
    pub name: String,
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Debug, Clone)]
pub struct NewReader {
    pub name: String,
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// Inserts a reader on `conn` (the pool's, or an import's transaction).
pub(super) async fn insert_reader(
    conn: &mut SqliteConnection,
    site_id: i64,
    reader: &NewReader,
) -> StoreResult<Reader> {
    Ok(sqlx::query_as::<_, Reader>(
        "INSERT INTO readers (site_id, name, x, y, z) VALUES ($1, $2, $3, $4, $5)
             RETURNING id, site_id, name, x, y, z",
    )
    .bind(site_id)
    .bind(&reader.name)
    .bind(reader.x)
    .bind(reader.y)
    .bind(reader.z)
    .fetch_one(conn)
    .await?)
}

impl Store {
    pub async fn create_reader(&self, site_id: i64, reader: &NewReader) -> StoreResult<Reader> {
        insert_reader(&mut *self.pool.acquire().await?, site_id, reader).await
    }

    /// The site's readers in creation order, which is the order of fingerprint dimensions.
    pub async fn list_readers(&self, site_id: i64) -> StoreResult<Vec<Reader>> {
        Ok(sqlx::query_as::<_, Reader>(
            "SELECT id, site_id, name, x, y, z FROM readers WHERE site_id = $1 ORDER BY id",
        )
        .bind(site_id)
        .fetch_all(&self.pool)
        .await?)
    }

    pub async fn delete_reader(&self, site_id: i64, reader_id: i64) -> StoreResult<bool> {
        let result = sqlx::query("DELETE FROM readers WHERE site_id = $1 AND id = $2")
            .bind(site_id)
            .bind(reader_id)
            .execute(&self.pool)
            .await?;
        Ok(result.rows_affected() > 0)
    }
}
