//! A throwaway PostgreSQL schema, for tests: each test gets an empty schema of its own on a
//! shared server, so tests run in parallel, and the schema is dropped with everything in it when
//! the value is, also when the test panics.

use std::sync::atomic::{AtomicU64, Ordering};

use sqlx::{Connection, PgConnection};

use super::{Database, StoreResult};

/// Told apart within one process; the process id tells processes apart.
static NEXT: AtomicU64 = AtomicU64::new(0);

/// An empty schema on a PostgreSQL server, dropped (`CASCADE`) on drop.
#[derive(Debug)]
pub struct ScratchSchema {
    server: String,
    name: String,
}

impl ScratchSchema {
    /// Creates a new schema on the server at `server` (a `postgres://` URL).
    pub async fn create(server: &str) -> StoreResult<Self> {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let name = format!(
            "tagsight_test_{}_{}_{nanos}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        );
        let mut conn = PgConnection::connect(server).await?;
        sqlx::query(&format!("CREATE SCHEMA {name}"))
            .execute(&mut conn)
            .await?;
        conn.close().await?;
        Ok(Self {
            server: server.to_owned(),
            name,
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// The server's URL with this schema first on every connection's search path, so the
    /// store's tables and its migration history are created in it.
    pub fn database(&self) -> Database {
        let separator = if self.server.contains('?') { '&' } else { '?' };
        Database::Postgres(format!(
            "{}{separator}options[search_path]={}",
            self.server, self.name
        ))
    }
}

impl Drop for ScratchSchema {
    /// Drops the schema from a thread of its own: drop cannot wait on the caller's runtime,
    /// which may be the one running the test.
    fn drop(&mut self) {
        let server = self.server.clone();
        let name = self.name.clone();
        let dropped = std::thread::spawn(move || {
            let runtime = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()?;
            runtime.block_on(async {
                let mut conn = PgConnection::connect(&server).await?;
                // A connection left inside a transaction would hold its locks for ever.
                sqlx::query("SET lock_timeout = '10s'")
                    .execute(&mut conn)
                    .await?;
                sqlx::query(&format!("DROP SCHEMA IF EXISTS {name} CASCADE"))
                    .execute(&mut conn)
                    .await?;
                conn.close().await
            })?;
            Ok::<(), Box<dyn std::error::Error + Send + Sync>>(())
        })
        .join();
        match dropped {
            Ok(Ok(())) => {}
            Ok(Err(error)) => eprintln!("could not drop the scratch schema {}: {error}", self.name),
            Err(_) => eprintln!("dropping the scratch schema {} panicked", self.name),
        }
    }
}
