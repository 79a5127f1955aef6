//! /api/v1/sites/{site}/captures: survey a reference point from live readings.

use axum::Router;
use axum::extract::State;
use axum::http::StatusCode;
use axum::routing;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::validate;
use crate::service::lookup;
use crate::state::AppState;
use crate::store::{Capture, CaptureStatus, DEFAULT_SURVEY, Fingerprint, NewCapture};

/// The paper holds the tag still for one second at each reference point.
const DEFAULT_CAPTURE_MS: i64 = 1000;
/// Shortest capture: a reader reporting every few milliseconds still needs some to average.
const MIN_CAPTURE_MS: i64 = 10;
/// Longest capture: nobody holds a tag still for more than a minute.
const MAX_CAPTURE_MS: i64 = 60_000;

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateCapture {
    pub epc: String,
    pub x: f64,
    pub y: f64,
    pub z: Option<f64>,
    pub survey: Option<String>,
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
        x: validate::in_range("x", body.x, 0.0, runtime.site.width_m)?,
        y: validate::in_range("y", body.y, 0.0, runtime.site.length_m)?,
        z: validate::finite("z", body.z.unwrap_or(0.0))?,
        survey: validate::name("survey", body.survey.as_deref().unwrap_or(DEFAULT_SURVEY))?,
        duration_ms: validate::int_in_range(
            "duration_ms",
            body.duration_ms.unwrap_or(DEFAULT_CAPTURE_MS),
            MIN_CAPTURE_MS,
            MAX_CAPTURE_MS,
        )?,
    };
    let capture = state.store.create_capture(site_id, &capture).await?;
    state.tracker.begin_capture(site_id, &capture);
    let tracker = state.tracker.clone();
    let running = capture.clone();
    tokio::spawn(async move {
        let id = running.id;
        if let Err(error) = tracker.run_capture(running).await {
            tracing::error!(capture = id, error = %error, "capture could not be stored");
        }
    });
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
    let mut capture = state
        .store
        .capture(site_id, id)
        .await?
        .ok_or_else(|| ApiError::not_found("capture", id))?;
    if capture.status == CaptureStatus::Recording {
        if let Some(reads) = state.tracker.capture_reads(site_id, id) {
            capture.reads = reads as i64;
        }
    }
    let fingerprint = match capture.fingerprint_id {
        Some(fid) => state.store.fingerprint(site_id, fid).await?,
        None => None,
    };
    Ok(Json(CaptureView {
        capture,
        fingerprint,
    }))
}
