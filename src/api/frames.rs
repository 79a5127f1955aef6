//! Frames: RGB-D uploads through the fused pipeline, and their results.

use axum::Router;
use axum::extract::multipart::{Multipart, MultipartError, MultipartRejection};
use axum::extract::{DefaultBodyLimit, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing;
use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::extract::{Json, Path, Query};
use super::problem::{ApiError, ApiResult, Problem};
use super::validate;
use crate::fusion::pipeline::Mode;
use crate::service::frames::{self, FrameResult, FrameUpload, StoredResult, Submitted};
use crate::service::lookup;
use crate::state::AppState;
use crate::store::TextEnum;

/// A 640x480 RGB PNG is about 1 MB and its 16-bit depth about 0.6 MB; 1920x1080 pairs fit too.
const FRAME_BODY_LIMIT: usize = 32 * 1024 * 1024;

#[derive(Debug, Deserialize, IntoParams)]
pub struct FrameQuery {
    /// Answer with the result (200) instead of 202 at once.
    pub wait: Option<bool>,
    /// `fused` (default), `rgb` (whole image, no RFID) or `rfid` (no vision).
    #[param(value_type = Option<Mode>)]
    pub mode: Option<String>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct FrameAccepted {
    pub frame_id: i64,
}

/// A multipart body cut off at the limit is too large; any other failure is malformed.
fn multipart_problem(error: MultipartError) -> ApiError {
    if error.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::PayloadTooLarge(format!("the frame is larger than {FRAME_BODY_LIMIT} bytes"))
    } else {
        error.into()
    }
}

async fn read_upload(mut multipart: Multipart) -> ApiResult<FrameUpload> {
    let (mut rgb, mut depth, mut captured_at) = (None, None, None);
    while let Some(field) = multipart.next_field().await.map_err(multipart_problem)? {
        let name = field.name().unwrap_or("").to_owned();
        let bytes = field.bytes().await.map_err(multipart_problem)?;
        match name.as_str() {
            "rgb" => rgb = Some(bytes),
            "depth" => depth = Some(bytes),
            "timestamp" => {
                let text = std::str::from_utf8(&bytes)
                    .map_err(|_| ApiError::invalid("timestamp must be text"))?;
                let parsed = DateTime::parse_from_rfc3339(text.trim()).map_err(|e| {
                    ApiError::invalid(format!("timestamp: {e} (RFC 3339 expected)"))
                })?;
                captured_at = Some(parsed.with_timezone(&Utc));
            }
            other => {
                return Err(ApiError::invalid(format!(
                    "unknown form field {other:?}: send rgb, depth and timestamp"
                )));
            }
        }
    }
    Ok(FrameUpload {
        rgb: rgb.ok_or_else(|| ApiError::invalid("the rgb image is missing"))?,
        depth,
        captured_at: match captured_at {
            Some(at) => {
                let now_ms = Utc::now().timestamp_millis();
                validate::not_future("timestamp", at.timestamp_millis(), now_ms)?;
                at
            }
            None => Utc::now(),
        },
    })
}

/// This resource's routes; its upload route carries its own body limit.
pub fn router() -> Router<AppState> {
    Router::new()
        .route(
            "/api/v1/cameras/{camera}/frames",
            routing::post(upload).layer(DefaultBodyLimit::max(FRAME_BODY_LIMIT)),
        )
        .route(
            "/api/v1/cameras/{camera}/frames/latest",
            routing::get(latest),
        )
        .route("/api/v1/cameras/{camera}/frames/{frame}", routing::get(get))
        .route(
            "/api/v1/cameras/{camera}/frames/{frame}/rgb",
            routing::get(rgb),
        )
}

#[utoipa::path(operation_id = "frames_upload", post, path = "/api/v1/cameras/{camera}/frames", tag = "frames",
    params(("camera" = i64, Path), FrameQuery),
    request_body(content = String, description = "multipart/form-data: `rgb` (PNG or JPEG, the camera's size), `depth` (optional 16-bit PNG), `timestamp` (optional RFC 3339)",
        content_type = "multipart/form-data"),
    responses((status = 200, description = "With wait=true: the result", body = FrameResult),
              (status = 202, description = "Queued", body = FrameAccepted),
              (status = 400, description = "Malformed multipart body", body = Problem),
              (status = 404, description = "No such camera", body = Problem),
              (status = 413, description = "Body too large", body = Problem),
              (status = 415, description = "Not multipart, or an image neither PNG nor JPEG", body = Problem),
              (status = 422, description = "Wrong image size, 8-bit depth, truncated image, bad mode", body = Problem),
              (status = 503, description = "The worker queue is full; retry after the Retry-After seconds", body = Problem)))]
