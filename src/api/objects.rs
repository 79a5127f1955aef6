//! Objects and their locations: what the phone app asks "where is my X" of.

use std::collections::hash_map::Entry;
use std::collections::{BTreeSet, HashMap};
use std::sync::Arc;

use axum::Router;
use axum::extract::State;
use axum::http::StatusCode;
use axum::routing;
use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::extract::{Json, Path, Query};
use super::problem::{ApiError, ApiResult, Problem};
use super::rules;
use super::validate;
use crate::fusion::FixSource;
use crate::fusion::guidance::{self, Guidance, Situation};
use crate::fusion::tracker::MotionState;
use crate::service::lookup;
use crate::state::AppState;
use crate::store::{NewObject, Object, Window};
use crate::tracking::{Answer, SiteRuntime, millis_to_datetime};

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WindowInput {
    #[schema(minimum = 16, maximum = 512, multiple_of = 8)]
    #[serde(deserialize_with = "validate::whole")]
    pub width: u32,
    #[schema(minimum = 16, maximum = 512, multiple_of = 8)]
    #[serde(deserialize_with = "validate::whole")]
    pub height: u32,
}

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateObject {
    #[schema(value_type = validate::Name)]
    pub name: String,
    /// EPCs of the tags the object carries (one or more, each once).
    #[schema(schema_with = validate::epc_list)]
    pub tags: Vec<String>,
    #[schema(minimum = 0.01, maximum = 100.0)]
    pub width_m: f64,
    #[schema(minimum = 0.01, maximum = 100.0)]
    pub height_m: f64,
    pub window: Option<WindowInput>,
}

#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct LocationView {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// Radius that holds the object with probability 0.68.
    pub error_m: f64,
    pub source: FixSource,
    pub state: MotionState,
    /// When the object's current state began: for a still object, when it last stopped.
    pub since: DateTime<Utc>,
    /// The probability that the object is within a metre of (x, y).
    pub confidence: f64,
    /// When the newest evidence behind the answer was taken.
    pub timestamp: DateTime<Utc>,
    /// Seconds since then, on the site's clock (the readings' own timestamps).
    pub age_s: f64,
    /// The floor plan's zone that holds (x, y); null without one.
    pub zone: Option<String>,
    /// The nearest landmark within 1.5 m of (x, y); null without one.
    pub near: Option<String>,
    /// What a screen reader says: zone, landmark, directions (with from_x and from_y), how
    /// sure and, when stale, how old.
    pub phrase: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_id: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera_id: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bearing_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub clock: Option<u8>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct ObjectView {
    #[serde(flatten)]
    pub object: Object,
    pub location: Option<LocationView>,
}

#[derive(Debug, Deserialize, IntoParams)]
pub struct NameFilter {
    /// Only objects with this name; case does not count.
    pub name: Option<String>,
}

/// How far from the site's origin an asking person may stand: the longest side of any site.
const MAX_FROM_M: f64 = rules::MAX_SIDE_M;
/// A heading beyond a full turn either way is a unit mistake (radians are small, so this is
/// about degrees given as something else).
const MAX_HEADING_DEG: f64 = 360.0;

#[derive(Debug, Deserialize, IntoParams)]
pub struct FromWhere {
    /// The asking person's position (metres, site frame); give both or neither.
    #[param(minimum = -10000.0, maximum = 10000.0)]
    pub from_x: Option<f64>,
    #[param(minimum = -10000.0, maximum = 10000.0)]
    pub from_y: Option<f64>,
    /// Where the person faces: 0 = +y, 90 = +x, clockwise. Defaults to 0.
    #[param(minimum = -360.0, maximum = 360.0)]
    pub heading_deg: Option<f64>,
}

/// Milliseconds per second, for `age_s`.
const MS_PER_S: f64 = 1_000.0;

