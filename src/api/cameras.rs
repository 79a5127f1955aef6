//! /api/v1/sites/{site}/cameras and /api/v1/cameras/{camera}: calibrated RGB-D cameras.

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
use crate::store::{CameraIntrinsics, NewCamera, StoredCamera, WorldToCamera};

/// Metres per depth unit unless given: the Kinect SDK reports depth in millimetres.
pub const DEFAULT_DEPTH_SCALE_M: f64 = 0.001;
/// Smallest image side accepted: one HOG block (16 px), below which nothing can be detected.
pub const MIN_IMAGE_SIDE_PX: u32 = 16;
/// Largest image side accepted; beyond any RGB-D sensor we know of.
pub const MAX_IMAGE_SIDE_PX: u32 = 4096;

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateCamera {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub intrinsics: CameraIntrinsics,
    pub world_to_camera: WorldToCamera,
    pub depth_scale_m: Option<f64>,
}

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route(
            "/api/v1/sites/{site}/cameras",
            routing::post(create).get(list),
        )
        .route("/api/v1/cameras/{camera}", routing::get(get).delete(delete))
}

#[utoipa::path(operation_id = "cameras_create", post, path = "/api/v1/sites/{site}/cameras", tag = "cameras", params(("site" = i64, Path)),
    request_body = CreateCamera,
    responses((status = 201, description = "Camera created", body = StoredCamera),
              (status = 404, description = "No such site", body = Problem),
              (status = 409, description = "Name taken in the site", body = Problem),
              (status = 422, description = "Invalid intrinsics, rotation or size", body = Problem)))]
pub async fn create(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Json(body): Json<CreateCamera>,
) -> ApiResult<(StatusCode, Json<StoredCamera>)> {
    lookup::existing_site(&state, site_id).await?;
    for (field, value) in [("width", body.width), ("height", body.height)] {
        validate::int_in_range(
            field,
            i64::from(value),
            i64::from(MIN_IMAGE_SIDE_PX),
            i64::from(MAX_IMAGE_SIDE_PX),
        )?;
    }
    let camera = NewCamera {
        name: validate::name("name", &body.name)?,
        width: body.width,
        height: body.height,
        intrinsics: body.intrinsics,
        world_to_camera: body.world_to_camera,
        depth_scale_m: validate::in_range(
            "depth_scale_m",
            body.depth_scale_m.unwrap_or(DEFAULT_DEPTH_SCALE_M),
            1e-6,
            1.0,
        )?,
    };
    camera.model()?;
    let camera = state.store.create_camera(site_id, &camera).await?;
    Ok((StatusCode::CREATED, Json(camera)))
}

#[utoipa::path(operation_id = "cameras_list", get, path = "/api/v1/sites/{site}/cameras", tag = "cameras", params(("site" = i64, Path)),
    responses((status = 200, description = "The site's cameras", body = [StoredCamera]),
              (status = 404, description = "No such site", body = Problem)))]
pub async fn list(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
) -> ApiResult<Json<Vec<StoredCamera>>> {
    lookup::existing_site(&state, site_id).await?;
    Ok(Json(state.store.list_cameras(site_id).await?))
}

#[utoipa::path(operation_id = "cameras_get", get, path = "/api/v1/cameras/{camera}", tag = "cameras", params(("camera" = i64, Path)),
    responses((status = 200, description = "The camera", body = StoredCamera),
              (status = 404, description = "No such camera", body = Problem)))]
pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<i64>,
) -> ApiResult<Json<StoredCamera>> {
    Ok(Json(lookup::existing_camera(&state, id).await?))
}

#[utoipa::path(operation_id = "cameras_delete", delete, path = "/api/v1/cameras/{camera}", tag = "cameras", params(("camera" = i64, Path)),
    responses((status = 204, description = "Deleted with its frames"),
              (status = 404, description = "No such camera", body = Problem)))]
pub async fn delete(State(state): State<AppState>, Path(id): Path<i64>) -> ApiResult<StatusCode> {
    if !state.store.delete_camera(id).await? {
        return Err(ApiError::not_found("camera", id));
    }
    Ok(StatusCode::NO_CONTENT)
}
