//! Loading what a request names, or `NotFound`: shared by every handler and service.

use std::sync::Arc;

use super::{ServiceError, ServiceResult};
use crate::state::AppState;
use crate::store::{Device, Object, Site, StoredCamera};
use crate::tracking::SiteRuntime;

pub async fn existing_site(state: &AppState, id: i64) -> ServiceResult<Site> {
    state
        .store
        .site(id)
        .await?
        .ok_or_else(|| ServiceError::not_found("site", id))
}

/// The site's live snapshot (readers, survey, objects, parameters).
pub async fn site_runtime(state: &AppState, site_id: i64) -> ServiceResult<Arc<SiteRuntime>> {
    state
        .tracker
        .runtime(site_id)
        .await?
        .ok_or_else(|| ServiceError::not_found("site", site_id))
}

pub async fn existing_object(state: &AppState, id: i64) -> ServiceResult<Object> {
    state
        .store
        .object(id)
        .await?
        .ok_or_else(|| ServiceError::not_found("object", id))
}

pub async fn existing_camera(state: &AppState, id: i64) -> ServiceResult<StoredCamera> {
    state
        .store
        .camera(id)
        .await?
        .ok_or_else(|| ServiceError::not_found("camera", id))
}

pub async fn existing_device(state: &AppState, id: i64) -> ServiceResult<Device> {
    state
        .store
        .device(id)
        .await?
        .ok_or_else(|| ServiceError::not_found("device", id))
}