/// The answer as the API gives it: named by the site's floor plan, with directions when given.
fn location_view(
    name: &str,
    answer: &Answer,
    age_ms: i64,
    runtime: Option<&SiteRuntime>,
    directions: Option<&Guidance>,
) -> LocationView {
    let fix = answer.fix();
    let (zone, near) = runtime.map_or((None, None), |r| r.place(fix.x, fix.y));
    let age_s = age_ms as f64 / MS_PER_S;
    let phrase = guidance::phrase(&Situation {
        name,
        zone,
        near,
        directions,
        error_m: fix.error_m,
        age_s,
    });
    LocationView {
        x: fix.x,
        y: fix.y,
        z: fix.z,
        error_m: fix.error_m,
        source: fix.source,
        state: answer.location.state,
        since: millis_to_datetime(answer.location.since_ms),
        confidence: answer.location.confidence,
        timestamp: millis_to_datetime(fix.timestamp_ms),
        age_s,
        zone: zone.map(str::to_owned),
        near: near.map(|(n, _)| n.to_owned()),
        phrase,
        frame_id: answer.frame_id,
        camera_id: answer.camera_id,
        distance_m: directions.map(|g| g.distance_m),
        bearing_deg: directions.map(|g| g.bearing_deg),
        clock: directions.map(|g| g.clock),
    }
}

fn object_view(state: &AppState, runtime: Option<&SiteRuntime>, object: Object) -> ObjectView {
    let location = state
        .tracker
        .location(object.id)
        .map(|(answer, age_ms)| location_view(&object.name, &answer, age_ms, runtime, None));
    ObjectView { object, location }
}

/// Views of objects, each named by its own site's plan (loaded once per site).
async fn object_views(state: &AppState, objects: Vec<Object>) -> ApiResult<Vec<ObjectView>> {
    let mut runtimes: HashMap<i64, Option<Arc<SiteRuntime>>> = HashMap::new();
    let mut views = Vec::with_capacity(objects.len());
    for object in objects {
        if let Entry::Vacant(slot) = runtimes.entry(object.site_id) {
            slot.insert(state.tracker.runtime(object.site_id).await?);
        }
        let runtime = runtimes.get(&object.site_id).and_then(Option::as_deref);
        views.push(object_view(state, runtime, object));
    }
    Ok(views)
}

fn check_window(window: Option<WindowInput>) -> ApiResult<Window> {
    match window {
        Some(window) => rules::window(window.width, window.height, ""),
        None => Ok(rules::DEFAULT_WINDOW),
    }
}

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route(
            "/api/v1/sites/{site}/objects",
            routing::post(create).get(list),
        )
        .route("/api/v1/objects", routing::get(find))
        .route("/api/v1/objects/{object}", routing::get(get).delete(delete))
        .route("/api/v1/objects/{object}/location", routing::get(location))
}

#[utoipa::path(operation_id = "objects_create", post, path = "/api/v1/sites/{site}/objects", tag = "objects", params(("site" = i64, Path)),
    request_body = CreateObject,
    responses((status = 201, description = "Object created", body = ObjectView),
              (status = 404, description = "No such site", body = Problem),
              (status = 409, description = "Name or tag taken in the site", body = Problem),
              (status = 422, description = "Invalid field", body = Problem)))]
pub async fn create(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Json(body): Json<CreateObject>,
) -> ApiResult<(StatusCode, Json<ObjectView>)> {
    lookup::existing_site(&state, site_id).await?;
    if body.tags.is_empty() {
        return Err(ApiError::invalid("tags must name at least one EPC"));
    }
    let mut seen = BTreeSet::new();
    let tags = body
        .tags
        .iter()
        .enumerate()
        .map(|(i, epc)| {
            let epc = validate::epc(&format!("tags[{i}]"), epc)?;
            if !seen.insert(epc.clone()) {
                return Err(ApiError::invalid(format!(
                    "tags[{i}]: {epc} is listed twice"
                )));
            }
            Ok(epc)
        })
        .collect::<ApiResult<Vec<_>>>()?;
    let object = NewObject {
        name: validate::name("name", &body.name)?,
        tags,
        width_m: rules::object_side("width_m", body.width_m)?,
        height_m: rules::object_side("height_m", body.height_m)?,
        window: check_window(body.window)?,
    };
    let object = state.store.create_object(site_id, &object).await?;
    state.tracker.invalidate(site_id);
    if let Some(mqtt) = &state.mqtt {
        mqtt.object_created(site_id, object.id, &object.name);
    }
    Ok((StatusCode::CREATED, Json(object_view(&state, None, object))))
}

