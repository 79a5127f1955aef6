//! Tagged objects: what a user asks for, with the tags it carries and its size.

use std::collections::HashMap;

use chrono::{DateTime, Utc};
use serde::Serialize;
use sqlx::{Row, SqliteConnection};
use utoipa::ToSchema;

use super::{Store, StoreResult};

/// The detector window in pixels (the paper's 32 x 80).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
pub struct Window {
    pub width: u32,
    pub height: u32,
}

#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Object {
    pub id: i64,
    pub site_id: i64,
    pub name: String,
    pub tags: Vec<String>,
    pub width_m: f64,
    pub height_m: f64,
    pub window: Window,
    pub created_at: DateTime<Utc>,
}

#[derive(Debug, Clone)]
pub struct NewObject {
    pub name: String,
    pub tags: Vec<String>,
    pub width_m: f64,
    pub height_m: f64,
    pub window: Window,
}

const OBJECT_COLUMNS: &str =
    "id, site_id, name, width_m, height_m, window_width, window_height, created_at";

fn object_from_row(row: &sqlx::sqlite::SqliteRow, tags: Vec<String>) -> StoreResult<Object> {
    Ok(Object {
        id: row.try_get("id")?,
        site_id: row.try_get("site_id")?,
        name: row.try_get("name")?,
        tags,
        width_m: row.try_get("width_m")?,
        height_m: row.try_get("height_m")?,
        window: Window {
            width: row.try_get::<i64, _>("window_width")? as u32,
            height: row.try_get::<i64, _>("window_height")? as u32,
        },
        created_at: row.try_get("created_at")?,
    })
}

/// Inserts an object and its tags on `conn`, which the caller has in a transaction.
pub(super) async fn insert_object(
    conn: &mut SqliteConnection,
    site_id: i64,
    object: &NewObject,
) -> StoreResult<Object> {
    let row = sqlx::query(&format!(
            "INSERT INTO objects (site_id, name, width_m, height_m, window_width, window_height, created_at)
             VALUES ($1, $2, $3, $4, $5, $6, $7) RETURNING {OBJECT_COLUMNS}"
        ))
        .bind(site_id)
        .bind(&object.name)
        .bind(object.width_m)
        .bind(object.height_m)
        .bind(i64::from(object.window.width))
        .bind(i64::from(object.window.height))
        .bind(Utc::now())
        .fetch_one(&mut *conn)
        .await?;
    let id: i64 = row.try_get("id")?;
    for epc in &object.tags {
        sqlx::query("INSERT INTO object_tags (site_id, epc, object_id) VALUES ($1, $2, $3)")
            .bind(site_id)
            .bind(epc)
            .bind(id)
            .execute(&mut *conn)
            .await?;
    }
    object_from_row(&row, object.tags.clone())
}

/// Names match as a person types them: case and surrounding space do not count. SQLite's
/// NOCASE folds ASCII only, so this is done here.
fn same_name(stored: &str, asked: &str) -> bool {
    stored.trim().to_lowercase() == asked.trim().to_lowercase()
}

impl Store {
    /// Creates the object and its tags in one transaction.
    pub async fn create_object(&self, site_id: i64, object: &NewObject) -> StoreResult<Object> {
        let mut tx = self.pool.begin().await?;
        let object = insert_object(&mut tx, site_id, object).await?;
        tx.commit().await?;
        Ok(object)
    }

    /// The site's objects, optionally only those with the given name (in any case).
    pub async fn list_objects(&self, site_id: i64, name: Option<&str>) -> StoreResult<Vec<Object>> {
        let rows = sqlx::query(&format!(
            "SELECT {OBJECT_COLUMNS} FROM objects WHERE site_id = $1 ORDER BY id"
        ))
        .bind(site_id)
        .fetch_all(&self.pool)
        .await?;
        let mut tags = self.tags_by_object(site_id).await?;
        let mut objects = Vec::new();
        for row in &rows {
            let stored: String = row.try_get("name")?;
            if !name.is_none_or(|n| same_name(&stored, n)) {
                continue;
            }
            let id: i64 = row.try_get("id")?;
            objects.push(object_from_row(row, tags.remove(&id).unwrap_or_default())?);
        }
        Ok(objects)
    }

    /// Objects of every site, optionally only those with this name (in any case): "where is my
    /// guitar" without naming a site.
    pub async fn objects_named(&self, name: Option<&str>) -> StoreResult<Vec<Object>> {
        let sites: Vec<i64> = sqlx::query_scalar("SELECT id FROM sites ORDER BY id")
            .fetch_all(&self.pool)
            .await?;
        let mut objects = Vec::new();
        for site_id in sites {
            objects.extend(self.list_objects(site_id, name).await?);
        }
        Ok(objects)
    }

    pub async fn object(&self, id: i64) -> StoreResult<Option<Object>> {
        let Some(row) = sqlx::query(&format!(
            "SELECT {OBJECT_COLUMNS} FROM objects WHERE id = $1"
        ))
        .bind(id)
        .fetch_optional(&self.pool)
        .await?
        else {
            return Ok(None);
        };
        let tags =
            sqlx::query_scalar("SELECT epc FROM object_tags WHERE object_id = $1 ORDER BY epc")
                .bind(id)
                .fetch_all(&self.pool)
                .await?;
        object_from_row(&row, tags).map(Some)
    }

    pub async fn delete_object(&self, id: i64) -> StoreResult<bool> {
        let result = sqlx::query("DELETE FROM objects WHERE id = $1")
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(result.rows_affected() > 0)
    }

    async fn tags_by_object(&self, site_id: i64) -> StoreResult<HashMap<i64, Vec<String>>> {
        let rows =
            sqlx::query("SELECT object_id, epc FROM object_tags WHERE site_id = $1 ORDER BY epc")
                .bind(site_id)
                .fetch_all(&self.pool)
                .await?;
        let mut tags: HashMap<i64, Vec<String>> = HashMap::new();
        for row in rows {
            tags.entry(row.try_get("object_id")?)
                .or_default()
                .push(row.try_get("epc")?);
        }
        Ok(tags)
    }
}
