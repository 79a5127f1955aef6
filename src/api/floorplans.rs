//! /api/v1/sites/{site}/floorplan: the walls, zones and landmarks that answers are named by.

use axum::Router;
use axum::extract::{DefaultBodyLimit, State};
use axum::routing;
use serde_json::Value;
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::problem::{ApiResult, Problem};
use crate::service::floorplans;
use crate::state::AppState;

/// A plan of a home is a few kilobytes; a detailed office with many rooms stays well under this.
pub const FLOORPLAN_BODY_LIMIT: usize = 1024 * 1024;

/// A GeoJSON geometry in site metres (x along width_m, y along length_m), for the schema: a
/// `Point` (a landmark) at `[x, y]`, a `LineString` (a wall) of two or more positions, or a
/// `Polygon` (a zone) of closed rings of four or more.
pub struct FloorPlanGeometry;

impl utoipa::PartialSchema for FloorPlanGeometry {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, OneOfBuilder, Type};
        let position = || {
            ArrayBuilder::new()
                .items(
                    ObjectBuilder::new()
                        .schema_type(Type::Number)
                        .minimum(Some(0.0))
                        .maximum(Some(super::rules::MAX_SIDE_M)),
                )
                .min_items(Some(2))
                .max_items(Some(2))
        };
        let geometry = |kind: &str, coordinates: ArrayBuilder| {
            ObjectBuilder::new()
                .property(
                    "type",
                    ObjectBuilder::new()
                        .schema_type(Type::String)
                        .enum_values(Some([kind])),
                )
                .property("coordinates", coordinates)
                .required("type")
                .required("coordinates")
        };
        let line = || ArrayBuilder::new().items(position()).min_items(Some(2));
        let ring = ArrayBuilder::new().items(position()).min_items(Some(4));
        OneOfBuilder::new()
            .item(geometry("Point", position()))
            .item(geometry("LineString", line()))
            .item(geometry(
                "Polygon",
                ArrayBuilder::new().items(ring).min_items(Some(1)),
            ))
            .into()
    }
}

impl ToSchema for FloorPlanGeometry {}

#[derive(ToSchema)]
pub struct FloorPlanFeature {
    #[schema(pattern = "^Feature$")]
    #[serde(rename = "type")]
    pub kind: String,
    #[schema(inline)]
    pub geometry: FloorPlanGeometry,
    /// `name` is required for zones and landmarks, unique among each (case does not count).
    #[schema(value_type = Option<Object>)]
    pub properties: Option<Value>,
}

/// A site's floor plan: a GeoJSON FeatureCollection in site metres.
#[derive(ToSchema)]
#[schema(example = json!({"type": "FeatureCollection", "features": [
    {"type": "Feature", "properties": {"name": "living room"}, "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [4, 0], [4, 2], [0, 2], [0, 0]]]}},
    {"type": "Feature", "properties": {"name": "sofa"}, "geometry": {"type": "Point", "coordinates": [2, 1]}},
    {"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": [[0, 2], [3, 2]]}}]}))]
pub struct FloorPlanDocument {
    #[schema(pattern = "^FeatureCollection$")]
    #[serde(rename = "type")]
    pub kind: String,
    #[schema(max_items = 2000)]
    pub features: Vec<FloorPlanFeature>,
}

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new().route(
        "/api/v1/sites/{site}/floorplan",
        routing::put(put)
            .layer(DefaultBodyLimit::max(FLOORPLAN_BODY_LIMIT))
            .get(get),
    )
}

#[utoipa::path(operation_id = "floorplan_put", put, path = "/api/v1/sites/{site}/floorplan", tag = "sites", params(("site" = i64, Path)),
    request_body = FloorPlanDocument,
    responses((status = 200, description = "The plan, stored and in force", body = FloorPlanDocument),
              (status = 400, description = "Not JSON", body = Problem),
              (status = 404, description = "No such site", body = Problem),
              (status = 413, description = "Over 1 MiB", body = Problem),
              (status = 422, description = "Not a FeatureCollection of LineStrings, named Polygons and named Points; a ring not closed; a name used twice; a position off the site's floor", body = Problem)))]
pub async fn put(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Json(body): Json<Value>,
) -> ApiResult<Json<Value>> {
    floorplans::replace(&state, site_id, &body).await?;
    Ok(Json(body))
}

#[utoipa::path(operation_id = "floorplan_get", get, path = "/api/v1/sites/{site}/floorplan", tag = "sites", params(("site" = i64, Path)),
    responses((status = 200, description = "The plan as it was sent", body = FloorPlanDocument),
              (status = 404, description = "No such site, or no plan yet", body = Problem)))]
pub async fn get(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
) -> ApiResult<Json<Value>> {
    Ok(Json(floorplans::get(&state, site_id).await?))
}