#[utoipa::path(operation_id = "objects_list", get, path = "/api/v1/sites/{site}/objects", tag = "objects", params(("site" = i64, Path), NameFilter),
    responses((status = 200, description = "Objects with their locations", body = [ObjectView]),
              (status = 404, description = "No such site", body = Problem)))]
pub async fn list(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Query(filter): Query<NameFilter>,
) -> ApiResult<Json<Vec<ObjectView>>> {
    lookup::existing_site(&state, site_id).await?;
    let objects = state
        .store
        .list_objects(site_id, filter.name.as_deref())
        .await?;
    Ok(Json(object_views(&state, objects).await?))
}

#[utoipa::path(operation_id = "objects_find", get, path = "/api/v1/objects", tag = "objects", params(NameFilter),
    responses((status = 200, description = "Objects of every site the token may read, with their locations; with name, only those so named (case does not count)", body = [ObjectView])))]
pub async fn find(
    State(state): State<AppState>,
    Query(filter): Query<NameFilter>,
) -> ApiResult<Json<Vec<ObjectView>>> {
    let objects = state.store.objects_named(filter.name.as_deref()).await?;
    Ok(Json(object_views(&state, objects).await?))
}

#[utoipa::path(operation_id = "objects_get", get, path = "/api/v1/objects/{object}", tag = "objects", params(("object" = i64, Path)),
    responses((status = 200, description = "The object", body = ObjectView),
              (status = 404, description = "No such object", body = Problem)))]
pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<i64>,
) -> ApiResult<Json<ObjectView>> {
    let object = lookup::existing_object(&state, id).await?;
    let runtime = state.tracker.runtime(object.site_id).await?;
    Ok(Json(object_view(&state, runtime.as_deref(), object)))
}

#[utoipa::path(operation_id = "objects_delete", delete, path = "/api/v1/objects/{object}", tag = "objects", params(("object" = i64, Path)),
    responses((status = 204, description = "Deleted"),
              (status = 404, description = "No such object", body = Problem)))]
pub async fn delete(State(state): State<AppState>, Path(id): Path<i64>) -> ApiResult<StatusCode> {
    let object = lookup::existing_object(&state, id).await?;
    state.store.delete_object(id).await?;
    state.tracker.forget_object(object.site_id, id);
    state.teaching.forget(id);
    if let Some(mqtt) = &state.mqtt {
        mqtt.object_deleted(object.site_id, id);
    }
    Ok(StatusCode::NO_CONTENT)
}

#[utoipa::path(operation_id = "objects_location", get, path = "/api/v1/objects/{object}/location", tag = "objects", params(("object" = i64, Path), FromWhere),
    responses((status = 200, description = "The object's freshest location, with directions when from_x and from_y are given", body = LocationView),
              (status = 404, description = "No such object, or never located", body = Problem),
              (status = 422, description = "Only one of from_x, from_y given, or not finite", body = Problem)))]
pub async fn location(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    Query(from): Query<FromWhere>,
) -> ApiResult<Json<LocationView>> {
    let object = lookup::existing_object(&state, id).await?;
    let (answer, age_ms) = state.tracker.location(id).ok_or_else(|| {
        ApiError::NotFound(format!(
            "object {id} ({}) has not been located yet",
            object.name
        ))
    })?;
    let directions = match (from.from_x, from.from_y) {
        (Some(from_x), Some(from_y)) => {
            let from_x = validate::in_range("from_x", from_x, -MAX_FROM_M, MAX_FROM_M)?;
            let from_y = validate::in_range("from_y", from_y, -MAX_FROM_M, MAX_FROM_M)?;
            let heading = validate::in_range(
                "heading_deg",
                from.heading_deg.unwrap_or(0.0),
                -MAX_HEADING_DEG,
                MAX_HEADING_DEG,
            )?;
            let fix = answer.fix();
            Some(guidance::guide(fix.x, fix.y, from_x, from_y, heading))
        }
        (None, None) => None,
        _ => return Err(ApiError::invalid("give both from_x and from_y, or neither")),
    };
    let runtime = state.tracker.runtime(object.site_id).await?;
    let view = location_view(
        &object.name,
        &answer,
        age_ms,
        runtime.as_deref(),
        directions.as_ref(),
    );
    Ok(Json(view))
}
