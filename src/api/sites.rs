//! /api/v1/sites: create, list, read, patch and delete sites.

use axum::extract::State;
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::validate;
use crate::app::AppState;
use crate::store::{NewSite, Site, SitePatch};

pub const WEIGHTINGS: &[&str] = &["idw", "uniform", "paper"];
pub const MISSING_MODES: &[&str] = &["penalty", "fill"];

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateSite {
    pub name: String,
    pub width_m: f64,
    pub length_m: f64,
    /// RSSI standing for "not heard" in `fill` mode (the paper's -90 dBm).
    pub default_rssi_dbm: Option<f64>,
    /// Neighbours averaged by WKNN.
    pub k: Option<i64>,
    /// `idw` (default), `uniform` or `paper`.
    pub weighting: Option<String>,
    /// `penalty` (default: compare shared readers, penalise one-sided ones) or `fill`.
    pub missing: Option<String>,
    pub window_ms: Option<i64>,
    /// Fixed RoS half-width; null or absent = derived from the survey by leave-one-out.
    pub delta_m: Option<f64>,
}

#[derive(Debug, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct UpdateSite {
    pub name: Option<String>,
    pub width_m: Option<f64>,
    pub length_m: Option<f64>,
    pub default_rssi_dbm: Option<f64>,
    pub k: Option<i64>,
    pub weighting: Option<String>,
    pub missing: Option<String>,
    pub window_ms: Option<i64>,
    /// A number fixes delta; `null` returns to the derived value.
    #[serde(default, deserialize_with = "validate::double_option")]
    #[schema(value_type = Option<f64>)]
    pub delta_m: Option<Option<f64>>,
}

/// A site with the RoS half-width in force.
#[derive(Debug, Serialize, ToSchema)]
pub struct SiteView {
    #[serde(flatten)]
    pub site: Site,
    /// Leave-one-out p90 error of the survey, clamped (DESIGN section 4); null until the survey
    /// has two positions.
    pub derived_delta_m: Option<f64>,
    /// `delta_m` if fixed, else the derived value, else the paper's 1.04 m.
    pub effective_delta_m: f64,
}

fn check_site(site: &Site) -> ApiResult<()> {
    validate::name("name", &site.name)?;
    validate::in_range("width_m", site.width_m, 0.1, 10_000.0)?;
    validate::in_range("length_m", site.length_m, 0.1, 10_000.0)?;
    validate::rssi("default_rssi_dbm", site.default_rssi_dbm)?;
    validate::int_in_range("k", site.k, 1, 100)?;
    validate::one_of("weighting", &site.weighting, WEIGHTINGS)?;
    validate::one_of("missing", &site.missing, MISSING_MODES)?;
    validate::int_in_range("window_ms", site.window_ms, 1, 600_000)?;
    if let Some(delta) = site.delta_m {
        validate::in_range("delta_m", delta, 0.01, 10_000.0)?;
    }
    Ok(())
}

pub async fn site_view(state: &AppState, site: Site) -> ApiResult<SiteView> {
    let runtime = state.runtime(site.id).await?;
    let derived_delta_m = match runtime.cached_derived_delta_m() {
        Some(derived) => derived,
        None => tokio::task::spawn_blocking(move || runtime.derived_delta_m())
            .await
            .map_err(ApiError::internal)?,
    };
    let effective_delta_m = site
        .delta_m
        .or(derived_delta_m)
        .unwrap_or(crate::tracking::PAPER_DELTA_M);
    Ok(SiteView {
        site,
        derived_delta_m,
        effective_delta_m,
    })
}

/// Loads a site or answers 404.
pub async fn existing_site(state: &AppState, id: i64) -> ApiResult<Site> {
    state
        .store
        .site(id)
        .await?
        .ok_or_else(|| ApiError::not_found("site", id))
}

#[utoipa::path(operation_id = "sites_create", post, path = "/api/v1/sites", tag = "sites", request_body = CreateSite,
    responses((status = 201, description = "Site created", body = SiteView),
              (status = 409, description = "Name taken", body = Problem),
              (status = 422, description = "Invalid field", body = Problem)))]
