//! Persistence on SQLite (the default) or PostgreSQL: one file per aggregate, runtime queries,
//! migrations embedded at build time.
//!
//! The SQL is portable (numbered placeholders, `RETURNING`, `ON CONFLICT … DO UPDATE`), and each
//! query is written once and expanded for both backends (`backend`). Each backend has its own
//! migrations, version for version: `migrations/` and `migrations/postgres/`.

mod backend;
mod cameras;
mod captures;
mod database;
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
mod scratch;
mod sites;
#[cfg(test)]
pub(crate) mod test_backends;
mod text;
mod time;
mod tokens;
mod transfer;

use backend::{Pool, on_pool};

pub use cameras::{CameraIntrinsics, NewCamera, StoredCamera, WorldToCamera};
pub use captures::{Capture, CaptureStatus, NewCapture};
pub use database::{Database, UnsupportedDatabase};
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
pub use scratch::ScratchSchema;
pub use sites::{MissingMode, NewSite, Site, SitePatch};
pub use text::{TextEnum, UnknownText};
pub use tokens::{NewToken, StoredToken};
pub use transfer::{ImportedDetector, ImportedReference, ImportedSite, SiteImport, backup};

pub type StoreResult<T> = Result<T, StoreError>;

/// Handle to the database; cheap to clone (it is a pool).
#[derive(Clone, Debug)]
pub struct Store {
    pool: Pool,
}

impl Store {
    /// Opens the database (a SQLite file is created if missing) and runs pending migrations.
    pub async fn open(database: &Database) -> StoreResult<Self> {
        Ok(Self {
            pool: Pool::open(database).await?,
        })
    }

    /// Whether the database answers a trivial query.
    pub async fn ping(&self) -> StoreResult<()> {
        on_pool!(self, |pool| {
            sqlx::query("SELECT 1").execute(pool).await?;
        });
        Ok(())
    }

    pub async fn close(&self) {
        self.pool.close().await;
    }
}

#[cfg(test)]
mod tests {
    use std::borrow::Cow;
    use std::str::FromStr;

    use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};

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

        let store = Store::open(&Database::from(path)).await.unwrap();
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

/// Ids, cascades and the schema itself, the same on both backends.
#[cfg(test)]
mod backend_tests {
    use std::collections::BTreeMap;

    use chrono::Utc;

    use super::test_backends::{self, backend_tests, new_site};
    use super::*;
    use crate::fusion::FixSource;
    use crate::fusion::pipeline::Mode;

    fn new_object(name: &str, tags: &[&str]) -> NewObject {
        NewObject {
            name: name.into(),
            tags: tags.iter().map(|t| (*t).to_owned()).collect(),
            width_m: 0.4,
            height_m: 1.0,
            window: Window {
                width: 32,
                height: 80,
            },
        }
    }

