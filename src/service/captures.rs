//! Survey captures: recorded where the readings can all be heard, and reported as they stand.

use chrono::Utc;

use super::ServiceResult;
use crate::state::AppState;
use crate::store::{Capture, CaptureStatus, NewCapture};
use crate::tracking::{self, ABANDONED};

/// Stores the capture and starts recording it: in this instance's tracker, or in a cluster
/// from the site's readings subject. It ends by itself once its window closes.
pub async fn start(state: &AppState, site_id: i64, capture: &NewCapture) -> ServiceResult<Capture> {
    let capture = state.store.create_capture(site_id, capture).await?;
    let tracker = state.tracker.clone();
    let id = capture.id;
    match &state.cluster {
        Some(cluster) => {
            let recording = match cluster.record_capture(capture.clone()).await {
                Ok(recording) => recording,
                Err(error) => {
                    let reason = format!("the capture could not listen for readings: {error}");
                    state
                        .store
                        .finish_capture(id, CaptureStatus::Failed, 0, None, Some(&reason))
                        .await?;
                    return Err(error.into());
                }
            };
            tokio::spawn(async move {
                if let Err(error) = recording.run(tracker).await {
                    tracing::error!(capture = id, %error, "capture could not be stored");
                }
            });
        }
        None => {
            tracker.begin_capture(site_id, &capture);
            let running = capture.clone();
            tokio::spawn(async move {
                if let Err(error) = tracker.run_capture(running).await {
                    tracing::error!(capture = id, %error, "capture could not be stored");
                }
            });
        }
    }
    Ok(capture)
}

/// The capture as it stands: with the reads collected so far while this instance records it,
/// and failed once it is abandoned (the server recording it stopped).
pub async fn current(state: &AppState, site_id: i64, id: i64) -> ServiceResult<Option<Capture>> {
    let Some(mut capture) = state.store.capture(site_id, id).await? else {
        return Ok(None);
    };
    if capture.status != CaptureStatus::Recording {
        return Ok(Some(capture));
    }
    if let Some(reads) = state.tracker.capture_reads(site_id, id) {
        capture.reads = reads as i64;
    } else if tracking::is_abandoned(&capture, Utc::now()) {
        state
            .store
            .finish_capture(
                id,
                CaptureStatus::Failed,
                capture.reads,
                None,
                Some(ABANDONED),
            )
            .await?;
        capture.status = CaptureStatus::Failed;
        capture.error = Some(ABANDONED.to_owned());
    }
    Ok(Some(capture))
}
