//! Devices: real readers (LLRP, Impinj IoT) whose antennas feed a site's readers.

use std::collections::BTreeMap;

use axum::Router;
use axum::extract::State;
use axum::http::StatusCode;
use axum::routing;
use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::validate;
use crate::service::{devices, lookup};
use crate::state::AppState;
use crate::store::{Device, NewDevice};
use crate::tracking::devices::DeviceStatus;

/// IANA's port for LLRP.
pub const LLRP_PORT: u16 = 5084;
pub const DEVICE_KINDS: &[&str] = &["llrp", "impinj-iot"];

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateDevice {
    #[schema(value_type = validate::Name)]
    pub name: String,
    /// `llrp` (tagsight connects to it) or `impinj-iot` (it posts events to tagsight).
    #[schema(pattern = "^(llrp|impinj-iot)$")]
    pub kind: String,
    /// The reader's address; for `impinj-iot`, the `hostname` its events carry (defaults to the name).
    #[schema(value_type = Option<validate::Name>)]
    pub host: Option<String>,
    #[serde(default, deserialize_with = "validate::whole_opt")]
    pub port: Option<u16>,
    /// Antenna id as the reader numbers it -> one of the site's reader names.
    pub antennas: BTreeMap<String, String>,
    pub enabled: Option<bool>,
    /// For an `impinj-iot` reader in MQTT mode: the topic it publishes its events to, on the
    /// broker of `--mqtt-url`. No wildcards; unique among devices.
    #[schema(min_length = 1, max_length = 256, pattern = "^[^+#]+$")]
    pub mqtt_topic: Option<String>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct DeviceView {
    pub id: i64,
    pub site_id: i64,
    pub name: String,
    pub kind: String,
    pub host: Option<String>,
    /// The port tagsight dials; null for an `impinj-iot` device, which tagsight never dials.
    pub port: Option<u16>,
    /// Where an `impinj-iot` device posts its events (its webhook URL's path); null for LLRP.
    pub webhook_path: Option<String>,
    /// The MQTT topic an `impinj-iot` device publishes to; null when it posts by HTTP.
    pub mqtt_topic: Option<String>,
    #[schema(value_type = BTreeMap<String, String>)]
    pub antennas: BTreeMap<u16, String>,
    pub enabled: bool,
    pub created_at: DateTime<Utc>,
    #[serde(flatten)]
    pub status: DeviceStatus,
}

pub async fn device_view(state: &AppState, device: Device) -> DeviceView {
    let pushes = device.kind == "impinj-iot";
    let status = devices::status(state, &device).await;
    DeviceView {
        id: device.id,
        site_id: device.site_id,
        name: device.name,
        kind: device.kind,
        host: device.host,
        port: (!pushes).then_some(device.port),
        webhook_path: pushes.then(|| format!("/api/v1/devices/{}/impinj", device.id)),
        mqtt_topic: device.mqtt_topic,
        antennas: device.antennas,
        enabled: device.enabled,
        created_at: device.created_at,
        status,
    }
}

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route(
            "/api/v1/sites/{site}/devices",
            routing::post(create).get(list),
        )
        .route("/api/v1/devices/{device}", routing::get(get).delete(delete))
}

#[utoipa::path(operation_id = "devices_create", post, path = "/api/v1/sites/{site}/devices", tag = "devices", params(("site" = i64, Path)),
    request_body = CreateDevice,
    responses((status = 201, description = "Device created; an enabled LLRP device is connected to at once", body = DeviceView),
              (status = 404, description = "No such site", body = Problem),
              (status = 409, description = "Name taken in the site, or MQTT topic taken by another device", body = Problem),
              (status = 422, description = "Invalid kind, host, antenna, MQTT topic or unknown reader; an LLRP host outside the allowed device networks; too many devices", body = Problem)))]
