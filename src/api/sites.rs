//! /api/v1/sites: create, list, read, patch and delete sites.

use axum::Router;
use axum::extract::State;
use axum::http::StatusCode;
use axum::routing;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::references::{ReaderOffsetView, offset_views};
use super::rules::{self, DEFAULT_K, DEFAULT_RSSI_DBM, DEFAULT_WINDOW_MS};
use super::settings::parse_choice;
use super::validate;
use crate::rfid::{LocateMethod, Weighting};
use crate::service::tuning::{self, TuneReport};
use crate::service::{lookup, sites};
use crate::state::AppState;
use crate::store::{MissingMode, NewSite, Site, SitePatch};

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateSite {
    #[schema(value_type = validate::Name)]
    pub name: String,
    #[schema(minimum = 0.1, maximum = 10000.0)]
    pub width_m: f64,
    #[schema(minimum = 0.1, maximum = 10000.0)]
    pub length_m: f64,
    /// RSSI standing for "not heard" in `fill` mode (the paper's -90 dBm).
    #[schema(minimum = -120.0, maximum = 0.0)]
    pub default_rssi_dbm: Option<f64>,
    /// Neighbours averaged by WKNN.
    #[schema(minimum = 1, maximum = 100)]
    #[serde(default, deserialize_with = "validate::whole_opt")]
    pub k: Option<i64>,
    /// `idw` (default), `uniform` or `paper`.
    #[schema(value_type = Option<Weighting>)]
    pub weighting: Option<String>,
    /// `penalty` (default: compare shared readers, penalise one-sided ones) or `fill`.
    #[schema(value_type = Option<MissingMode>)]
    pub missing: Option<String>,
    #[schema(minimum = 1, maximum = 600000)]
    #[serde(default, deserialize_with = "validate::whole_opt")]
    pub window_ms: Option<i64>,
    /// Fixed RoS half-width; null or absent = derived from the survey by leave-one-out.
    #[schema(minimum = 0.01, maximum = 10000.0)]
    pub delta_m: Option<f64>,
    /// `wknn` (default: weighted k nearest reference points) or `field` (the interpolated
    /// per-reader field, located by maximum likelihood on a fine grid).
    #[schema(value_type = Option<LocateMethod>)]
    pub method: Option<String>,
    /// The tracker's RSSI change threshold, dB; absent = the tracker's default.
    #[schema(minimum = 0.5, maximum = 30.0)]
    pub change_db: Option<f64>,
}

#[derive(Debug, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct UpdateSite {
    #[schema(value_type = Option<validate::Name>)]
    pub name: Option<String>,
    #[schema(minimum = 0.1, maximum = 10000.0)]
    pub width_m: Option<f64>,
    #[schema(minimum = 0.1, maximum = 10000.0)]
    pub length_m: Option<f64>,
    #[schema(minimum = -120.0, maximum = 0.0)]
    pub default_rssi_dbm: Option<f64>,
    #[schema(minimum = 1, maximum = 100)]
    #[serde(default, deserialize_with = "validate::whole_opt")]
    pub k: Option<i64>,
    #[schema(value_type = Option<Weighting>)]
    pub weighting: Option<String>,
    #[schema(value_type = Option<MissingMode>)]
    pub missing: Option<String>,
    #[schema(minimum = 1, maximum = 600000)]
    #[serde(default, deserialize_with = "validate::whole_opt")]
    pub window_ms: Option<i64>,
    /// A number fixes delta; `null` returns to the derived value.
    #[serde(default, deserialize_with = "validate::double_option")]
    #[schema(value_type = Option<f64>, minimum = 0.01, maximum = 10000.0)]
    pub delta_m: Option<Option<f64>>,
    #[schema(value_type = Option<LocateMethod>)]
    pub method: Option<String>,
    /// A number fixes the tracker's change threshold; `null` returns to the default.
    #[serde(default, deserialize_with = "validate::double_option")]
    #[schema(value_type = Option<f64>, minimum = 0.5, maximum = 30.0)]
    pub change_db: Option<Option<f64>>,
}