pub async fn create(
    State(state): State<AppState>,
    Json(body): Json<CreateSite>,
) -> ApiResult<(StatusCode, Json<SiteView>)> {
    let new = NewSite {
        name: validate::name("name", &body.name)?,
        width_m: body.width_m,
        length_m: body.length_m,
        default_rssi_dbm: body.default_rssi_dbm.unwrap_or(-90.0),
        k: body.k.unwrap_or(4),
        weighting: body.weighting.unwrap_or_else(|| "idw".to_owned()),
        missing: body.missing.unwrap_or_else(|| "penalty".to_owned()),
        window_ms: body.window_ms.unwrap_or(1000),
        delta_m: body.delta_m,
    };
    let candidate = Site {
        id: 0,
        name: new.name.clone(),
        width_m: new.width_m,
        length_m: new.length_m,
        default_rssi_dbm: new.default_rssi_dbm,
        k: new.k,
        weighting: new.weighting.clone(),
        missing: new.missing.clone(),
        window_ms: new.window_ms,
        delta_m: new.delta_m,
        created_at: chrono::Utc::now(),
    };
    check_site(&candidate)?;
    let site = state.store.create_site(&new).await?;
    Ok((StatusCode::CREATED, Json(site_view(&state, site).await?)))
}

#[utoipa::path(operation_id = "sites_list", get, path = "/api/v1/sites", tag = "sites",
    responses((status = 200, description = "All sites", body = [SiteView])))]
pub async fn list(State(state): State<AppState>) -> ApiResult<Json<Vec<SiteView>>> {
    let mut views = Vec::new();
    for site in state.store.list_sites().await? {
        views.push(site_view(&state, site).await?);
    }
    Ok(Json(views))
}

#[utoipa::path(operation_id = "sites_get", get, path = "/api/v1/sites/{site}", tag = "sites", params(("site" = i64, Path)),
    responses((status = 200, description = "The site", body = SiteView),
              (status = 404, description = "No such site", body = Problem)))]
pub async fn get(State(state): State<AppState>, Path(id): Path<i64>) -> ApiResult<Json<SiteView>> {
    let site = existing_site(&state, id).await?;
    Ok(Json(site_view(&state, site).await?))
}

#[utoipa::path(operation_id = "sites_update", patch, path = "/api/v1/sites/{site}", tag = "sites", params(("site" = i64, Path)), request_body = UpdateSite,
    responses((status = 200, description = "The updated site", body = SiteView),
              (status = 404, description = "No such site", body = Problem),
              (status = 409, description = "Name taken", body = Problem),
              (status = 422, description = "Invalid field", body = Problem)))]
pub async fn update(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    Json(body): Json<UpdateSite>,
) -> ApiResult<Json<SiteView>> {
    let mut site = existing_site(&state, id).await?;
    let patch = SitePatch {
        name: body.name.map(|n| n.trim().to_owned()),
        width_m: body.width_m,
        length_m: body.length_m,
        default_rssi_dbm: body.default_rssi_dbm,
        k: body.k,
        weighting: body.weighting,
        missing: body.missing,
        window_ms: body.window_ms,
        delta_m: body.delta_m,
    };
    patch.apply(&mut site);
    check_site(&site)?;
    let site = state.store.update_site(&site).await?;
    state.tracker.invalidate(id);
    Ok(Json(site_view(&state, site).await?))
}

#[utoipa::path(operation_id = "sites_delete", delete, path = "/api/v1/sites/{site}", tag = "sites", params(("site" = i64, Path)),
    responses((status = 204, description = "Deleted with everything in it"),
              (status = 404, description = "No such site", body = Problem)))]
pub async fn delete(State(state): State<AppState>, Path(id): Path<i64>) -> ApiResult<StatusCode> {
    let objects: Vec<i64> = state
        .store
        .list_objects(id, None)
        .await?
        .iter()
        .map(|o| o.id)
        .collect();
    if !state.store.delete_site(id).await? {
        return Err(ApiError::not_found("site", id));
    }
    state.tracker.forget_site(id, &objects);
    Ok(StatusCode::NO_CONTENT)
}

/// The site's delta in force, computing the derived one off the async threads when needed.
pub async fn effective_delta_m(
    runtime: &std::sync::Arc<crate::tracking::SiteRuntime>,
) -> ApiResult<f64> {
    if runtime.site.delta_m.is_none() && runtime.cached_derived_delta_m().is_none() {
        let runtime = runtime.clone();
        tokio::task::spawn_blocking(move || runtime.derived_delta_m())
            .await
            .map_err(ApiError::internal)?;
    }
    Ok(runtime.delta_m_or_default())
}
