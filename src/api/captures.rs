//! /api/v1/sites/{site}/captures: survey a reference point from live readings.

use axum::Router;
use axum::extract::State;
use axum::http::StatusCode;
use axum::routing;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::rules;
use super::validate;
use crate::service::{self, lookup};
use crate::state::AppState;
use crate::store::{Capture, DEFAULT_SURVEY, Fingerprint, NewCapture};
use crate::tracking::MAX_CAPTURE_MS;

/// The paper holds the tag still for one second at each reference point.
const DEFAULT_CAPTURE_MS: i64 = 1000;
/// Shortest capture: a reader reporting every few milliseconds still needs some to average.
const MIN_CAPTURE_MS: i64 = 10;

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateCapture {
    #[schema(value_type = validate::Epc)]
    pub epc: String,
    #[schema(minimum = -0.001, maximum = 10000.001)]
    pub x: f64,
    #[schema(minimum = -0.001, maximum = 10000.001)]
    pub y: f64,
    pub z: Option<f64>,
    #[schema(value_type = Option<validate::Name>)]
    pub survey: Option<String>,
    #[schema(minimum = 10, maximum = 60000)]
    #[serde(default, deserialize_with = "validate::whole_opt")]
    pub duration_ms: Option<i64>,
}

/// A capture with its live read count and, once done, the fingerprint it made.
#[derive(Debug, Serialize, ToSchema)]
pub struct CaptureView {
    #[serde(flatten)]
    pub capture: Capture,
    pub fingerprint: Option<Fingerprint>,
}

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/api/v1/sites/{site}/captures", routing::post(create))
        .route("/api/v1/sites/{site}/captures/{capture}", routing::get(get))
}

#[utoipa::path(operation_id = "captures_create", post, path = "/api/v1/sites/{site}/captures", tag = "captures", params(("site" = i64, Path)),
    request_body = CreateCapture,
    responses((status = 202, description = "Recording: readings of the tag arriving in the window are averaged", body = CaptureView),
              (status = 404, description = "No such site", body = Problem),
              (status = 422, description = "Invalid field", body = Problem)))]
pub async fn create(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Json(body): Json<CreateCapture>,
) -> ApiResult<(StatusCode, Json<CaptureView>)> {
    let runtime = lookup::site_runtime(&state, site_id).await?;
    if runtime.readers.is_empty() {
        return Err(ApiError::invalid(
            "the site has no readers: create them before capturing",
        ));
    }
    let capture = NewCapture {
        epc: validate::epc("epc", &body.epc)?,
        x: rules::on_site("x", body.x, runtime.site.width_m)?,
        y: rules::on_site("y", body.y, runtime.site.length_m)?,
        z: validate::finite("z", body.z.unwrap_or(0.0))?,
        survey: validate::name("survey", body.survey.as_deref().unwrap_or(DEFAULT_SURVEY))?,
        duration_ms: validate::int_in_range(
            "duration_ms",
            body.duration_ms.unwrap_or(DEFAULT_CAPTURE_MS),
            MIN_CAPTURE_MS,
            MAX_CAPTURE_MS,
        )?,
    };
    let capture = service::captures::start(&state, site_id, &capture).await?;
    Ok((
        StatusCode::ACCEPTED,
        Json(CaptureView {
            capture,
            fingerprint: None,
        }),
    ))
}

#[utoipa::path(operation_id = "captures_get", get, path = "/api/v1/sites/{site}/captures/{capture}", tag = "captures",
    params(("site" = i64, Path), ("capture" = i64, Path)),
    responses((status = 200, description = "The capture", body = CaptureView),
              (status = 404, description = "No such site or capture", body = Problem)))]
pub async fn get(
    State(state): State<AppState>,
    Path((site_id, id)): Path<(i64, i64)>,
) -> ApiResult<Json<CaptureView>> {
    let capture = service::captures::current(&state, site_id, id)
        .await?
        .ok_or_else(|| ApiError::not_found("capture", id))?;
    let fingerprint = match capture.fingerprint_id {
        Some(fid) => state.store.fingerprint(site_id, fid).await?,
        None => None,
    };
    Ok(Json(CaptureView {
        capture,
        fingerprint,
    }))
}
