//! API tokens, kept as hashes (see `auth`).

use chrono::{DateTime, Utc};
use sqlx::Row;

use super::text::decode_text;
use super::{Store, StoreResult};
use crate::auth::Role;

/// A token as stored: never the token itself.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredToken {
    pub id: i64,
    pub name: String,
    pub role: Role,
    /// The site a device token is bound to.
    pub site_id: Option<i64>,
    pub created_at: DateTime<Utc>,
    pub revoked_at: Option<DateTime<Utc>>,
}

#[derive(Debug, Clone)]
pub struct NewToken {
    pub name: String,
    pub role: Role,
    pub site_id: Option<i64>,
    /// `auth::token_hash` of the token.
    pub hash: String,
}

const TOKEN_COLUMNS: &str = "id, name, role, site_id, created_at, revoked_at";

fn token_from_row(row: &sqlx::sqlite::SqliteRow) -> StoreResult<StoredToken> {
    Ok(StoredToken {
        id: row.try_get("id")?,
        name: row.try_get("name")?,
        role: decode_text("tokens", "role", row.try_get("role")?)?,
        site_id: row.try_get("site_id")?,
        created_at: row.try_get("created_at")?,
        revoked_at: row.try_get("revoked_at")?,
    })
}

impl Store {
    pub async fn create_token(&self, token: &NewToken) -> StoreResult<StoredToken> {
        let row = sqlx::query(&format!(
            "INSERT INTO tokens (name, role, site_id, hash, created_at)
             VALUES ($1, $2, $3, $4, $5) RETURNING {TOKEN_COLUMNS}"
        ))
        .bind(&token.name)
        .bind(token.role)
        .bind(token.site_id)
        .bind(&token.hash)
        .bind(Utc::now())
        .fetch_one(&self.pool)
        .await?;
        token_from_row(&row)
    }

    /// Every token, revoked ones included, oldest first.
    pub async fn list_tokens(&self) -> StoreResult<Vec<StoredToken>> {
        let rows = sqlx::query(&format!("SELECT {TOKEN_COLUMNS} FROM tokens ORDER BY id"))
            .fetch_all(&self.pool)
            .await?;
        rows.iter().map(token_from_row).collect()
    }

    /// The unrevoked token with this hash.
    pub async fn active_token(&self, hash: &str) -> StoreResult<Option<StoredToken>> {
        let row = sqlx::query(&format!(
            "SELECT {TOKEN_COLUMNS} FROM tokens WHERE hash = $1 AND revoked_at IS NULL"
        ))
        .bind(hash)
        .fetch_optional(&self.pool)
        .await?;
        row.as_ref().map(token_from_row).transpose()
    }

    /// Whether any token was ever created (revoked ones count): authentication is then on.
    pub async fn has_tokens(&self) -> StoreResult<bool> {
        let row = sqlx::query("SELECT EXISTS (SELECT 1 FROM tokens) AS any_token")
            .fetch_one(&self.pool)
            .await?;
        Ok(row.try_get::<bool, _>("any_token")?)
    }

    /// Revokes the token named `name`; false if there is no such unrevoked token.
    pub async fn revoke_token(&self, name: &str) -> StoreResult<bool> {
        let result =
            sqlx::query("UPDATE tokens SET revoked_at = $1 WHERE name = $2 AND revoked_at IS NULL")
                .bind(Utc::now())
                .bind(name)
                .execute(&self.pool)
                .await?;
        Ok(result.rows_affected() > 0)
    }
}
