//! Detector training: sample upload, training in the worker pool, versioned models.

use axum::Router;
use axum::extract::multipart::{Multipart, MultipartRejection};
use axum::extract::{DefaultBodyLimit, State};
use axum::http::StatusCode;
use axum::routing;
use serde::Deserialize;
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::validate;
use crate::service::detectors::{self, DetectorSummary, Pyramid};
use crate::service::lookup;
use crate::state::AppState;
use crate::store::{SampleCounts, SampleLabel, SampleOrigin, TextEnum};

/// Upload bodies of many training images; 330 positives and 600 scenes as PNG fit well.
const SAMPLES_BODY_LIMIT: usize = 256 * 1024 * 1024;
/// The SVM costs a request may fix: beyond these the solver either ignores the data or cannot
/// converge.
const MIN_C: f64 = 1e-6;
const MAX_C: f64 = 1e6;

#[derive(Debug, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TrainRequest {
    /// SVM cost; absent = chosen by 5-fold cross-validation.
    #[schema(minimum = 0.000001, maximum = 1000000.0)]
    pub c: Option<f64>,
    /// How frames are searched: `exact` (the default, OpenCV's pyramid bit for bit) or `fast`
    /// (exact once per octave, the levels between approximated).
    pub pyramid: Option<Pyramid>,
}

/// This resource's routes; its upload route carries its own body limit.
pub fn router() -> Router<AppState> {
    Router::new()
        .route(
            "/api/v1/objects/{object}/samples",
            routing::post(add_samples).layer(DefaultBodyLimit::max(SAMPLES_BODY_LIMIT)),
        )
        .route(
            "/api/v1/objects/{object}/detector/train",
            routing::post(train),
        )
        .route("/api/v1/objects/{object}/detector", routing::get(get))
}

#[utoipa::path(operation_id = "detectors_add_samples", post, path = "/api/v1/objects/{object}/samples", tag = "detectors", params(("object" = i64, Path)),
    request_body(content = String, description = "multipart/form-data: `label` (frontal, side or negative) then one or more `image` parts (PNG or JPEG); positives are resized to the window, negatives may be whole scenes",
        content_type = "multipart/form-data"),
    responses((status = 201, description = "Stored; the object's sample counts", body = SampleCounts),
              (status = 400, description = "Malformed multipart body", body = Problem),
              (status = 404, description = "No such object", body = Problem),
              (status = 415, description = "Not multipart, or an image neither PNG nor JPEG", body = Problem),
              (status = 422, description = "Missing or unknown label, no image, corrupt image", body = Problem)))]
pub async fn add_samples(
    State(state): State<AppState>,
    Path(object_id): Path<i64>,
    multipart: Result<Multipart, MultipartRejection>,
) -> ApiResult<(StatusCode, Json<SampleCounts>)> {
    lookup::existing_object(&state, object_id).await?;
    let mut multipart = multipart?;
    let mut label = None;
    let mut images = Vec::new();
    while let Some(field) = multipart.next_field().await? {
        let name = field.name().unwrap_or("").to_owned();
        let bytes = field.bytes().await?;
        match name.as_str() {
            "label" => {
                let text = String::from_utf8_lossy(&bytes).trim().to_owned();
                label = Some(SampleLabel::parse_field("label", &text)?);
            }
            "image" => images.push(bytes),
            other => {
                return Err(ApiError::invalid(format!(
                    "unknown form field {other:?}: send label and image"
                )));
            }
        }
    }
    let label =
        label.ok_or_else(|| ApiError::invalid("label is missing: frontal, side or negative"))?;
    if images.is_empty() {
        return Err(ApiError::invalid("no image part"));
    }
    let counts =
        detectors::add_samples(&state, object_id, label, SampleOrigin::Upload, images).await?;
    Ok((StatusCode::CREATED, Json(counts)))
}

#[utoipa::path(operation_id = "detectors_train", post, path = "/api/v1/objects/{object}/detector/train", tag = "detectors", params(("object" = i64, Path)),
    request_body = TrainRequest,
    responses((status = 200, description = "Trained and stored as the newest version", body = DetectorSummary),
              (status = 404, description = "No such object", body = Problem),
              (status = 422, description = "Samples missing for a view, or invalid C", body = Problem),
              (status = 503, description = "The worker queue is full", body = Problem)))]
pub async fn train(
    State(state): State<AppState>,
    Path(object_id): Path<i64>,
    Json(request): Json<TrainRequest>,
) -> ApiResult<Json<DetectorSummary>> {
    let object = lookup::existing_object(&state, object_id).await?;
    let c = request
        .c
        .map(|c| validate::in_range("c", c, MIN_C, MAX_C))
        .transpose()?;
    let pyramid = request.pyramid.unwrap_or_default();
    Ok(Json(detectors::train(&state, &object, c, pyramid).await?))
}

#[utoipa::path(operation_id = "detectors_get", get, path = "/api/v1/objects/{object}/detector", tag = "detectors", params(("object" = i64, Path)),
    responses((status = 200, description = "The newest detector's summary", body = DetectorSummary),
              (status = 404, description = "No such object, or not trained yet", body = Problem)))]
pub async fn get(
    State(state): State<AppState>,
    Path(object_id): Path<i64>,
) -> ApiResult<Json<DetectorSummary>> {
    lookup::existing_object(&state, object_id).await?;
    Ok(Json(detectors::summary(&state, object_id).await?))
}
