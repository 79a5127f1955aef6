//! Impinj IoT tag events, webhook or NDJSON: to a site (the event's hostname picks the device)
//! or to one device (`/api/v1/devices/{device}/impinj`, no hostname match needed).

use std::collections::HashMap;

use axum::Router;
use axum::body::Bytes;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::routing;
use serde::Serialize;
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use crate::ingest::impinj::{self, TagEvent};
use crate::metrics::ReadingSource;
use crate::service::{self, lookup};
use crate::state::AppState;
use crate::store::Device;
use crate::tracking::SiteRuntime;

/// An R700 posting a few seconds of 130 reads/s (about 400 bytes an event) stays far below
/// this; 10 000 events fit.
const IMPINJ_BODY_LIMIT: usize = 4 * 1024 * 1024;

#[derive(Debug, Serialize, ToSchema)]
pub struct ImpinjAccepted {
    pub accepted: usize,
    /// Tag events whose hostname or antenna maps to no reader of the site (see its devices).
    pub unknown: usize,
    /// Events that are not tag reads, or lack a field a tag read needs.
    pub ignored: usize,
}

/// A webhook body: a JSON array of events (for the schema). Any value is an event: those that
/// are not tag reads are counted as ignored.
pub struct ImpinjEvents;

impl utoipa::PartialSchema for ImpinjEvents {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, SchemaType};
        ArrayBuilder::new()
            .items(ObjectBuilder::new().schema_type(SchemaType::AnyValue))
            .into()
    }
}

impl ToSchema for ImpinjEvents {}

/// This resource's routes; its upload routes carry their own body limit.
pub fn router() -> Router<AppState> {
    Router::new()
        .route(
            "/api/v1/sites/{site}/readings/impinj",
            routing::post(post).layer(DefaultBodyLimit::max(IMPINJ_BODY_LIMIT)),
        )
        .route(
            "/api/v1/devices/{device}/impinj",
            routing::post(post_to_device).layer(DefaultBodyLimit::max(IMPINJ_BODY_LIMIT)),
        )
}

#[utoipa::path(operation_id = "impinj_post", post, path = "/api/v1/sites/{site}/readings/impinj", tag = "readings", params(("site" = i64, Path)),
    request_body(content((ImpinjEvents = "application/json"), (String = "application/x-ndjson")),
        description = "A JSON array of Impinj IoT events (webhook), or NDJSON (HTTP stream); each event's hostname picks the device"),
    responses((status = 202, description = "Events accepted", body = ImpinjAccepted),
              (status = 400, description = "Not JSON / NDJSON", body = Problem),
              (status = 404, description = "No such site", body = Problem),
              (status = 413, description = "Body too large", body = Problem),
              (status = 422, description = "An invalid EPC, an RSSI out of range or a timestamp more than 5 s ahead; nothing was accepted", body = Problem)))]
pub async fn post(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    headers: HeaderMap,
    body: Bytes,
) -> ApiResult<(StatusCode, Json<ImpinjAccepted>)> {
    let runtime = lookup::site_runtime(&state, site_id).await?;
    let parsed = parse(&headers, &body)?;
    let devices = state.store.list_devices(Some(site_id)).await?;
    let by_host: HashMap<String, &Device> = devices
        .iter()
        .filter(|d| d.kind == "impinj-iot" && d.enabled)
        .filter_map(|d| Some((impinj::normalize_hostname(d.host.as_deref()?), d)))
        .collect();
    let route = |tag: &TagEvent| {
        by_host
            .get(&impinj::normalize_hostname(&tag.hostname))
            .copied()
    };
    ingest(&state, &runtime, &parsed, route).await
}

#[utoipa::path(operation_id = "impinj_post_to_device", post, path = "/api/v1/devices/{device}/impinj", tag = "readings", params(("device" = i64, Path)),
    request_body(content((ImpinjEvents = "application/json"), (String = "application/x-ndjson")),
        description = "The same events as the site's Impinj route, from this device whatever hostname they carry: the reader's webhook URL needs no hostname match"),
    responses((status = 202, description = "Events accepted", body = ImpinjAccepted),
              (status = 400, description = "Not JSON / NDJSON", body = Problem),
              (status = 404, description = "No such device", body = Problem),
              (status = 409, description = "The device is disabled", body = Problem),
              (status = 413, description = "Body too large", body = Problem),
              (status = 422, description = "Not an impinj-iot device, an invalid EPC, an RSSI out of range or a timestamp more than 5 s ahead; nothing was accepted", body = Problem)))]
pub async fn post_to_device(
    State(state): State<AppState>,
    Path(device_id): Path<i64>,
    headers: HeaderMap,
    body: Bytes,
) -> ApiResult<(StatusCode, Json<ImpinjAccepted>)> {
    let device = lookup::existing_device(&state, device_id).await?;
    if device.kind != "impinj-iot" {
        return Err(ApiError::invalid(format!(
            "device {device_id} is an {} device; only impinj-iot devices post events",
            device.kind
        )));
    }
    if !device.enabled {
        return Err(ApiError::Conflict(format!(
            "device {device_id} is disabled: enable it to accept its events"
        )));
    }
    let runtime = lookup::site_runtime(&state, device.site_id).await?;
    let parsed = parse(&headers, &body)?;
    ingest(&state, &runtime, &parsed, |_| Some(&device)).await
}

/// A webhook array or an NDJSON stream, refusing an empty body and a JSON body that is not an
/// array, each with a message saying what to send.
fn parse(headers: &HeaderMap, body: &[u8]) -> ApiResult<impinj::ParsedEvents> {
    if body.iter().all(u8::is_ascii_whitespace) {
        return Err(ApiError::BadRequest(
            "the body is empty: send a JSON array of Impinj IoT events, or NDJSON".to_owned(),
        ));
    }
    let declared_json = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.split(';').next().unwrap_or("").trim() == "application/json");
    let first = body.iter().find(|b| !b.is_ascii_whitespace());
    if declared_json && first != Some(&b'[') {
        return Err(ApiError::invalid(
            "an application/json body is an array of events; send NDJSON as application/x-ndjson",
        ));
    }
    impinj::parse_body(body).map_err(|e| ApiError::BadRequest(e.to_string()))
}

/// Feeds the events through the shared Impinj use case and says what became of them.
async fn ingest<'d>(
    state: &AppState,
    runtime: &SiteRuntime,
    parsed: &impinj::ParsedEvents,
    device_of: impl Fn(&TagEvent) -> Option<&'d Device>,
) -> ApiResult<(StatusCode, Json<ImpinjAccepted>)> {
    let route = service::readings::Route::of(state);
    let sink = service::impinj::Sink {
        route: &route,
        devices: &state.devices,
        metrics: &state.metrics,
        source: ReadingSource::Impinj,
    };
    let ingested = service::impinj::ingest(&sink, runtime, parsed, device_of).await?;
    Ok((
        StatusCode::ACCEPTED,
        Json(ImpinjAccepted {
            accepted: ingested.accepted,
            unknown: ingested.unknown,
            ignored: ingested.ignored,
        }),
    ))
}
