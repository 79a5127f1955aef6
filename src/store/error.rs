//! The store's error: what the API layer needs to pick a status code.

/// A failure of the persistence layer.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// A uniqueness rule that users can trip, named for the message.
    #[error("{0}")]
    Conflict(&'static str),
    /// A stored value that names nothing: an enumeration's column holding an unknown spelling.
    #[error("stored data is corrupt: {table}.{column} holds {value:?}")]
    Corrupt {
        table: &'static str,
        column: &'static str,
        value: String,
    },
    /// A JSON column that does not parse as what it stores.
    #[error("stored data is corrupt: {table}.{column} is not valid JSON")]
    CorruptJson {
        table: &'static str,
        column: &'static str,
        #[source]
        source: serde_json::Error,
    },
    #[error("database error")]
    Database(#[source] sqlx::Error),
    /// An operation the chosen backend does not offer, and what to use instead.
    #[error("{0}")]
    Unsupported(&'static str),
    #[error("migration failed")]
    Migrate(#[from] sqlx::migrate::MigrateError),
}

/// The error for a JSON column of `table` that does not parse.
pub(super) fn corrupt_json(
    table: &'static str,
    column: &'static str,
) -> impl Fn(serde_json::Error) -> StoreError {
    move |source| StoreError::CorruptJson {
        table,
        column,
        source,
    }
}

/// A uniqueness rule that users can trip, as each backend names it when it is broken.
struct UserConflict {
    /// SQLite says "UNIQUE constraint failed: <table>.<column>, …" and names no constraint.
    sqlite_columns: &'static str,
    /// PostgreSQL names the constraint: `<table>_<columns>_key` (`_pkey` for a primary key).
    postgres_constraint: &'static str,
    message: &'static str,
}

const USER_CONFLICTS: &[UserConflict] = &[
    UserConflict {
        sqlite_columns: "sites.name",
        postgres_constraint: "sites_name_key",
        message: "a site with this name already exists",
    },
    UserConflict {
        sqlite_columns: "readers.site_id, readers.name",
        postgres_constraint: "readers_site_id_name_key",
        message: "a reader with this name already exists in the site",
    },
    UserConflict {
        sqlite_columns: "objects.site_id, objects.name",
        postgres_constraint: "objects_site_id_name_key",
        message: "an object with this name already exists in the site",
    },
    UserConflict {
        sqlite_columns: "object_tags.site_id, object_tags.epc",
        postgres_constraint: "object_tags_pkey",
        message: "a tag with this EPC already belongs to an object in the site",
    },
    UserConflict {
        sqlite_columns: "cameras.site_id, cameras.name",
        postgres_constraint: "cameras_site_id_name_key",
        message: "a camera with this name already exists in the site",
    },
    UserConflict {
        sqlite_columns: "devices.site_id, devices.name",
        postgres_constraint: "devices_site_id_name_key",
        message: "a device with this name already exists in the site",
    },
    UserConflict {
        sqlite_columns: "devices.mqtt_topic",
        postgres_constraint: "devices_by_mqtt_topic",
        message: "another device already reads this MQTT topic",
    },
    UserConflict {
        sqlite_columns: "tokens.name",
        postgres_constraint: "tokens_name_key",
        message: "a token with this name already exists",
    },
];

/// The user's conflict that a unique violation reports, on either backend.
fn user_conflict(db: &dyn sqlx::error::DatabaseError) -> Option<&'static str> {
    if !db.is_unique_violation() {
        return None;
    }
    let conflict = match db.constraint() {
        Some(constraint) => USER_CONFLICTS
            .iter()
            .find(|c| c.postgres_constraint == constraint),
        None => USER_CONFLICTS
            .iter()
            .find(|c| db.message().ends_with(c.sqlite_columns)),
    };
    conflict.map(|c| c.message)
}

impl From<sqlx::Error> for StoreError {
    fn from(error: sqlx::Error) -> Self {
        if let sqlx::Error::Database(db) = &error {
            if let Some(message) = user_conflict(db.as_ref()) {
                return StoreError::Conflict(message);
            }
        }
        StoreError::Database(error)
    }
}
