//! Reference tags: an object marked as fixed at a known position, whose readings measure each
//! reader's drift since the survey (the site's view shows the offsets).

use axum::Router;
use axum::extract::State;
use axum::http::StatusCode;
use axum::routing;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiError, ApiResult, Problem};
use super::rules;
use crate::rfid::ReaderOffset;
use crate::service::lookup;
use crate::state::AppState;
use crate::store::ReferenceTag;
use crate::tracking::SiteRuntime;

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PutReference {
    /// Where the tag is fixed, in site metres.
    #[schema(minimum = 0.0, maximum = 200.0)]
    pub x: f64,
    #[schema(minimum = 0.0, maximum = 200.0)]
    pub y: f64,
}

/// One reader's drift as the reference tags measure it.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ReaderOffsetView {
    pub reader: String,
    /// Live RSSI minus the survey's at the reference tags (median of recent reads): positive
    /// when the reader now hears louder than on the survey day.
    pub offset_db: f64,
    /// Reference reads behind the estimate (the most recent are kept).
    pub residuals: usize,
    /// Whether live readings are corrected by it: once enough reads are in, and while the
    /// offset stays plausible (a larger one means a moved tag or a changed antenna).
    pub applied: bool,
}

pub fn offset_views(runtime: &SiteRuntime, offsets: &[ReaderOffset]) -> Vec<ReaderOffsetView> {
    offsets
        .iter()
        .filter_map(|offset| {
            Some(ReaderOffsetView {
                reader: runtime.readers.get(offset.reader)?.name.clone(),
                offset_db: offset.offset_db,
                residuals: offset.residuals,
                applied: offset.applied,
            })
        })
        .collect()
}

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new().route(
        "/api/v1/objects/{object}/reference",
        routing::put(put).get(get).delete(delete),
    )
}

#[utoipa::path(operation_id = "references_put", put, path = "/api/v1/objects/{object}/reference", tag = "objects", params(("object" = i64, Path)),
    request_body = PutReference,
    responses((status = 200, description = "The object is a reference tag at (x, y); its readings now measure reader drift", body = ReferenceTag),
              (status = 404, description = "No such object", body = Problem),
              (status = 422, description = "A position off the site", body = Problem)))]
pub async fn put(
    State(state): State<AppState>,
    Path(object_id): Path<i64>,
    Json(body): Json<PutReference>,
) -> ApiResult<Json<ReferenceTag>> {
    let object = lookup::existing_object(&state, object_id).await?;
    let site = lookup::existing_site(&state, object.site_id).await?;
    let x = rules::on_site("x", body.x, site.width_m)?;
    let y = rules::on_site("y", body.y, site.length_m)?;
    let reference = state.store.put_reference_tag(object_id, x, y).await?;
    state.tracker.invalidate(object.site_id);
    Ok(Json(reference))
}

#[utoipa::path(operation_id = "references_get", get, path = "/api/v1/objects/{object}/reference", tag = "objects", params(("object" = i64, Path)),
    responses((status = 200, description = "Where the reference tag is fixed", body = ReferenceTag),
              (status = 404, description = "No such object, or it is not a reference tag", body = Problem)))]
pub async fn get(
    State(state): State<AppState>,
    Path(object_id): Path<i64>,
) -> ApiResult<Json<ReferenceTag>> {
    lookup::existing_object(&state, object_id).await?;
    let reference = state
        .store
        .reference_tag(object_id)
        .await?
        .ok_or_else(|| not_a_reference(object_id))?;
    Ok(Json(reference))
}

#[utoipa::path(operation_id = "references_delete", delete, path = "/api/v1/objects/{object}/reference", tag = "objects", params(("object" = i64, Path)),
    responses((status = 204, description = "The object is an ordinary object again"),
              (status = 404, description = "No such object, or it is not a reference tag", body = Problem)))]
pub async fn delete(
    State(state): State<AppState>,
    Path(object_id): Path<i64>,
) -> ApiResult<StatusCode> {
    let object = lookup::existing_object(&state, object_id).await?;
    if !state.store.delete_reference_tag(object_id).await? {
        return Err(not_a_reference(object_id));
    }
    state.tracker.invalidate(object.site_id);
    Ok(StatusCode::NO_CONTENT)
}

fn not_a_reference(object_id: i64) -> ApiError {
    ApiError::NotFound(format!("object {object_id} is not a reference tag"))
}
