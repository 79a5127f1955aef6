//! Survey captures in a cluster. Readings of a site reach whichever instance a reader or a
//! load balancer picks, and run on the site's owner, so neither sees them all in its tracker.
//! Every batch does cross the site's readings subject exactly once, though: published for the
//! owner by the instance that received it, or recorded by the owner that ran it. The instance
//! that started a capture listens there for the capture's window.

use std::sync::Arc;
use std::time::Duration;

use futures_util::StreamExt;

use super::{ClusterError, ClusterHandle, wire};
use crate::store::{Capture, StoreError};
use crate::tracking::{CaptureOutcome, Tracker};

/// A capture listening to its site's readings.
pub struct CaptureRecording {
    capture: Capture,
    batches: async_nats::Subscriber,
}

impl ClusterHandle {
    /// Starts listening for the capture's tag; once this returns, the server delivers every
    /// batch published for the site, so a reading sent after the capture is answered counts.
    pub async fn record_capture(&self, capture: Capture) -> Result<CaptureRecording, ClusterError> {
        let client = &self.inner.client;
        let batches = client
            .subscribe(wire::readings_subject(capture.site_id))
            .await
            .map_err(|e| ClusterError::nats("subscribe", e))?;
        client
            .flush()
            .await
            .map_err(|e| ClusterError::nats("flush", e))?;
        Ok(CaptureRecording { capture, batches })
    }
}

impl CaptureRecording {
    /// Collects the tag's reads until the window closes, then stores the outcome.
    pub async fn run(mut self, tracker: Arc<Tracker>) -> Result<CaptureOutcome, StoreError> {
        let window = Duration::from_millis(self.capture.duration_ms.max(0) as u64);
        let closes = tokio::time::Instant::now() + window;
        let mut reads = Vec::new();
        while let Ok(Some(batch)) = tokio::time::timeout_at(closes, self.batches.next()).await {
            match wire::capture_reads(&batch.payload, &self.capture.epc) {
                Ok(batch_reads) => reads.extend(batch_reads),
                Err(error) => {
                    tracing::warn!(%error, capture = self.capture.id, "a readings batch was not read")
                }
            }
        }
        let _ = self.batches.unsubscribe().await;
        tracker.finish_capture(&self.capture, &reads).await
    }
}