pub async fn create(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Json(body): Json<CreateDevice>,
) -> ApiResult<(StatusCode, Json<DeviceView>)> {
    let runtime = lookup::site_runtime(&state, site_id).await?;
    let name = validate::name("name", &body.name)?;
    let kind = validate::one_of("kind", &body.kind, DEVICE_KINDS)?.to_owned();
    let host = body
        .host
        .as_deref()
        .map(|h| validate::name("host", h))
        .transpose()?;
    let port = body.port.unwrap_or(LLRP_PORT);
    if kind == "llrp" {
        let Some(host) = &host else {
            return Err(ApiError::invalid(
                "host is required for an llrp device: tagsight connects to it",
            ));
        };
        devices::check_llrp_host(&state, host, port).await?;
    }
    let mqtt_topic = body
        .mqtt_topic
        .as_deref()
        .map(|topic| validate::mqtt_topic("mqtt_topic", topic))
        .transpose()?;
    if mqtt_topic.is_some() && kind != "impinj-iot" {
        return Err(ApiError::invalid(
            "mqtt_topic is for impinj-iot devices: an llrp reader is read by tagsight's own session",
        ));
    }
    devices::check_capacity(&state).await?;
    if body.antennas.is_empty() {
        return Err(ApiError::invalid(
            "antennas must map at least one antenna id to a reader name",
        ));
    }
    let mut antennas = BTreeMap::new();
    for (id, reader) in &body.antennas {
        let antenna: u16 = id.parse().ok().filter(|&a| a >= 1).ok_or_else(|| {
            ApiError::invalid(format!(
                "antennas: {id:?} is not an antenna id (1 to 65535)"
            ))
        })?;
        if runtime.reader_index(reader).is_none() {
            return Err(ApiError::invalid(format!(
                "antennas.{id}: unknown reader {reader:?}"
            )));
        }
        antennas.insert(antenna, reader.clone());
    }
    let device = NewDevice {
        host: host.or_else(|| (kind == "impinj-iot").then(|| name.clone())),
        name,
        kind,
        port,
        antennas,
        enabled: body.enabled.unwrap_or(true),
        mqtt_topic,
    };
    let device = state.store.create_device(site_id, &device).await?;
    state.device_added(&device);
    Ok((StatusCode::CREATED, Json(device_view(&state, device).await)))
}

#[utoipa::path(operation_id = "devices_list", get, path = "/api/v1/sites/{site}/devices", tag = "devices", params(("site" = i64, Path)),
    responses((status = 200, description = "The site's devices with their status", body = [DeviceView]),
              (status = 404, description = "No such site", body = Problem)))]
pub async fn list(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
) -> ApiResult<Json<Vec<DeviceView>>> {
    lookup::existing_site(&state, site_id).await?;
    let devices = state.store.list_devices(Some(site_id)).await?;
    let mut views = Vec::with_capacity(devices.len());
    for device in devices {
        views.push(device_view(&state, device).await);
    }
    Ok(Json(views))
}

#[utoipa::path(operation_id = "devices_get", get, path = "/api/v1/devices/{device}", tag = "devices", params(("device" = i64, Path)),
    responses((status = 200, description = "The device with its status", body = DeviceView),
              (status = 404, description = "No such device", body = Problem)))]
pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<i64>,
) -> ApiResult<Json<DeviceView>> {
    let device = lookup::existing_device(&state, id).await?;
    Ok(Json(device_view(&state, device).await))
}

#[utoipa::path(operation_id = "devices_delete", delete, path = "/api/v1/devices/{device}", tag = "devices", params(("device" = i64, Path)),
    responses((status = 204, description = "Deleted; its connection is closed"),
              (status = 404, description = "No such device", body = Problem)))]
pub async fn delete(State(state): State<AppState>, Path(id): Path<i64>) -> ApiResult<StatusCode> {
    let device = lookup::existing_device(&state, id).await?;
    state.store.delete_device(id).await?;
    state.device_removed(&device);
    Ok(StatusCode::NO_CONTENT)
}
