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
mod frames;
mod locations;
mod objects;
mod readers;
mod sites;
mod text;

use std::path::Path;
use std::str::FromStr;
use std::time::Duration;

use sqlx::SqlitePool;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};

pub use cameras::{CameraIntrinsics, NewCamera, StoredCamera, WorldToCamera};
pub use captures::{Capture, CaptureStatus, NewCapture};
pub use detectors::{Sample, SampleCounts, SampleLabel, StoredDetector};
pub use devices::{Device, NewDevice};
pub use error::StoreError;
pub use fingerprints::{DEFAULT_SURVEY, Fingerprint, NewFingerprint};
pub use frames::{FrameStatus, StoredFrame};
pub use locations::StoredLocation;
pub use objects::{NewObject, Object, Window};
pub use readers::{NewReader, Reader};
pub use sites::{MissingMode, NewSite, Site, SitePatch};
pub use text::{TextEnum, UnknownText};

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