    fn new_camera(name: &str) -> NewCamera {
        NewCamera {
            name: name.into(),
            width: 640,
            height: 480,
            intrinsics: CameraIntrinsics {
                fx: 525.0,
                fy: 525.0,
                cx: 319.5,
                cy: 239.5,
                distortion: None,
            },
            world_to_camera: WorldToCamera {
                rotation: [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
                translation: [-2.0, 1.5, 0.5],
            },
            depth_scale_m: 0.001,
        }
    }

    fn new_fingerprint() -> NewFingerprint {
        NewFingerprint {
            x: 1.0,
            y: 1.0,
            z: 0.0,
            survey: DEFAULT_SURVEY.into(),
            rssi: BTreeMap::from([("r1".to_owned(), Some(-50.0))]),
            rssi_std: None,
            samples: None,
        }
    }

    fn new_device(name: &str) -> NewDevice {
        NewDevice {
            name: name.into(),
            kind: "llrp".into(),
            host: Some("10.0.0.5".into()),
            port: 5084,
            antennas: BTreeMap::from([(1, "r1".to_owned())]),
            enabled: true,
            mqtt_topic: None,
        }
    }

    /// The id of one row of every table that hangs off a site.
    #[derive(Debug, Clone, Copy)]
    struct Populated {
        site: i64,
        reader: i64,
        fingerprint: i64,
        object: i64,
        camera: i64,
        frame: i64,
        device: i64,
        capture: i64,
    }

    async fn populate(store: &Store, name: &str) -> Populated {
        let site = store.create_site(&new_site(name)).await.unwrap().id;
        let reader = store
            .create_reader(
                site,
                &NewReader {
                    name: "r1".into(),
                    x: 0.0,
                    y: 0.0,
                    z: 1.0,
                },
            )
            .await
            .unwrap()
            .id;
        let fingerprint = store
            .insert_fingerprints(site, &[new_fingerprint()])
            .await
            .unwrap()[0]
            .id;
        let object = store
            .create_object(site, &new_object("guitar", &["E1"]))
            .await
            .unwrap()
            .id;
        store
            .save_location(&StoredLocation {
                object_id: object,
                x: 1.0,
                y: 2.0,
                z: 0.0,
                error_m: 0.5,
                source: FixSource::Rfid,
                timestamp: Utc::now(),
                frame_id: None,
                camera_id: None,
            })
            .await
            .unwrap();
        store.put_reference_tag(object, 1.0, 2.0).await.unwrap();
        store
            .add_samples(
                object,
                SampleOrigin::Upload,
                &[(SampleLabel::Frontal, 1, 1, vec![1, 2, 3])],
            )
            .await
            .unwrap();
        store.save_detector(object, "{}", "{}").await.unwrap();
        let camera = store
            .create_camera(site, &new_camera("cam"))
            .await
            .unwrap()
            .id;
        let frame = store
            .create_frame(camera, Mode::Fused, Utc::now())
            .await
            .unwrap();
        let device = store
            .create_device(site, &new_device("dock"))
            .await
            .unwrap()
            .id;
        store
            .save_floorplan(
                site,
                &serde_json::json!({"type": "FeatureCollection", "features": []}),
            )
            .await
            .unwrap();
        let capture = store
            .create_capture(
                site,
                &NewCapture {
                    epc: "E2".into(),
                    x: 1.0,
                    y: 1.0,
                    z: 0.0,
                    survey: DEFAULT_SURVEY.into(),
                    duration_ms: 1000,
                },
            )
            .await
            .unwrap()
            .id;
        Populated {
            site,
            reader,
            fingerprint,
            object,
            camera,
            frame,
            device,
            capture,
        }
    }

    /// Whether every row of `p` is still there.
    async fn present(store: &Store, p: Populated) -> [bool; 13] {
        [
            store.site(p.site).await.unwrap().is_some(),
            store.list_readers(p.site).await.unwrap().len() == 1,
            store
                .fingerprint(p.site, p.fingerprint)
                .await
                .unwrap()
                .is_some(),
            store.object(p.object).await.unwrap().is_some(),
            store.site_locations(p.site).await.unwrap().len() == 1,
            store.reference_tag(p.object).await.unwrap().is_some(),
            store.sample_counts(p.object).await.unwrap().frontal == 1,
            store.latest_detector(p.object).await.unwrap().is_some(),
            store.camera(p.camera).await.unwrap().is_some(),
            store.frame(p.camera, p.frame).await.unwrap().is_some(),
            store.device(p.device).await.unwrap().is_some(),
            store.floorplan(p.site).await.unwrap().is_some(),
            store.capture(p.site, p.capture).await.unwrap().is_some(),
        ]
    }

    async fn deleting_a_site_removes_everything_in_it_and_nothing_else(store: &Store) {
        let kept = populate(store, "kept").await;
        let gone = populate(store, "gone").await;
        assert_eq!(present(store, gone).await, [true; 13]);

        assert!(store.delete_site(gone.site).await.unwrap());

        assert_eq!(present(store, gone).await, [false; 13]);
        assert_eq!(present(store, kept).await, [true; 13]);
        assert!(!store.delete_site(gone.site).await.unwrap());
    }

    async fn deleting_an_object_removes_its_tags_location_mark_and_detectors(store: &Store) {
        let p = populate(store, "home").await;
        assert!(store.delete_object(p.object).await.unwrap());
        assert!(store.site_locations(p.site).await.unwrap().is_empty());
        assert!(store.reference_tag(p.object).await.unwrap().is_none());
        assert!(store.latest_detector(p.object).await.unwrap().is_none());
        assert_eq!(
            store.sample_counts(p.object).await.unwrap(),
            SampleCounts::default()
        );
        // Its tag is free again.
        let again = store
            .create_object(p.site, &new_object("guitar", &["E1"]))
            .await
            .unwrap();
        assert_eq!(again.tags, ["E1"]);
    }

    async fn deleting_a_fingerprint_unlinks_the_capture_that_made_it(store: &Store) {
        let p = populate(store, "home").await;
        store
            .finish_capture(p.capture, CaptureStatus::Done, 7, Some(p.fingerprint), None)
            .await
            .unwrap();
        let capture = store.capture(p.site, p.capture).await.unwrap().unwrap();
        assert_eq!(capture.fingerprint_id, Some(p.fingerprint));

        assert!(
            store
                .delete_fingerprint(p.site, p.fingerprint)
                .await
                .unwrap()
        );
        let capture = store.capture(p.site, p.capture).await.unwrap().unwrap();
        assert_eq!(capture.fingerprint_id, None);
        assert_eq!(capture.reads, 7);
    }

    async fn only_unfinished_captures_are_listed_as_recording(store: &Store) {
        let p = populate(store, "home").await;
        assert_eq!(
            store
                .recording_captures()
                .await
                .unwrap()
                .iter()
                .map(|c| c.id)
                .collect::<Vec<_>>(),
            [p.capture]
        );
        store
            .finish_capture(p.capture, CaptureStatus::Failed, 0, None, Some("stopped"))
            .await
            .unwrap();
        assert!(store.recording_captures().await.unwrap().is_empty());
    }

    /// A phone may hold an id for ever: once a row is deleted, no new row takes its id, even
    /// when the deleted row had the largest one.
    async fn ids_are_never_reused_after_a_delete(store: &Store) {
        let first = populate(store, "first").await;
        store.delete_reader(first.site, first.reader).await.unwrap();
        store.delete_device(first.device).await.unwrap();
        store.delete_camera(first.camera).await.unwrap();
        store.delete_site(first.site).await.unwrap();

        let second = populate(store, "second").await;
        let pairs = [
            ("site", first.site, second.site),
            ("reader", first.reader, second.reader),
            ("fingerprint", first.fingerprint, second.fingerprint),
            ("object", first.object, second.object),
            ("camera", first.camera, second.camera),
            ("frame", first.frame, second.frame),
            ("device", first.device, second.device),
            ("capture", first.capture, second.capture),
        ];
        for (table, old, new) in pairs {
            assert!(
                new > old,
                "a new {table} took id {new}, after {old} was deleted"
            );
        }
    }

    async fn a_ping_answers(store: &Store) {
        store.ping().await.unwrap();
    }

    backend_tests!(
        deleting_a_site_removes_everything_in_it_and_nothing_else,
        deleting_an_object_removes_its_tags_location_mark_and_detectors,
        deleting_a_fingerprint_unlinks_the_capture_that_made_it,
        only_unfinished_captures_are_listed_as_recording,
        ids_are_never_reused_after_a_delete,
        a_ping_answers,
    );

    /// Both histories keep the same numbers: a migration added for one backend needs its twin.
    #[test]
    fn every_migration_has_a_twin_of_the_same_version() {
        let versions = |migrator: &sqlx::migrate::Migrator| -> Vec<(i64, String)> {
            migrator
                .iter()
                .map(|m| (m.version, m.description.to_string()))
                .collect()
        };
        assert_eq!(
            versions(&backend::SQLITE_MIGRATIONS),
            versions(&backend::POSTGRES_MIGRATIONS),
            "migrations/ and migrations/postgres/ must hold the same versions and names"
        );
    }

    /// How each SQLite column type may be spelled in PostgreSQL so that sqlx decodes the same
    /// Rust type from both.
    const TWIN_TYPES: &[(&str, &str)] = &[
        ("INTEGER", "bigint"),
        ("INTEGER", "boolean"),
        ("REAL", "double precision"),
        ("TEXT", "text"),
        ("TEXT", "timestamp with time zone"),
        ("BLOB", "bytea"),
    ];

    /// Both schemas, after every migration, have the same tables and columns, the same
    /// nullability and types that decode alike, and PostgreSQL's ids are identities.
    #[tokio::test]
    async fn both_schemas_have_the_same_tables_and_columns() {
        let Some(postgres) = test_backends::postgres().await else {
            eprintln!(
                "{} is not set: the schemas are not compared",
                test_backends::POSTGRES_URL_VARIABLE
            );
            return;
        };
        let sqlite = test_backends::sqlite().await;
        let Pool::Sqlite(sqlite_pool) = &sqlite.store.pool else {
            unreachable!("a SQLite store");
        };
        let Pool::Postgres(postgres_pool) = &postgres.store.pool else {
            unreachable!("a PostgreSQL store");
        };
        let mut sqlite_columns: Vec<(String, String, String, bool)> = sqlx::query_as(
            "SELECT m.name, p.name, p.type, p.\"notnull\" = 1 OR p.pk > 0
             FROM sqlite_master m JOIN pragma_table_info(m.name) p
             WHERE m.type = 'table' AND m.name NOT LIKE 'sqlite_%' AND m.name <> '_sqlx_migrations'",
        )
        .fetch_all(sqlite_pool)
        .await
        .unwrap();
        let mut postgres_columns: Vec<(String, String, String, bool, bool)> = sqlx::query_as(
            "SELECT table_name::text, column_name::text, data_type::text, is_nullable = 'NO',
                    is_identity = 'YES' AND identity_generation = 'ALWAYS'
             FROM information_schema.columns
             WHERE table_schema = current_schema() AND table_name <> '_sqlx_migrations'",
        )
        .fetch_all(postgres_pool)
        .await
        .unwrap();
        sqlite_columns.sort();
        postgres_columns.sort();
        let sqlite_names: Vec<(&str, &str)> =
            sqlite_columns.iter().map(|c| (&*c.0, &*c.1)).collect();
        let postgres_names: Vec<(&str, &str)> =
            postgres_columns.iter().map(|c| (&*c.0, &*c.1)).collect();
        assert_eq!(sqlite_names, postgres_names, "the same tables and columns");
        for (lite, pg) in sqlite_columns.iter().zip(&postgres_columns) {
            let column = format!("{}.{}", lite.0, lite.1);
            assert!(
                TWIN_TYPES.contains(&(lite.2.as_str(), pg.2.as_str())),
                "{column} is {} in SQLite but {} in PostgreSQL",
                lite.2,
                pg.2
            );
            assert_eq!(lite.3, pg.3, "{column}: NOT NULL on one backend only");
            let is_id = lite.1 == "id";
            assert_eq!(pg.4, is_id, "{column}: only ids are identities");
        }
        sqlite.finish().await;
        postgres.finish().await;
    }
}
