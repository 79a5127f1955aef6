//! API tokens, kept as hashes (see `auth`).

use super::backend::on_pool;
use super::text::decode_text;
use super::{Store, StoreResult, time};
use crate::auth::Role;
use chrono::{DateTime, Utc};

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

/// A token as stored, its role still text.
#[derive(sqlx::FromRow)]
struct TokenRow {
    id: i64,
    name: String,
    role: String,
    site_id: Option<i64>,
    created_at: DateTime<Utc>,
    revoked_at: Option<DateTime<Utc>>,
}

impl TryFrom<TokenRow> for StoredToken {
    type Error = super::StoreError;

    fn try_from(row: TokenRow) -> StoreResult<Self> {
        Ok(StoredToken {
            id: row.id,
            name: row.name,
            role: decode_text("tokens", "role", row.role)?,
            site_id: row.site_id,
            created_at: row.created_at,
            revoked_at: row.revoked_at,
        })
    }
}

impl Store {
    pub async fn create_token(&self, token: &NewToken) -> StoreResult<StoredToken> {
        let sql = format!(
            "INSERT INTO tokens (name, role, site_id, hash, created_at)
             VALUES ($1, $2, $3, $4, $5) RETURNING {TOKEN_COLUMNS}"
        );
        let row = on_pool!(self, |pool| sqlx::query_as::<_, TokenRow>(&sql)
            .bind(&token.name)
            .bind(token.role)
            .bind(token.site_id)
            .bind(&token.hash)
            .bind(time::now())
            .fetch_one(pool)
            .await?);
        row.try_into()
    }

    /// Every token, revoked ones included, oldest first.
    pub async fn list_tokens(&self) -> StoreResult<Vec<StoredToken>> {
        let sql = format!("SELECT {TOKEN_COLUMNS} FROM tokens ORDER BY id");
        on_pool!(self, |pool| sqlx::query_as::<_, TokenRow>(&sql)
            .fetch_all(pool)
            .await?)
        .into_iter()
        .map(StoredToken::try_from)
        .collect()
    }

    /// The unrevoked token with this hash.
    pub async fn active_token(&self, hash: &str) -> StoreResult<Option<StoredToken>> {
        let sql =
            format!("SELECT {TOKEN_COLUMNS} FROM tokens WHERE hash = $1 AND revoked_at IS NULL");
        on_pool!(self, |pool| sqlx::query_as::<_, TokenRow>(&sql)
            .bind(hash)
            .fetch_optional(pool)
            .await?)
        .map(StoredToken::try_from)
        .transpose()
    }

    /// Whether any token was ever created (revoked ones count): authentication is then on.
    pub async fn has_tokens(&self) -> StoreResult<bool> {
        Ok(on_pool!(self, |pool| sqlx::query_scalar::<_, bool>(
            "SELECT EXISTS (SELECT 1 FROM tokens)"
        )
        .fetch_one(pool)
        .await?))
    }

    /// Revokes the token named `name`; false if there is no such unrevoked token.
    pub async fn revoke_token(&self, name: &str) -> StoreResult<bool> {
        let revoked = on_pool!(self, |pool| sqlx::query(
            "UPDATE tokens SET revoked_at = $1 WHERE name = $2 AND revoked_at IS NULL"
        )
        .bind(time::now())
        .bind(name)
        .execute(pool)
        .await?
        .rows_affected());
        Ok(revoked > 0)
    }
}

#[cfg(test)]
mod tests {
    use super::super::StoreError;
    use super::super::test_backends::backend_tests;
    use super::*;

    fn new_token(name: &str, role: Role, site_id: Option<i64>) -> NewToken {
        NewToken {
            name: name.into(),
            role,
            site_id,
            hash: crate::auth::token_hash(name),
        }
    }

    async fn a_revoked_token_stops_working_and_still_counts(store: &Store) {
        assert!(!store.has_tokens().await.unwrap());
        let admin = store
            .create_token(&new_token("me", Role::Admin, None))
            .await
            .unwrap();
        let device = store
            .create_token(&new_token("dock", Role::Device, Some(7)))
            .await
            .unwrap();
        assert!(store.has_tokens().await.unwrap());
        assert_eq!(device.site_id, Some(7));
        assert_eq!(device.revoked_at, None);
        let hash = crate::auth::token_hash("me");
        assert_eq!(
            store.active_token(&hash).await.unwrap(),
            Some(admin.clone())
        );

        assert!(store.revoke_token("me").await.unwrap());
        assert!(!store.revoke_token("me").await.unwrap());
        assert_eq!(store.active_token(&hash).await.unwrap(), None);
        assert!(store.has_tokens().await.unwrap());
        let listed = store.list_tokens().await.unwrap();
        assert_eq!(listed.len(), 2);
        let revoked_at = listed[0].revoked_at.expect("revoked");
        assert!(revoked_at >= admin.created_at);
        assert_eq!(revoked_at.timestamp_subsec_nanos() % 1000, 0);
        assert_eq!(listed[1], device);
    }

    async fn a_second_token_of_the_same_name_is_a_conflict(store: &Store) {
        store
            .create_token(&new_token("me", Role::Admin, None))
            .await
            .unwrap();
        let mut again = new_token("me", Role::Viewer, None);
        again.hash = crate::auth::token_hash("another");
        assert!(matches!(
            store.create_token(&again).await,
            Err(StoreError::Conflict(
                "a token with this name already exists"
            ))
        ));
    }

    backend_tests!(
        a_revoked_token_stops_working_and_still_counts,
        a_second_token_of_the_same_name_is_a_conflict
    );
}
