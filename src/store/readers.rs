//! Readers: the antennas whose RSSI make up a fingerprint's dimensions.

use serde::Serialize;
use utoipa::ToSchema;

use super::backend::{Tx, on_pool, on_tx};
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

/// Inserts a reader in `tx` (its own, or an import's).
pub(super) async fn insert_reader(
    tx: &mut Tx,
    site_id: i64,
    reader: &NewReader,
) -> StoreResult<Reader> {
    Ok(on_tx!(tx, |conn| sqlx::query_as::<_, Reader>(
        "INSERT INTO readers (site_id, name, x, y, z) VALUES ($1, $2, $3, $4, $5)
             RETURNING id, site_id, name, x, y, z",
    )
    .bind(site_id)
    .bind(&reader.name)
    .bind(reader.x)
    .bind(reader.y)
    .bind(reader.z)
    .fetch_one(conn)
    .await?))
}

impl Store {
    pub async fn create_reader(&self, site_id: i64, reader: &NewReader) -> StoreResult<Reader> {
        let mut tx = self.pool.begin().await?;
        let reader = insert_reader(&mut tx, site_id, reader).await?;
        tx.commit().await?;
        Ok(reader)
    }

    /// The site's readers in creation order, which is the order of fingerprint dimensions.
    pub async fn list_readers(&self, site_id: i64) -> StoreResult<Vec<Reader>> {
        Ok(on_pool!(self, |pool| sqlx::query_as::<_, Reader>(
            "SELECT id, site_id, name, x, y, z FROM readers WHERE site_id = $1 ORDER BY id",
        )
        .bind(site_id)
        .fetch_all(pool)
        .await?))
    }

    pub async fn delete_reader(&self, site_id: i64, reader_id: i64) -> StoreResult<bool> {
        let deleted = on_pool!(self, |pool| sqlx::query(
            "DELETE FROM readers WHERE site_id = $1 AND id = $2"
        )
        .bind(site_id)
        .bind(reader_id)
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

    async fn readers_keep_their_order_and_names_are_unique_per_site(store: &Store) {
        let home = store.create_site(&new_site("home")).await.unwrap().id;
        let shop = store.create_site(&new_site("shop")).await.unwrap().id;
        let reader = |name: &str, x: f64| NewReader {
            name: name.into(),
            x,
            y: 0.0,
            z: 1.0,
        };
        let b = store.create_reader(home, &reader("b", 0.1)).await.unwrap();
        let a = store.create_reader(home, &reader("a", 4.0)).await.unwrap();
        store.create_reader(shop, &reader("a", 1.0)).await.unwrap();
        assert_eq!(store.list_readers(home).await.unwrap(), [b, a]);
        assert!(matches!(
            store.create_reader(home, &reader("a", 2.0)).await,
            Err(StoreError::Conflict(
                "a reader with this name already exists in the site"
            ))
        ));
    }

    backend_tests!(readers_keep_their_order_and_names_are_unique_per_site);
}
