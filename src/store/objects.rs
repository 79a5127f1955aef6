//! Tagged objects: what a user asks for, with the tags it carries and its size.

use std::collections::HashMap;

use chrono::{DateTime, Utc};
use serde::Serialize;
use utoipa::ToSchema;

use super::backend::{Tx, on_pool, on_tx};
use super::{Store, StoreResult, time};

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

/// An object as stored, without its tags.
#[derive(sqlx::FromRow)]
struct ObjectRow {
    id: i64,
    site_id: i64,
    name: String,
    width_m: f64,
    height_m: f64,
    window_width: i64,
    window_height: i64,
    created_at: DateTime<Utc>,
}

impl ObjectRow {
    fn with_tags(self, tags: Vec<String>) -> Object {
        Object {
            id: self.id,
            site_id: self.site_id,
            name: self.name,
            tags,
            width_m: self.width_m,
            height_m: self.height_m,
            window: Window {
                width: self.window_width as u32,
                height: self.window_height as u32,
            },
            created_at: self.created_at,
        }
    }
}

/// Inserts an object and its tags in `tx`.
pub(super) async fn insert_object(
    tx: &mut Tx,
    site_id: i64,
    object: &NewObject,
) -> StoreResult<Object> {
    let sql = format!(
        "INSERT INTO objects (site_id, name, width_m, height_m, window_width, window_height, created_at)
         VALUES ($1, $2, $3, $4, $5, $6, $7) RETURNING {OBJECT_COLUMNS}"
    );
    let row = on_tx!(tx, |conn| {
        let row = sqlx::query_as::<_, ObjectRow>(&sql)
            .bind(site_id)
            .bind(&object.name)
            .bind(object.width_m)
            .bind(object.height_m)
            .bind(i64::from(object.window.width))
            .bind(i64::from(object.window.height))
            .bind(time::now())
            .fetch_one(&mut *conn)
            .await?;
        for epc in &object.tags {
            sqlx::query("INSERT INTO object_tags (site_id, epc, object_id) VALUES ($1, $2, $3)")
                .bind(site_id)
                .bind(epc)
                .bind(row.id)
                .execute(&mut *conn)
                .await?;
        }
        row
    });
    Ok(row.with_tags(object.tags.clone()))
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
        let sql = format!("SELECT {OBJECT_COLUMNS} FROM objects WHERE site_id = $1 ORDER BY id");
        let rows = on_pool!(self, |pool| sqlx::query_as::<_, ObjectRow>(&sql)
            .bind(site_id)
            .fetch_all(pool)
            .await?);
        let mut tags = self.tags_by_object(site_id).await?;
        Ok(rows
            .into_iter()
            .filter(|row| name.is_none_or(|n| same_name(&row.name, n)))
            .map(|row| {
                let tags = tags.remove(&row.id).unwrap_or_default();
                row.with_tags(tags)
            })
            .collect())
    }

    /// Objects of every site, optionally only those with this name (in any case): "where is my
    /// guitar" without naming a site.
    pub async fn objects_named(&self, name: Option<&str>) -> StoreResult<Vec<Object>> {
        let sites: Vec<i64> = on_pool!(self, |pool| sqlx::query_scalar(
            "SELECT id FROM sites ORDER BY id"
        )
        .fetch_all(pool)
        .await?);
        let mut objects = Vec::new();
        for site_id in sites {
            objects.extend(self.list_objects(site_id, name).await?);
        }
        Ok(objects)
    }

    pub async fn object(&self, id: i64) -> StoreResult<Option<Object>> {
        let sql = format!("SELECT {OBJECT_COLUMNS} FROM objects WHERE id = $1");
        let Some(row) = on_pool!(self, |pool| sqlx::query_as::<_, ObjectRow>(&sql)
            .bind(id)
            .fetch_optional(pool)
            .await?)
        else {
            return Ok(None);
        };
        let tags: Vec<String> = on_pool!(self, |pool| sqlx::query_scalar(
            "SELECT epc FROM object_tags WHERE object_id = $1 ORDER BY epc"
        )
        .bind(id)
        .fetch_all(pool)
        .await?);
        Ok(Some(row.with_tags(tags)))
    }

    pub async fn delete_object(&self, id: i64) -> StoreResult<bool> {
        let deleted = on_pool!(self, |pool| sqlx::query(
            "DELETE FROM objects WHERE id = $1"
        )
        .bind(id)
        .execute(pool)
        .await?
        .rows_affected());
        Ok(deleted > 0)
    }

    async fn tags_by_object(&self, site_id: i64) -> StoreResult<HashMap<i64, Vec<String>>> {
        let rows: Vec<(i64, String)> = on_pool!(self, |pool| sqlx::query_as(
            "SELECT object_id, epc FROM object_tags WHERE site_id = $1 ORDER BY epc"
        )
        .bind(site_id)
        .fetch_all(pool)
        .await?);
        let mut tags: HashMap<i64, Vec<String>> = HashMap::new();
        for (object_id, epc) in rows {
            tags.entry(object_id).or_default().push(epc);
        }
        Ok(tags)
    }
}

