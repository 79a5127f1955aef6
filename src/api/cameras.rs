//! /api/v1/sites/{site}/cameras and /api/v1/cameras/{camera}: calibrated RGB-D cameras.

use axum::extract::State;
use axum::http::StatusCode;
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::sites::existing_site;
use super::validate;
use crate::app::AppState;
use crate::geometry::{self, GeometryError, Intrinsics, Pose};
use crate::store::{Camera, CameraIntrinsics, NewCamera, WorldToCamera};

/// Kinect SDK depth in millimetres (DESIGN section 2).
pub const DEFAULT_DEPTH_SCALE_M: f64 = 0.001;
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

/// The geometry layer's camera for a stored one (validated again: the store is trusted data,
/// but the model must never see an invalid rotation).
pub fn camera_model(camera: &Camera) -> Result<geometry::Camera, GeometryError> {
    let i = camera.intrinsics;
    let intrinsics = Intrinsics::new(i.fx, i.fy, i.cx, i.cy, i.distortion.unwrap_or([0.0; 5]))?;
    let r = camera.world_to_camera.rotation;
    let rotation = Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    );
    let pose = Pose::new(rotation, Vector3::from(camera.world_to_camera.translation))?;
    geometry::Camera::new(camera.width, camera.height, intrinsics, pose)
}

pub async fn existing_camera(state: &AppState, id: i64) -> ApiResult<Camera> {
    state
        .store
        .camera(id)
        .await?
        .ok_or_else(|| ApiError::not_found("camera", id))
}

#[utoipa::path(operation_id = "cameras_create", post, path = "/api/v1/sites/{site}/cameras", tag = "cameras", params(("site" = i64, Path)),
    request_body = CreateCamera,
    responses((status = 201, description = "Camera created", body = Camera),
              (status = 404, description = "No such site", body = Problem),
              (status = 409, description = "Name taken in the site", body = Problem),
              (status = 422, description = "Invalid intrinsics, rotation or size", body = Problem)))]
pub async fn create(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Json(body): Json<CreateCamera>,
) -> ApiResult<(StatusCode, Json<Camera>)> {
    existing_site(&state, site_id).await?;
    for (field, value) in [("width", body.width), ("height", body.height)] {
        validate::int_in_range(field, i64::from(value), 16, i64::from(MAX_IMAGE_SIDE_PX))?;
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
    let candidate = Camera {
        id: 0,
        site_id,
        name: camera.name.clone(),
        width: camera.width,
        height: camera.height,
        intrinsics: camera.intrinsics,
        world_to_camera: camera.world_to_camera,
        depth_scale_m: camera.depth_scale_m,
        created_at: chrono::Utc::now(),
    };
    camera_model(&candidate).map_err(|e| ApiError::invalid(e.to_string()))?;
    let camera = state.store.create_camera(site_id, &camera).await?;
    Ok((StatusCode::CREATED, Json(camera)))
}

#[utoipa::path(operation_id = "cameras_list", get, path = "/api/v1/sites/{site}/cameras", tag = "cameras", params(("site" = i64, Path)),
    responses((status = 200, description = "The site's cameras", body = [Camera]),
              (status = 404, description = "No such site", body = Problem)))]
pub async fn list(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
) -> ApiResult<Json<Vec<Camera>>> {
    existing_site(&state, site_id).await?;
    Ok(Json(state.store.list_cameras(site_id).await?))
}

#[utoipa::path(operation_id = "cameras_get", get, path = "/api/v1/cameras/{camera}", tag = "cameras", params(("camera" = i64, Path)),
    responses((status = 200, description = "The camera", body = Camera),
              (status = 404, description = "No such camera", body = Problem)))]
pub async fn get(State(state): State<AppState>, Path(id): Path<i64>) -> ApiResult<Json<Camera>> {
    Ok(Json(existing_camera(&state, id).await?))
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
