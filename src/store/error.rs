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

/// Unique constraints that users can violate, by the columns SQLite names in its message.
/// SQLite reports "UNIQUE constraint failed: <table>.<column>, …" rather than a constraint name.
const USER_CONFLICTS: &[(&str, &str)] = &[
    ("sites.name", "a site with this name already exists"),
    (
        "readers.site_id, readers.name",
        "a reader with this name already exists in the site",
    ),
    (
        "objects.site_id, objects.name",
        "an object with this name already exists in the site",
    ),
    (
        "object_tags.site_id, object_tags.epc",
        "a tag with this EPC already belongs to an object in the site",
    ),
    (
        "cameras.site_id, cameras.name",
        "a camera with this name already exists in the site",
    ),
    (
        "devices.site_id, devices.name",
        "a device with this name already exists in the site",
    ),
    (
        "devices.mqtt_topic",
        "another device already reads this MQTT topic",
    ),
    ("tokens.name", "a token with this name already exists"),
];

impl From<sqlx::Error> for StoreError {
    fn from(error: sqlx::Error) -> Self {
        if let sqlx::Error::Database(db) = &error {
            if db.is_unique_violation() {
                let message = db.message();
                if let Some((_, conflict)) = USER_CONFLICTS
                    .iter()
                    .find(|(columns, _)| message.ends_with(columns))
                {
                    return StoreError::Conflict(conflict);
                }
            }
        }
        StoreError::Database(error)
    }
}
