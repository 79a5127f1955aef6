//! A site's RoS half-width: fixed by the site, derived from its survey, or the paper's.

use std::sync::Arc;

use super::{ServiceResult, lookup};
use crate::state::AppState;
use crate::tracking::SiteRuntime;

/// The half-widths a site's view reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiteDelta {
    /// Leave-one-out p90 error of the survey, clamped; `None` below two positions.
    pub derived_m: Option<f64>,
    /// The fixed delta, else the derived one, else the paper's.
    pub effective_m: f64,
}

/// The survey-derived delta. The first call per runtime runs a full leave-one-out, so it runs
/// off the async threads; later calls read the cached value.
async fn derived_delta_m(runtime: &Arc<SiteRuntime>) -> ServiceResult<Option<f64>> {
    if let Some(derived) = runtime.cached_derived_delta_m() {
        return Ok(derived);
    }
    let runtime = runtime.clone();
    Ok(tokio::task::spawn_blocking(move || runtime.derived_delta_m()).await?)
}

/// The delta in force; derives it (see [`derived_delta_m`]) only when the site fixes none.
pub async fn effective_delta_m(runtime: &Arc<SiteRuntime>) -> ServiceResult<f64> {
    if runtime.site.delta_m.is_none() {
        derived_delta_m(runtime).await?;
    }
    Ok(runtime.delta_m_or_default())
}

/// Both deltas of the site, for showing it.
pub async fn site_delta(state: &AppState, site_id: i64) -> ServiceResult<SiteDelta> {
    let runtime = lookup::site_runtime(state, site_id).await?;
    let derived_m = derived_delta_m(&runtime).await?;
    Ok(SiteDelta {
        derived_m,
        effective_m: runtime.delta_m_or_default(),
    })
}
