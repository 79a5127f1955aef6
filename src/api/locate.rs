//! POST /api/v1/sites/{site}/locate: one WKNN fix from an RSSI vector.

use std::collections::BTreeMap;

use axum::Router;
use axum::extract::State;
use axum::routing;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::settings::overridden_params;
use super::validate;
use crate::rfid::{self, Weighting};
use crate::service::lookup;
use crate::state::AppState;

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LocateRequest {
    /// Mean RSSI in dBm per reader name; null or absent = not heard.
    pub rssi: BTreeMap<String, Option<f64>>,
    pub k: Option<usize>,
    #[schema(value_type = Option<Weighting>)]
    pub weighting: Option<String>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct NeighborView {
    pub fingerprint_id: i64,
    pub x: f64,
    pub y: f64,
    pub distance: f64,
    pub weight: f64,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct LocateResponse {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// Weighted spatial spread of the neighbours, metres.
    pub error_m: f64,
    pub neighbors: Vec<NeighborView>,
}

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new().route("/api/v1/sites/{site}/locate", routing::post(locate))
}

#[utoipa::path(operation_id = "locate_locate", post, path = "/api/v1/sites/{site}/locate", tag = "locate", params(("site" = i64, Path)),
    request_body = LocateRequest,
    responses((status = 200, description = "The WKNN fix", body = LocateResponse),
              (status = 404, description = "No such site", body = Problem),
              (status = 422, description = "Invalid RSSI, unknown reader, or location unknown", body = Problem)))]
pub async fn locate(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Json(body): Json<LocateRequest>,
) -> ApiResult<Json<LocateResponse>> {
    let runtime = lookup::site_runtime(&state, site_id).await?;
    let params = overridden_params(&runtime, body.k, body.weighting.as_deref())?;
    let mut rssi = vec![f32::NAN; runtime.readers.len()];
    for (reader, value) in &body.rssi {
        let index = runtime
            .reader_index(reader)
            .ok_or_else(|| ApiError::invalid(format!("rssi: unknown reader {reader:?}")))?;
        if let Some(v) = value {
            rssi[index] = validate::rssi(&format!("rssi.{reader}"), *v)? as f32;
        }
    }
    let fix = rfid::locate(&runtime.survey, &rssi, &params)?;
    Ok(Json(LocateResponse {
        x: fix.x,
        y: fix.y,
        z: fix.z,
        error_m: fix.error_m,
        neighbors: fix
            .neighbors
            .iter()
            .map(|n| NeighborView {
                fingerprint_id: n.fingerprint_id,
                x: n.x,
                y: n.y,
                distance: n.distance,
                weight: n.weight,
            })
            .collect(),
    }))
}
