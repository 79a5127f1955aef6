//! /api/v1/sites/{site}/readers: the antennas of a site.

use axum::Router;
use axum::extract::State;
use axum::http::StatusCode;
use axum::routing;
use serde::Deserialize;
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::validate;
use crate::service::lookup;
use crate::state::AppState;
use crate::store::{NewReader, Reader};

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateReader {
    /// Unique in the site; readings and fingerprints name readers by it.
    pub name: String,
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route(
            "/api/v1/sites/{site}/readers",
            routing::post(create).get(list),
        )
        .route(
            "/api/v1/sites/{site}/readers/{reader}",
            routing::delete(delete),
        )
}

#[utoipa::path(operation_id = "readers_create", post, path = "/api/v1/sites/{site}/readers", tag = "readers", params(("site" = i64, Path)), request_body = CreateReader,
    responses((status = 201, description = "Reader created", body = Reader),
              (status = 404, description = "No such site", body = Problem),
              (status = 409, description = "Name taken in the site", body = Problem),
              (status = 422, description = "Invalid field", body = Problem)))]
pub async fn create(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Json(body): Json<CreateReader>,
) -> ApiResult<(StatusCode, Json<Reader>)> {
    lookup::existing_site(&state, site_id).await?;
    let reader = NewReader {
        name: validate::name("name", &body.name)?,
        x: validate::finite("x", body.x)?,
        y: validate::finite("y", body.y)?,
        z: validate::finite("z", body.z)?,
    };
    let reader = state.store.create_reader(site_id, &reader).await?;
    state.tracker.invalidate(site_id);
    Ok((StatusCode::CREATED, Json(reader)))
}

#[utoipa::path(operation_id = "readers_list", get, path = "/api/v1/sites/{site}/readers", tag = "readers", params(("site" = i64, Path)),
    responses((status = 200, description = "The site's readers", body = [Reader]),
              (status = 404, description = "No such site", body = Problem)))]
pub async fn list(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
) -> ApiResult<Json<Vec<Reader>>> {
    lookup::existing_site(&state, site_id).await?;
    Ok(Json(state.store.list_readers(site_id).await?))
}

#[utoipa::path(operation_id = "readers_delete", delete, path = "/api/v1/sites/{site}/readers/{reader}", tag = "readers",
    params(("site" = i64, Path), ("reader" = i64, Path)),
    responses((status = 204, description = "Deleted; fingerprints keep their values but the survey ignores them"),
              (status = 404, description = "No such site or reader", body = Problem)))]
pub async fn delete(
    State(state): State<AppState>,
    Path((site_id, reader_id)): Path<(i64, i64)>,
) -> ApiResult<StatusCode> {
    lookup::existing_site(&state, site_id).await?;
    if !state.store.delete_reader(site_id, reader_id).await? {
        return Err(ApiError::not_found("reader", reader_id));
    }
    state.tracker.invalidate(site_id);
    Ok(StatusCode::NO_CONTENT)
}
