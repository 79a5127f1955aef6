//! POST /api/v1/sites/{site}/readings: RSSI readings in tagsight's own JSON.

use axum::Router;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::StatusCode;
use axum::routing;
use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::validate;
use crate::metrics::ReadingSource;
use crate::service::{lookup, readings};
use crate::state::AppState;
use crate::tracking::{IngestSummary, LiveReading, SiteRuntime};

/// Most readings in one request; a reader doing 130 reads/s fills this in over a minute.
pub const MAX_READINGS_PER_REQUEST: usize = 10_000;

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ReadingInput {
    #[schema(value_type = validate::Epc)]
    pub epc: String,
    /// Reader name.
    pub reader: String,
    #[schema(minimum = -120.0, maximum = 0.0)]
    pub rssi_dbm: f64,
    /// When the reader saw the tag (RFC 3339); defaults to arrival. Windows use this clock.
    pub timestamp: Option<DateTime<Utc>>,
    /// The RF channel the reader hopped to (0-based), where it reports one.
    #[schema(minimum = 0, maximum = 65535)]
    pub channel_index: Option<u16>,
    /// The backscatter phase, radians: readers report [0, 2π); up to 6.3 is taken.
    #[schema(minimum = 0.0, maximum = 6.3)]
    pub phase_rad: Option<f64>,
    /// The reader's Doppler estimate, Hz: a moving tag shifts it, which ends stillness.
    #[schema(minimum = -2048.0, maximum = 2048.0)]
    pub doppler_hz: Option<f64>,
}

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ReadingsBatch {
    #[schema(max_items = 10000)]
    pub readings: Vec<ReadingInput>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct ReadingsAccepted {
    /// Readings of the site's objects' tags that their tracks used; in a cluster, on an
    /// instance that passed the batch to the site's owner, every reading of an object's tag.
    pub accepted: usize,
    /// Readings of tags that belong to no object (recorded only by survey captures).
    pub unknown_epc: usize,
    /// Readings not used: late for a moving track's window.
    pub dropped: usize,
}

impl From<IngestSummary> for ReadingsAccepted {
    fn from(summary: IngestSummary) -> Self {
        Self {
            accepted: summary.accepted,
            unknown_epc: summary.unknown_epc,
            dropped: summary.dropped,
        }
    }
}

/// Checks every reading; one bad reading rejects the batch so that no partial batch lands.
pub fn check_readings(
    runtime: &SiteRuntime,
    inputs: &[ReadingInput],
) -> ApiResult<Vec<LiveReading>> {
    if inputs.len() > MAX_READINGS_PER_REQUEST {
        return Err(ApiError::PayloadTooLarge(format!(
            "at most {MAX_READINGS_PER_REQUEST} readings per request, got {}",
            inputs.len()
        )));
    }
    let now_ms = Utc::now().timestamp_millis();
    inputs
        .iter()
        .enumerate()
        .map(|(i, input)| {
            let reader = runtime.reader_index(&input.reader).ok_or_else(|| {
                ApiError::invalid(format!(
                    "readings[{i}].reader: unknown reader {:?}",
                    input.reader
                ))
            })?;
            let timestamp_ms = input.timestamp.map_or(now_ms, |t| t.timestamp_millis());
            Ok(LiveReading {
                epc: validate::epc(&format!("readings[{i}].epc"), &input.epc)?,
                reader,
                rssi_dbm: validate::rssi(&format!("readings[{i}].rssi_dbm"), input.rssi_dbm)?,
                timestamp_ms: validate::not_future(
                    &format!("readings[{i}].timestamp"),
                    timestamp_ms,
                    now_ms,
                )?,
                doppler_hz: input
                    .doppler_hz
                    .map(|d| validate::doppler(&format!("readings[{i}].doppler_hz"), d))
                    .transpose()?,
                channel_index: input.channel_index,
                phase_rad: input
                    .phase_rad
                    .map(|p| validate::phase(&format!("readings[{i}].phase_rad"), p))
                    .transpose()?,
            })
        })
        .collect()
}

/// A full batch of `MAX_READINGS_PER_REQUEST` readings, at about 150 bytes each in JSON.
const READINGS_BODY_LIMIT: usize = 2 * 1024 * 1024;

/// This resource's routes; the batch route carries its own body limit.
pub fn router() -> Router<AppState> {
    Router::new().route(
        "/api/v1/sites/{site}/readings",
        routing::post(post).layer(DefaultBodyLimit::max(READINGS_BODY_LIMIT)),
    )
}

#[utoipa::path(operation_id = "readings_post", post, path = "/api/v1/sites/{site}/readings", tag = "readings", params(("site" = i64, Path)),
    request_body = ReadingsBatch,
    responses((status = 202, description = "Readings accepted", body = ReadingsAccepted),
              (status = 400, description = "Malformed JSON", body = Problem),
              (status = 404, description = "No such site", body = Problem),
              (status = 413, description = "Too many readings", body = Problem),
              (status = 422, description = "Invalid EPC or RSSI, unknown reader, or a timestamp more than 5 s ahead; nothing was accepted", body = Problem),
              (status = 503, description = "In a cluster: the readings could not be passed to the instance that runs the site; retry after the Retry-After seconds", body = Problem)))]
pub async fn post(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Json(body): Json<ReadingsBatch>,
) -> ApiResult<(StatusCode, Json<ReadingsAccepted>)> {
    let runtime = lookup::site_runtime(&state, site_id).await?;
    let readings = check_readings(&runtime, &body.readings)?;
    let summary = readings::ingest(&state, &runtime, &readings).await?;
    state
        .metrics
        .readings_from(ReadingSource::Json, summary.accepted as u64);
    Ok((StatusCode::ACCEPTED, Json(summary.into())))
}
