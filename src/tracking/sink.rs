//! Where a device's reads go once they are readings. The LLRP sessions feed through this seam,
//! so that they need not know whether this instance runs their site or a cluster's owner does
//! (`service::readings::Route` is the other side).

use futures_util::future::BoxFuture;

use super::{IngestSummary, LiveReading, SiteRuntime, Tracker};

pub trait ReadingsSink: Send + Sync {
    /// Runs the readings, or hands them to whoever runs their site. A feed only logs a
    /// failure, so it comes as text.
    fn feed<'a>(
        &'a self,
        runtime: &'a SiteRuntime,
        readings: &'a [LiveReading],
    ) -> BoxFuture<'a, Result<IngestSummary, String>>;
}

/// This instance's tracker, for a server that is not in a cluster.
impl ReadingsSink for Tracker {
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
