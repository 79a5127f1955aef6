//! The latest location of every object, so a restart still answers "where is my X".

use chrono::{DateTime, Utc};

use super::backend::on_pool;
use super::text::decode_text;
use super::{Store, StoreResult, time};
use crate::fusion::FixSource;

/// An object's location in world coordinates (metres), with where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredLocation {
    pub object_id: i64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub error_m: f64,
    pub source: FixSource,
    pub timestamp: DateTime<Utc>,
    pub frame_id: Option<i64>,
    pub camera_id: Option<i64>,
}

/// A location as stored, its source still text.
#[derive(sqlx::FromRow)]
struct LocationRow {
    object_id: i64,
    x: f64,
    y: f64,
    z: f64,
    error_m: f64,
    source: String,
    timestamp: DateTime<Utc>,
    frame_id: Option<i64>,
    camera_id: Option<i64>,
}

impl TryFrom<LocationRow> for StoredLocation {
    type Error = super::StoreError;

    fn try_from(row: LocationRow) -> StoreResult<Self> {
        Ok(Self {
            object_id: row.object_id,
            x: row.x,
            y: row.y,
            z: row.z,
            error_m: row.error_m,
            source: decode_text("object_locations", "source", row.source)?,
            timestamp: row.timestamp,
            frame_id: row.frame_id,
            camera_id: row.camera_id,
        })
    }
}

const LOCATION_COLUMNS: &str =
    "object_id, x, y, z, error_m, source, timestamp, frame_id, camera_id";

impl Store {
    pub async fn save_location(&self, location: &StoredLocation) -> StoreResult<()> {
        on_pool!(self, |pool| {
            sqlx::query(
                "INSERT INTO object_locations (object_id, x, y, z, error_m, source, timestamp, frame_id, camera_id)
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9)
         ON CONFLICT (object_id) DO UPDATE SET x = excluded.x, y = excluded.y, z = excluded.z,
             error_m = excluded.error_m, source = excluded.source, timestamp = excluded.timestamp,
             frame_id = excluded.frame_id, camera_id = excluded.camera_id",
            )
            .bind(location.object_id)
            .bind(location.x)
            .bind(location.y)
            .bind(location.z)
            .bind(location.error_m)
            .bind(location.source)
            .bind(time::stored(location.timestamp))
            .bind(location.frame_id)
            .bind(location.camera_id)
            .execute(pool)
            .await?;
        });
        Ok(())
    }

    pub async fn site_locations(&self, site_id: i64) -> StoreResult<Vec<StoredLocation>> {
        let sql = format!(
            "SELECT {LOCATION_COLUMNS} FROM object_locations
             WHERE object_id IN (SELECT id FROM objects WHERE site_id = $1)"
        );
        on_pool!(self, |pool| sqlx::query_as::<_, LocationRow>(&sql)
            .bind(site_id)
            .fetch_all(pool)
            .await?)
        .into_iter()
        .map(StoredLocation::try_from)
        .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_backends::{backend_tests, new_site};
    use super::super::{NewObject, Window};
    use super::*;

    /// The second save replaces the first, every field of it, and the floats come back bit for
    /// bit.
    async fn a_location_is_replaced_whole(store: &Store) {
        let site = store.create_site(&new_site("home")).await.unwrap().id;
        let object = NewObject {
            name: "guitar".into(),
            tags: vec!["E1".into()],
            width_m: 0.4,
            height_m: 1.0,
            window: Window {
                width: 32,
                height: 80,
            },
        };
        let object = store.create_object(site, &object).await.unwrap().id;
        let first = StoredLocation {
            object_id: object,
            x: 1.0 / 3.0,
            y: 2.0,
            z: 0.0,
            error_m: 0.75,
            source: FixSource::Rfid,
            timestamp: Utc::now(),
            frame_id: None,
            camera_id: None,
        };
        store.save_location(&first).await.unwrap();
        let second = StoredLocation {
            x: std::f64::consts::PI,
            y: 1e-12,
            z: 0.85,
            error_m: 0.05,
            source: FixSource::Depth,
            timestamp: time::stored(first.timestamp + chrono::Duration::milliseconds(200)),
            frame_id: Some(i64::MAX),
            camera_id: Some(3),
            ..first
        };
        store.save_location(&second).await.unwrap();
        assert_eq!(store.site_locations(site).await.unwrap(), [second]);
        assert!(store.site_locations(site + 1).await.unwrap().is_empty());
    }

    backend_tests!(a_location_is_replaced_whole);
}
