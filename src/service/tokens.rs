//! Token administration for the CLI: create (the token is returned once), list, revoke.
//! Works on a bare [`Store`], so it runs beside a live server on the same database file.

use super::{ServiceError, ServiceResult};
use crate::auth::{Role, generate_token, token_hash};
use crate::store::{NewToken, Store, StoredToken};

/// Longest token name: a label for people, like other names.
pub const MAX_NAME_LEN: usize = 100;

/// Creates a token; the second value is the token itself, which nothing keeps.
pub async fn create(
    store: &Store,
    role: Role,
    name: &str,
    site_id: Option<i64>,
) -> ServiceResult<(StoredToken, String)> {
    let name = name.trim();
    if name.is_empty() || name.chars().count() > MAX_NAME_LEN {
        return Err(ServiceError::invalid(format!(
            "name must be 1 to {MAX_NAME_LEN} characters"
        )));
    }
    match (role, site_id) {
        (Role::Device, None) => {
            return Err(ServiceError::invalid(
                "a device token needs --site: it may only feed that site",
            ));
        }
        (Role::Device, Some(site)) => {
            if store.site(site).await?.is_none() {
                return Err(ServiceError::not_found("site", site));
            }
        }
        (other, Some(_)) => {
            return Err(ServiceError::invalid(format!(
                "--site is for device tokens; a {} token is not bound to a site",
                other.as_str()
            )));
        }
        (_, None) => {}
    }
    let token = generate_token();
    let stored = store
        .create_token(&NewToken {
            name: name.to_owned(),
            role,
            site_id,
            hash: token_hash(&token),
        })
        .await?;
    Ok((stored, token))
}

pub async fn list(store: &Store) -> ServiceResult<Vec<StoredToken>> {
    Ok(store.list_tokens().await?)
}

pub async fn revoke(store: &Store, name: &str) -> ServiceResult<()> {
    if store.revoke_token(name.trim()).await? {
        Ok(())
    } else {
        Err(ServiceError::NotFound(format!(
            "no unrevoked token is named {name:?}"
        )))
    }
}
