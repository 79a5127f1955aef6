//! SQLite persistence: one file per aggregate, runtime queries, migrations embedded at build time.
//!
//! The SQL stays portable (numbered placeholders, no SQLite-only syntax beyond upserts), so a
//! Postgres backend is a matter of another pool type.

mod cameras;
mod captures;
mod detectors;
mod devices;
mod error;
mod fingerprints;
mod floorplans;
mod frames;
mod locations;
mod objects;
mod proposals;
mod readers;
mod references;
mod sites;
mod text;
mod tokens;
mod transfer;

use std::path::Path;
use std::str::FromStr;
use std::time::Duration;

use sqlx::SqlitePool;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};

pub use cameras::{CameraIntrinsics, NewCamera, StoredCamera, WorldToCamera};
pub use captures::{Capture, CaptureStatus, NewCapture};
pub use detectors::{
    FrameSampleCounts, Sample, SampleCounts, SampleLabel, SampleOrigin, StoredDetector,
};
pub use devices::{Device, NewDevice};
pub use error::StoreError;
pub use fingerprints::{DEFAULT_SURVEY, Fingerprint, NewFingerprint};
pub use frames::{FrameStatus, StoredFrame};
pub use locations::StoredLocation;
pub use objects::{NewObject, Object, Window};
pub use proposals::{NewProposal, PROPOSALS_KEPT_PER_OBJECT, StoredProposal};
pub use readers::{NewReader, Reader};
pub use references::ReferenceTag;
pub use sites::{MissingMode, NewSite, Site, SitePatch};
pub use text::{TextEnum, UnknownText};
pub use tokens::{NewToken, StoredToken};
pub use transfer::{ImportedDetector, ImportedReference, ImportedSite, SiteImport, backup};

pub type StoreResult<T> = Result<T, StoreError>;

/// Handle to the database; cheap to clone (it is a pool).
#[derive(Clone, Debug)]
pub struct Store {
    pool: SqlitePool,
}

impl Store {
    /// Opens (creating if missing) the database file and runs pending migrations.
    pub async fn open(path: &Path) -> StoreResult<Self> {
        let options = SqliteConnectOptions::from_str(&format!("sqlite://{}", path.display()))?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .foreign_keys(true)
            .busy_timeout(Duration::from_secs(5));
        let pool = SqlitePoolOptions::new()
            .max_connections(8)
            .connect_with(options)
            .await?;
        sqlx::migrate!("./migrations").run(&pool).await?;
        Ok(Self { pool })
    }

    /// Whether the database answers a trivial query.
    pub async fn ping(&self) -> StoreResult<()> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        Ok(())
    }

    pub async fn close(&self) {
        self.pool.close().await;
    }
}

#[cfg(test)]
mod tests {
    use std::borrow::Cow;

    use super::*;

    /// The version that made ids AUTOINCREMENT.
    const AUTOINCREMENT_MIGRATION: i64 = 5;

    /// A database made before ids were AUTOINCREMENT keeps every row and link through the
    /// rebuild, its cascades still work, and no id is handed out twice afterwards.
    #[tokio::test]
    async fn the_autoincrement_rebuild_keeps_rows_and_keys() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("old.db");
        let options = SqliteConnectOptions::from_str(&format!("sqlite://{}", path.display()))
            .unwrap()
            .create_if_missing(true)
            .foreign_keys(true);
        let pool = SqlitePoolOptions::new()
            .max_connections(1)
            .connect_with(options)
            .await
            .unwrap();
        let mut old = sqlx::migrate!("./migrations");
        old.migrations = Cow::Owned(
            old.migrations
                .iter()
                .filter(|m| m.version < AUTOINCREMENT_MIGRATION)
                .cloned()
                .collect(),
        );
        old.run(&pool).await.unwrap();
        for sql in [
            "INSERT INTO sites (name, width_m, length_m, created_at) VALUES ('a', 4, 3, '2026-01-01T00:00:00Z'), ('b', 4, 3, '2026-01-01T00:00:00Z')",
            "INSERT INTO readers (site_id, name, x, y, z) VALUES (1, 'r1', 0, 0, 1)",
            "INSERT INTO fingerprints (site_id, x, y, z, survey, rssi_json, created_at) VALUES (1, 1, 1, 0, 'default', '{\"r1\":-50.0}', '2026-01-01T00:00:00Z')",
            "INSERT INTO objects (site_id, name, width_m, height_m, window_width, window_height, created_at) VALUES (1, 'guitar', 0.4, 1, 32, 80, '2026-01-01T00:00:00Z')",
            "INSERT INTO object_tags (site_id, epc, object_id) VALUES (1, 'E1', 1)",
            "INSERT INTO devices (site_id, name, kind, host, port, antennas_json, enabled, created_at) VALUES (2, 'dock', 'llrp', 'r', 5084, '{\"1\":\"r1\"}', 0, '2026-01-01T00:00:00Z')",
        ] {
            sqlx::query(sql).execute(&pool).await.unwrap();
        }
        pool.close().await;

        let store = Store::open(&path).await.unwrap();
        let names: Vec<String> = store
            .list_sites()
            .await
            .unwrap()
            .into_iter()
            .map(|s| s.name)
            .collect();
        assert_eq!(names, ["a", "b"]);
        assert_eq!(store.list_readers(1).await.unwrap().len(), 1);
        assert_eq!(store.list_fingerprints(1, None).await.unwrap().len(), 1);
        assert_eq!(
            store.list_objects(1, None).await.unwrap()[0].tags,
            ["E1".to_owned()]
        );
        assert_eq!(store.list_devices(Some(2)).await.unwrap().len(), 1);

        assert!(store.delete_site(2).await.unwrap());
        assert!(store.list_devices(None).await.unwrap().is_empty());
        let site = NewSite {
            name: "c".into(),
            width_m: 4.0,
            length_m: 3.0,
            default_rssi_dbm: -90.0,
            k: 4,
            weighting: crate::rfid::Weighting::default(),
            missing: MissingMode::default(),
            window_ms: 1000,
            delta_m: None,
            method: crate::rfid::LocateMethod::Wknn,
            change_db: None,
            fill_from_survey: false,
        };
        assert_eq!(store.create_site(&site).await.unwrap().id, 3);
        assert!(store.delete_site(1).await.unwrap());
        assert!(store.list_readers(1).await.unwrap().is_empty());
        assert!(store.list_fingerprints(1, None).await.unwrap().is_empty());
        store.close().await;
    }
}
