//! Readings into the tracker of the instance that runs their site, whichever way they came:
//! REST, an Impinj IoT webhook, MQTT or an LLRP session.

use std::sync::Arc;

use futures_util::future::BoxFuture;

use super::ServiceResult;
use crate::cluster::ClusterHandle;
use crate::state::AppState;
use crate::tracking::{IngestSummary, LiveReading, ReadingsSink, SiteRuntime, Tracker};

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

/// Where readings go: this instance's tracker, or in a cluster the site's owner. Cheap to
/// clone.
#[derive(Clone)]
pub struct Route {
    tracker: Arc<Tracker>,
    cluster: Option<ClusterHandle>,
}

impl Route {
    pub fn new(tracker: Arc<Tracker>, cluster: Option<ClusterHandle>) -> Self {
        Self { tracker, cluster }
    }

    pub fn of(state: &AppState) -> Self {
        Self::new(state.tracker.clone(), state.cluster.clone())
    }

    /// Runs validated readings here, or, in a cluster, where their site runs: an instance that
    /// does not own the site publishes them for the owner (and answers once JetStream kept
    /// them); the owner runs them and records them in the stream for a successor.
    pub async fn ingest(
        &self,
        runtime: &SiteRuntime,
        readings: &[LiveReading],
    ) -> ServiceResult<IngestSummary> {
        match &self.cluster {
            Some(cluster) if !cluster.owns(runtime.site.id) => {
                cluster.forward_readings(runtime, readings).await?;
                Ok(forwarded_summary(runtime, readings))
            }
            Some(cluster) => {
                let summary = self.tracker.ingest(runtime, readings).await?;
                cluster.record_readings(runtime, readings).await;
                Ok(summary)
            }
            None => Ok(self.tracker.ingest(runtime, readings).await?),
        }
    }
}

impl ReadingsSink for Route {
    fn feed<'a>(
        &'a self,
        runtime: &'a SiteRuntime,
        readings: &'a [LiveReading],
    ) -> BoxFuture<'a, Result<IngestSummary, String>> {
        Box::pin(async move {
            self.ingest(runtime, readings)
                .await
                .map_err(|error| error.to_string())
        })
    }
}

/// [`Route::ingest`] for a request handler.
pub async fn ingest(
    state: &AppState,
    runtime: &SiteRuntime,
    readings: &[LiveReading],
) -> ServiceResult<IngestSummary> {
    Route::of(state).ingest(runtime, readings).await
}