/// A site with the RoS half-width in force.
#[derive(Debug, Serialize, ToSchema)]
pub struct SiteView {
    #[serde(flatten)]
    pub site: Site,
    /// Leave-one-out p90 error of the survey, clamped to between the survey's grid cell and half
    /// the floor's diagonal; null until the survey has two positions.
    pub derived_delta_m: Option<f64>,
    /// `delta_m` if fixed, else the derived value, else the paper's 1.04 m.
    pub effective_delta_m: f64,
    /// Each reader's drift since the survey, measured by the site's reference tags (empty
    /// until one is heard); applied offsets correct live readings before matching.
    pub reader_offsets: Vec<ReaderOffsetView>,
}

async fn site_view(state: &AppState, site: Site) -> ApiResult<SiteView> {
    let delta = sites::site_delta(state, site.id).await?;
    let runtime = lookup::site_runtime(state, site.id).await?;
    let offsets = state.tracker.reader_offsets(site.id);
    Ok(SiteView {
        site,
        derived_delta_m: delta.derived_m,
        effective_delta_m: delta.effective_m,
        reader_offsets: offset_views(&runtime, &offsets),
    })
}

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/api/v1/sites", routing::post(create).get(list))
        .route(
            "/api/v1/sites/{site}",
            routing::get(get).patch(update).delete(delete),
        )
        .route("/api/v1/sites/{site}/tune", routing::post(tune))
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
        default_rssi_dbm: body.default_rssi_dbm.unwrap_or(DEFAULT_RSSI_DBM),
        k: body.k.unwrap_or(DEFAULT_K),
        weighting: parse_choice("weighting", body.weighting.as_deref())?.unwrap_or_default(),
        missing: parse_choice("missing", body.missing.as_deref())?.unwrap_or_default(),
        window_ms: body.window_ms.unwrap_or(DEFAULT_WINDOW_MS),
        delta_m: body.delta_m,
        method: parse_choice("method", body.method.as_deref())?.unwrap_or_default(),
        change_db: body.change_db,
        fill_from_survey: body.default_rssi_dbm.is_none(),
    };
    let candidate = Site {
        id: 0,
        name: new.name.clone(),
        width_m: new.width_m,
        length_m: new.length_m,
        default_rssi_dbm: new.default_rssi_dbm,
        k: new.k,
        weighting: new.weighting,
        missing: new.missing,
        window_ms: new.window_ms,
        delta_m: new.delta_m,
        method: new.method,
        change_db: new.change_db,
        fill_from_survey: new.fill_from_survey,
        created_at: chrono::Utc::now(),
    };
    rules::check_site(&candidate)?;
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
    let site = lookup::existing_site(&state, id).await?;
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
    let mut site = lookup::existing_site(&state, id).await?;
    let patch = SitePatch {
        name: body.name.map(|n| n.trim().to_owned()),
        width_m: body.width_m,
        length_m: body.length_m,
        default_rssi_dbm: body.default_rssi_dbm,
        k: body.k,
        weighting: parse_choice("weighting", body.weighting.as_deref())?,
        missing: parse_choice("missing", body.missing.as_deref())?,
        window_ms: body.window_ms,
        delta_m: body.delta_m,
        method: parse_choice("method", body.method.as_deref())?,
        change_db: body.change_db,
    };
    patch.apply(&mut site);
    rules::check_site(&site)?;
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
    if let Some(mqtt) = &state.mqtt {
        for &object in &objects {
            mqtt.object_deleted(id, object);
        }
        // Its devices went with it (a cascade): their topics are read no more.
        mqtt.devices_changed();
    }
    Ok(StatusCode::NO_CONTENT)
}

#[utoipa::path(operation_id = "sites_tune", post, path = "/api/v1/sites/{site}/tune", tag = "sites", params(("site" = i64, Path)),
    responses((status = 200, description = "The best settings found, applied, with the error before and after", body = TuneReport),
              (status = 404, description = "No such site", body = Problem),
              (status = 422, description = "No survey to tune on", body = Problem)))]
pub async fn tune(
    State(state): State<AppState>,
    Path(id): Path<i64>,
) -> ApiResult<Json<TuneReport>> {
    Ok(Json(tuning::tune(&state, id).await?))
}
