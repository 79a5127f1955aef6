//! Teaching from live frames: samples drawn on a kept frame, and the proposals made from frames
//! around confident RFID fixes, accepted or rejected with one request each.

use axum::Router;
use axum::extract::State;
use axum::extract::rejection::JsonRejection;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing;
use serde::Deserialize;
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::validate;
use crate::fusion::teaching::ProposedView;
use crate::service::detectors::MIN_SAMPLE_SIDE_PX;
use crate::service::teaching::{self, ProposalView, SampleBox};
use crate::state::AppState;
use crate::store::{SampleCounts, SampleLabel};

/// A box on the frame's RGB image, pixels from its top-left corner.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BoxInput {
    #[serde(deserialize_with = "validate::whole")]
    pub x: i64,
    #[serde(deserialize_with = "validate::whole")]
    pub y: i64,
    #[schema(minimum = 4)]
    #[serde(deserialize_with = "validate::whole")]
    pub width: i64,
    #[schema(minimum = 4)]
    #[serde(deserialize_with = "validate::whole")]
    pub height: i64,
}

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FrameSampleRequest {
    /// The object the box shows (or, with `negative`, does not show).
    pub object: i64,
    pub label: SampleLabel,
    /// Must lie inside the frame's image.
    #[serde(rename = "box")]
    pub rect: BoxInput,
}

#[derive(Debug, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AcceptRequest {
    /// The view to store the crop as; absent = the one the proposal suggests.
    pub label: Option<ProposedView>,
}

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route(
            "/api/v1/cameras/{camera}/frames/{frame}/samples",
            routing::post(sample_from_frame),
        )
        .route(
            "/api/v1/objects/{object}/proposals",
            routing::get(list_proposals),
        )
        .route(
            "/api/v1/objects/{object}/proposals/{proposal}",
            routing::delete(reject),
        )
        .route(
            "/api/v1/objects/{object}/proposals/{proposal}/image",
            routing::get(proposal_image),
        )
        .route(
            "/api/v1/objects/{object}/proposals/{proposal}/accept",
            routing::post(accept),
        )
}

/// A box side of at least [`MIN_SAMPLE_SIDE_PX`], naming `box.<field>` otherwise.
fn side(field: &str, value: i64) -> ApiResult<i64> {
    let min = i64::from(MIN_SAMPLE_SIDE_PX);
    if value < min {
        return Err(ApiError::invalid(format!(
            "box.{field} must be at least {min} pixels, got {value}"
        )));
    }
    Ok(value)
}

#[utoipa::path(operation_id = "teaching_sample_from_frame", post, path = "/api/v1/cameras/{camera}/frames/{frame}/samples", tag = "teaching",
    params(("camera" = i64, Path), ("frame" = i64, Path)),
    request_body = FrameSampleRequest,
    responses((status = 201, description = "The box's crop is stored as the object's sample; its sample counts", body = SampleCounts),
              (status = 404, description = "No such camera, frame or object", body = Problem),
              (status = 422, description = "A box outside the frame or too small, an object of another site, or a frame whose images are no longer kept", body = Problem)))]
pub async fn sample_from_frame(
    State(state): State<AppState>,
    Path((camera_id, frame_id)): Path<(i64, i64)>,
    Json(request): Json<FrameSampleRequest>,
) -> ApiResult<(StatusCode, Json<SampleCounts>)> {
    let rect = SampleBox {
        x: request.rect.x,
        y: request.rect.y,
        width: side("width", request.rect.width)?,
        height: side("height", request.rect.height)?,
    };
    let counts = teaching::sample_from_frame(
        &state,
        camera_id,
        frame_id,
        request.object,
        request.label,
        rect,
    )
    .await?;
    Ok((StatusCode::CREATED, Json(counts)))
}

#[utoipa::path(operation_id = "teaching_list_proposals", get, path = "/api/v1/objects/{object}/proposals", tag = "teaching",
    params(("object" = i64, Path)),
    responses((status = 200, description = "Pending proposals, newest first", body = [ProposalView]),
              (status = 404, description = "No such object", body = Problem)))]
pub async fn list_proposals(
    State(state): State<AppState>,
    Path(object_id): Path<i64>,
) -> ApiResult<Json<Vec<ProposalView>>> {
    Ok(Json(teaching::proposals(&state, object_id).await?))
}

#[utoipa::path(operation_id = "teaching_proposal_image", get, path = "/api/v1/objects/{object}/proposals/{proposal}/image", tag = "teaching",
    params(("object" = i64, Path), ("proposal" = i64, Path)),
    responses((status = 200, description = "The proposed crop", content_type = "image/png"),
              (status = 404, description = "No such object or proposal", body = Problem)))]
pub async fn proposal_image(
    State(state): State<AppState>,
    Path((object_id, proposal_id)): Path<(i64, i64)>,
) -> ApiResult<Response> {
    let png = teaching::proposal_image(&state, object_id, proposal_id).await?;
    Ok(([(header::CONTENT_TYPE, "image/png")], png).into_response())
}

#[utoipa::path(operation_id = "teaching_accept_proposal", post, path = "/api/v1/objects/{object}/proposals/{proposal}/accept", tag = "teaching",
    params(("object" = i64, Path), ("proposal" = i64, Path)),
    request_body(content = Option<AcceptRequest>, description = "Optional; without a body the suggested view is used"),
    responses((status = 201, description = "Stored as the object's positive sample and removed from the proposals; its sample counts", body = SampleCounts),
              (status = 404, description = "No such object or proposal", body = Problem)))]
pub async fn accept(
    State(state): State<AppState>,
    Path((object_id, proposal_id)): Path<(i64, i64)>,
    body: Result<Option<axum::Json<Option<AcceptRequest>>>, JsonRejection>,
) -> ApiResult<(StatusCode, Json<SampleCounts>)> {
    // No body, `null` (which the schema allows) and `{}` all mean the suggested view.
    let request = body?.and_then(|json| json.0).unwrap_or_default();
    let counts = teaching::accept(&state, object_id, proposal_id, request.label).await?;
    Ok((StatusCode::CREATED, Json(counts)))
}

#[utoipa::path(operation_id = "teaching_reject_proposal", delete, path = "/api/v1/objects/{object}/proposals/{proposal}", tag = "teaching",
    params(("object" = i64, Path), ("proposal" = i64, Path)),
    responses((status = 204, description = "Rejected and removed"),
              (status = 404, description = "No such object or proposal", body = Problem)))]
pub async fn reject(
    State(state): State<AppState>,
    Path((object_id, proposal_id)): Path<(i64, i64)>,
) -> ApiResult<StatusCode> {
    teaching::reject(&state, object_id, proposal_id).await?;
    Ok(StatusCode::NO_CONTENT)
}
