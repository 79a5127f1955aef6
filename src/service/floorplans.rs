//! A site's floor plan: checked by the core, stored, and in force for the next answer.

use serde_json::Value;

use super::{ServiceError, ServiceResult, lookup};
use crate::geometry::floorplan;
use crate::state::AppState;

/// Replaces the site's plan once it parses, its rings close, its names are unique and it lies
/// on the site's floor; answers and events name zones and landmarks from then on.
pub async fn replace(state: &AppState, site_id: i64, geojson: &Value) -> ServiceResult<()> {
    let site = lookup::existing_site(state, site_id).await?;
    let plan = floorplan::parse(geojson).map_err(|e| ServiceError::invalid(e.to_string()))?;
    plan.check_inside(site.width_m, site.length_m)
        .map_err(|e| ServiceError::invalid(e.to_string()))?;
    state.store.save_floorplan(site_id, geojson).await?;
    state.tracker.invalidate(site_id);
    Ok(())
}

/// The site's plan as it was sent.
pub async fn get(state: &AppState, site_id: i64) -> ServiceResult<Value> {
    lookup::existing_site(state, site_id).await?;
    state.store.floorplan(site_id).await?.ok_or_else(|| {
        ServiceError::NotFound(format!("site {site_id} has no floor plan yet: PUT one"))
    })
}
