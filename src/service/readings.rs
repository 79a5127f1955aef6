//! Readings into the tracker of the instance that runs their site.

use super::ServiceResult;
use crate::state::AppState;
use crate::tracking::{IngestSummary, LiveReading, SiteRuntime};

/// What a batch forwarded to another instance counts as: the site's objects' tags accepted
/// (their owner windows them), the others unknown.
pub fn forwarded_summary(runtime: &SiteRuntime, readings: &[LiveReading]) -> IngestSummary {
    let known = readings
        .iter()
        .filter(|r| runtime.owner_of(&r.epc).is_some())
        .count();
    IngestSummary {
        accepted: known,
        unknown_epc: readings.len() - known,
        dropped: 0,
    }
}

/// Runs validated readings here, or, in a cluster, where their site runs: an instance that
/// does not own the site publishes them for the owner (and answers once JetStream kept them);
/// the owner runs them and records them in the stream for a successor.
pub async fn ingest(
    state: &AppState,
    runtime: &SiteRuntime,
    readings: &[LiveReading],
) -> ServiceResult<IngestSummary> {
    match &state.cluster {
        Some(cluster) if !cluster.owns(runtime.site.id) => {
            cluster.forward_readings(runtime, readings).await?;
            Ok(forwarded_summary(runtime, readings))
        }
        Some(cluster) => {
            let summary = state.tracker.ingest(runtime, readings).await?;
            cluster.record_readings(runtime, readings).await;
            Ok(summary)
        }
        None => Ok(state.tracker.ingest(runtime, readings).await?),
    }
}
