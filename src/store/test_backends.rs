//! Store tests run on both backends: [`backend_tests!`] turns each `async fn(&Store)` into
//! `on_sqlite::NAME`, on a fresh SQLite file, and `on_postgres::NAME`, on a fresh schema of the
//! server that `TAGSIGHT_TEST_POSTGRES_URL` names. Without the variable the PostgreSQL half says
//! so on stderr and checks nothing; `.ci/run` sets it.

use tempfile::TempDir;

use super::{Database, MissingMode, NewSite, ScratchSchema, Store};
use crate::rfid::{LocateMethod, Weighting};

/// The PostgreSQL server store tests may use, e.g. `postgres://postgres@127.0.0.1:5432/test`.
pub(super) const POSTGRES_URL_VARIABLE: &str = "TAGSIGHT_TEST_POSTGRES_URL";

/// A store on a database of its own, removed with it.
pub(super) struct TestStore {
    pub store: Store,
    _dir: Option<TempDir>,
    _schema: Option<ScratchSchema>,
}

impl TestStore {
    /// Closes the pool before the database goes.
    pub async fn finish(self) {
        self.store.close().await;
    }
}

pub(super) async fn sqlite() -> TestStore {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let store = Store::open(&Database::from(dir.path().join("t.db")))
        .await
        .expect("a fresh SQLite store");
    TestStore {
        store,
        _dir: Some(dir),
        _schema: None,
    }
}

/// A store on a fresh schema, or `None` when no server is named.
pub(super) async fn postgres() -> Option<TestStore> {
    let server = std::env::var(POSTGRES_URL_VARIABLE)
        .ok()
        .filter(|url| !url.is_empty())?;
    let schema = ScratchSchema::create(&server)
        .await
        .expect("a scratch schema on the test PostgreSQL server");
    let store = Store::open(&schema.database())
        .await
        .expect("a fresh PostgreSQL store");
    Some(TestStore {
        store,
        _dir: None,
        _schema: Some(schema),
    })
}

/// `backend_tests!(a, b)` runs `async fn a(store: &Store)` and `b` on each backend.
macro_rules! backend_tests {
    ($($name:ident),+ $(,)?) => {
        mod on_sqlite {
            $(
                #[tokio::test]
                async fn $name() {
                    let db = $crate::store::test_backends::sqlite().await;
                    super::$name(&db.store).await;
                    db.finish().await;
                }
            )+
        }

        mod on_postgres {
            $(
                #[tokio::test]
                async fn $name() {
                    let Some(db) = $crate::store::test_backends::postgres().await else {
                        eprintln!(
                            "{} is not set: {} checked on SQLite only",
                            $crate::store::test_backends::POSTGRES_URL_VARIABLE,
                            stringify!($name)
                        );
                        return;
                    };
                    super::$name(&db.store).await;
                    db.finish().await;
                }
            )+
        }
    };
}

pub(super) use backend_tests;

/// A 4 m x 3 m site with the defaults the API would give it.
pub(crate) fn new_site(name: &str) -> NewSite {
    NewSite {
        name: name.into(),
        width_m: 4.0,
        length_m: 3.0,
        default_rssi_dbm: -90.0,
        k: 4,
        weighting: Weighting::default(),
        missing: MissingMode::default(),
        window_ms: 1000,
        delta_m: None,
        method: LocateMethod::Wknn,
        change_db: None,
        fill_from_survey: true,
    }
}