pub async fn upload(
    State(state): State<AppState>,
    Path(camera_id): Path<i64>,
    Query(query): Query<FrameQuery>,
    multipart: Result<Multipart, MultipartRejection>,
) -> ApiResult<Response> {
    let camera = lookup::existing_camera(&state, camera_id).await?;
    let mode = match &query.mode {
        Some(mode) => Mode::parse_field("mode", mode)?,
        None => Mode::default(),
    };
    let upload = read_upload(multipart?).await?;
    let camera_id = camera.id;
    let pending = match frames::submit_anywhere(&state, camera, mode, upload).await? {
        Submitted::Here(pending) => pending,
        Submitted::Forwarded { frame_id } if query.wait.unwrap_or(false) => {
            let json = frames::wait_stored(&state, camera_id, frame_id).await?;
            return Ok(([(header::CONTENT_TYPE, "application/json")], json).into_response());
        }
        Submitted::Forwarded { frame_id } => {
            return Ok((StatusCode::ACCEPTED, Json(FrameAccepted { frame_id })).into_response());
        }
    };
    if query.wait.unwrap_or(false) {
        return Ok(Json(pending.finish().await?).into_response());
    }
    let frame_id = pending.frame_id();
    pending.finish_in_background();
    Ok((StatusCode::ACCEPTED, Json(FrameAccepted { frame_id })).into_response())
}

#[utoipa::path(operation_id = "frames_get", get, path = "/api/v1/cameras/{camera}/frames/{frame}", tag = "frames",
    params(("camera" = i64, Path), ("frame" = i64, Path)),
    responses((status = 200, description = "The frame's result (status queued until processed)", body = FrameResult),
              (status = 404, description = "No such camera or frame", body = Problem)))]
pub async fn get(
    State(state): State<AppState>,
    Path((camera_id, frame_id)): Path<(i64, i64)>,
) -> ApiResult<Response> {
    Ok(
        match frames::stored_result(&state, camera_id, frame_id).await? {
            StoredResult::Finished(json) => {
                ([(header::CONTENT_TYPE, "application/json")], json).into_response()
            }
            StoredResult::Pending(result) => Json(result).into_response(),
        },
    )
}

#[utoipa::path(operation_id = "frames_latest", get, path = "/api/v1/cameras/{camera}/frames/latest", tag = "frames",
    params(("camera" = i64, Path)),
    responses((status = 200, description = "The result of the camera's newest processed frame, as its frame event carried it", body = FrameResult),
              (status = 404, description = "No such camera, or no frame processed yet", body = Problem)))]
pub async fn latest(
    State(state): State<AppState>,
    Path(camera_id): Path<i64>,
) -> ApiResult<Response> {
    let json = frames::latest_result(&state, camera_id).await?;
    Ok(([(header::CONTENT_TYPE, "application/json")], json).into_response())
}

#[utoipa::path(operation_id = "frames_rgb", get, path = "/api/v1/cameras/{camera}/frames/{frame}/rgb", tag = "frames",
    params(("camera" = i64, Path), ("frame" = i64, Path)),
    responses((status = 200, description = "The uploaded image of one of the camera's latest frames", content_type = "image/png"),
              (status = 404, description = "No such frame, or no longer kept", body = Problem)))]
pub async fn rgb(
    State(state): State<AppState>,
    Path((camera_id, frame_id)): Path<(i64, i64)>,
) -> ApiResult<Response> {
    let (image, content_type) = frames::kept_image(&state, camera_id, frame_id)?;
    Ok(([(header::CONTENT_TYPE, content_type)], image).into_response())
}