#[cfg(test)]
mod tests {
    use super::super::StoreError;
    use super::super::test_backends::{backend_tests, new_site};
    use super::*;

    fn new_object(name: &str, tags: &[&str]) -> NewObject {
        NewObject {
            name: name.into(),
            tags: tags.iter().map(|t| (*t).to_owned()).collect(),
            width_m: 0.4,
            height_m: 1.25,
            window: Window {
                width: 32,
                height: u32::MAX,
            },
        }
    }

    async fn objects_are_found_by_name_in_any_case_with_their_tags(store: &Store) {
        let home = store.create_site(&new_site("home")).await.unwrap().id;
        let shop = store.create_site(&new_site("shop")).await.unwrap().id;
        let guitar = store
            .create_object(home, &new_object("Gitarre Ü", &["E2", "E1"]))
            .await
            .unwrap();
        let other = store
            .create_object(shop, &new_object("gitarre ü", &["E1"]))
            .await
            .unwrap();
        store
            .create_object(home, &new_object("cup", &[]))
            .await
            .unwrap();
        let mut stored = store.object(guitar.id).await.unwrap().unwrap();
        assert_eq!(stored.tags, ["E1", "E2"]);
        stored.tags = guitar.tags.clone();
        assert_eq!(stored, guitar);
        assert_eq!(stored.window.height, u32::MAX);
        let found: Vec<i64> = store
            .objects_named(Some(" GITARRE ü "))
            .await
            .unwrap()
            .iter()
            .map(|o| o.id)
            .collect();
        assert_eq!(found, [guitar.id, other.id]);
        assert_eq!(store.list_objects(home, None).await.unwrap().len(), 2);
    }

    /// A failed object leaves nothing behind: neither the object nor its first tags.
    async fn a_tag_already_taken_in_the_site_is_a_conflict_and_nothing_lands(store: &Store) {
        let home = store.create_site(&new_site("home")).await.unwrap().id;
        store
            .create_object(home, &new_object("guitar", &["E1"]))
            .await
            .unwrap();
        let refused = store
            .create_object(home, &new_object("cup", &["E9", "E1"]))
            .await
            .unwrap_err();
        assert!(
            matches!(
                refused,
                StoreError::Conflict(
                    "a tag with this EPC already belongs to an object in the site"
                )
            ),
            "{refused:?}"
        );
        let names: Vec<String> = store
            .list_objects(home, None)
            .await
            .unwrap()
            .into_iter()
            .map(|o| o.name)
            .collect();
        assert_eq!(names, ["guitar"]);
        store
            .create_object(home, &new_object("cup", &["E9"]))
            .await
            .unwrap();
        assert!(matches!(
            store.create_object(home, &new_object("cup", &[])).await,
            Err(StoreError::Conflict(
                "an object with this name already exists in the site"
            ))
        ));
    }

    backend_tests!(
        objects_are_found_by_name_in_any_case_with_their_tags,
        a_tag_already_taken_in_the_site_is_a_conflict_and_nothing_lands
    );
}
