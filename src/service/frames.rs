//! Frame use cases: an upload checked, queued for the workers and recorded; its result stored,
//! its vision fixes offered to the tracker and published on the stream.

use std::sync::Arc;

use bytes::Bytes;
use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use tokio::sync::oneshot;
use utoipa::ToSchema;

use super::teaching::{self, TeachingTarget};
use super::{ServiceError, ServiceResult, detectors, image_end, lookup, sites};
use crate::events::EventKey;
use crate::fusion::pipeline::{Mode, RfidPrior};
use crate::fusion::{FixSource, LocationFix};
use crate::geometry::PixelRect;
use crate::metrics::FrameStage;
use crate::state::AppState;
use crate::store::{FrameStatus, StoredCamera, TextEnum};
use crate::tracking::vision::{FrameComputed, FrameJob, FrameJobError, FrameTicket, OwnedTarget};
use crate::tracking::{FixOrigin, SiteRuntime};
use crate::vision::codec;
use crate::vision::depth::ObjectSize;

/// Seconds a client should wait after a full queue refused its frame before sending the next.
pub const FRAME_RETRY_AFTER_S: u32 = 1;
/// The outcome labels of the frame counter.
const DONE: &str = "done";
const FAILED: &str = "failed";

#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub struct RectView {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
}

impl From<PixelRect> for RectView {
    fn from(r: PixelRect) -> Self {
        Self {
            x: r.x,
            y: r.y,
            w: r.w,
            h: r.h,
        }
    }
}

#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct DetectionView {
    pub object_id: i64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub error_m: f64,
    /// `depth` or `rgb`: a frame's fixes are never `rfid`.
    pub source: FixSource,
    pub score: f32,
    /// The detector's calibrated probability that the box holds the object.
    pub probability: f64,
    /// The probability that this fix is the object, given the detector, the RFID estimate and
    /// the depth check.
    pub confidence: f64,
    pub bbox: RectView,
    pub ros1: RectView,
    pub ros2: Option<RectView>,
}

#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, ToSchema)]
pub struct TimingsMs {
    pub decode: f64,
    pub rfid: f64,
    pub depth: f64,
    pub hog: f64,
    pub total: f64,
}

/// A frame's result as answered and as stored.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FrameResult {
    pub frame_id: i64,
    pub camera_id: i64,
    pub status: FrameStatus,
    pub mode: Mode,
    pub captured_at: DateTime<Utc>,
    pub timings_ms: TimingsMs,
    pub detections: Vec<DetectionView>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl FrameResult {
    /// A result without detections or timings, in `status`.
    fn empty(
        frame_id: i64,
        camera_id: i64,
        status: FrameStatus,
        mode: Mode,
        captured_at: DateTime<Utc>,
    ) -> Self {
        Self {
            frame_id,
            camera_id,
            status,
            mode,
            captured_at,
            timings_ms: TimingsMs::default(),
            detections: Vec::new(),
            error: None,
        }
    }

    /// The result of a frame that could not be processed, saying why.
    pub fn failed(
        frame_id: i64,
        camera_id: i64,
        mode: Mode,
        captured_at: DateTime<Utc>,
        error: impl std::fmt::Display,
    ) -> Self {
        Self {
            error: Some(error.to_string()),
            ..Self::empty(frame_id, camera_id, FrameStatus::Failed, mode, captured_at)
        }
    }

    fn done(
        frame_id: i64,
        camera_id: i64,
        mode: Mode,
        captured_at: DateTime<Utc>,
        computed: &FrameComputed,
    ) -> Self {
        let t = computed.outcome.timings;
        Self {
            timings_ms: TimingsMs {
                decode: computed.decode_ms,
                rfid: t.rfid,
                depth: t.depth,
                hog: t.hog,
                total: computed.total_ms,
            },
            detections: computed
                .outcome
                .found
                .iter()
                .map(|f| DetectionView {
                    object_id: f.object_id,
                    x: f.x,
                    y: f.y,
                    z: f.z,
                    error_m: f.error_m,
                    source: f.source,
                    score: f.score,
                    probability: f.probability,
                    confidence: f.confidence,
                    bbox: f.bbox.into(),
                    ros1: f.ros1.into(),
                    ros2: f.ros2.map(Into::into),
                })
                .collect(),
            ..Self::empty(frame_id, camera_id, FrameStatus::Done, mode, captured_at)
        }
    }
}

/// The `frame` event on the stream.
#[derive(Serialize)]
struct FrameEvent<'a> {
    #[serde(rename = "type")]
    kind: &'static str,
    camera_id: i64,
    frame_id: i64,
    detections: &'a [DetectionView],
    timings_ms: TimingsMs,
}

/// An uploaded frame, still encoded.
pub struct FrameUpload {
    pub rgb: Bytes,
    pub depth: Option<Bytes>,
    pub captured_at: DateTime<Utc>,
}

/// A frame accepted by the workers, whose result is still to come.
pub struct PendingFrame {
    state: AppState,
    camera: StoredCamera,
    runtime: Arc<SiteRuntime>,
    frame_id: i64,
    mode: Mode,
    captured_at: DateTime<Utc>,
    done: oneshot::Receiver<Result<FrameComputed, FrameJobError>>,
    /// The uploaded image, for what the frame teaches once processed.
    rgb: Bytes,
    teaching: Vec<TeachingTarget>,
}

/// What is stored of a frame.
pub enum StoredResult {
    /// The finished result, as the JSON document it was stored as.
    Finished(String),
    /// Not processed yet.
    Pending(FrameResult),
}

/// Stores a frame's result as the JSON document GET answers with.
async fn record(state: &AppState, result: &FrameResult) -> ServiceResult<()> {
    let json = serde_json::to_string(result).expect("a frame result serialises");
    Ok(state
        .store
        .finish_frame(result.frame_id, result.status, &json)
        .await?)
}

/// Every object of the site with what the pipeline needs to look for it, and what teaching
/// needs to know of it once the frame is processed.
async fn targets(
    state: &AppState,
    runtime: &Arc<SiteRuntime>,
) -> ServiceResult<(Vec<OwnedTarget>, Vec<TeachingTarget>)> {
    let delta_m = sites::effective_delta_m(runtime).await?;
    let mut targets = Vec::with_capacity(runtime.objects.len());
    let mut teaching = Vec::with_capacity(runtime.objects.len());
    for (&object_id, object) in &runtime.objects {
        let fix = state.tracker.latest_rfid_fix(object_id);
        let rfid = fix.map(|f| RfidPrior::new(f.x, f.y, f.error_m));
        let detector = detectors::detector(state, object_id).await?;
        teaching.push(TeachingTarget {
            object_id,
            rfid,
            heard_ms: fix.map(|f| f.timestamp_ms),
            delta_m,
            height_m: object.height_m,
            window: detector.as_ref().map(|d| d.params.window),
        });
        targets.push(OwnedTarget {
            object_id,
            size: ObjectSize {
                width_m: object.width_m,
                height_m: object.height_m,
            },
            rfid,
            delta_m,
            detector,
        });
    }
    Ok((targets, teaching))
}

/// Refuses bytes after the end of an image: they would be kept and served back with it. An
/// image whose end cannot be found is left to the decoder to refuse.
fn refuse_trailing_bytes(field: &str, bytes: &[u8]) -> ServiceResult<()> {
    match image_end::encoded_len(bytes) {
        Some(len) if len < bytes.len() => Err(ServiceError::invalid(format!(
            "{field}: {} bytes follow the end of the image; send the image alone",
            bytes.len() - len
        ))),
        _ => Ok(()),
    }
}

/// Checks the upload's headers against the camera (so a wrong upload costs no decode), queues
/// it for the workers and records it; returns once its images have decoded. A frame whose
/// images do not decode is recorded as failed and refused.
pub async fn submit(
    state: &AppState,
    camera: StoredCamera,
    mode: Mode,
    upload: FrameUpload,
) -> ServiceResult<PendingFrame> {
    submit_as(state, camera, mode, upload, None).await
}

/// Checks an upload's headers against its camera: a wrong upload costs no decode.
fn check_upload(camera: &StoredCamera, upload: &FrameUpload) -> ServiceResult<()> {
    let size = (camera.width, camera.height);
    refuse_trailing_bytes("rgb", &upload.rgb)?;
    if let Some(depth) = &upload.depth {
        refuse_trailing_bytes("depth", depth)?;
    }
    let info = codec::probe("rgb", &upload.rgb)?;
    if (info.width, info.height) != size {
        return Err(ServiceError::invalid(format!(
            "rgb: the image is {}x{}, the camera's is {}x{}",
            info.width, info.height, size.0, size.1
        )));
    }
    if let Some(depth) = &upload.depth {
        codec::check_depth(depth, size)?;
    }
    Ok(())
}

/// What became of an upload: queued here, or passed to the instance of the cluster that runs
/// the camera's site.
pub enum Submitted {
    Here(Box<PendingFrame>),
    Forwarded { frame_id: i64 },
}

/// Submits an upload where its site runs: here, or (in a cluster, when another instance owns
/// the site) recorded as queued and published for the owner.
pub async fn submit_anywhere(
    state: &AppState,
    camera: StoredCamera,
    mode: Mode,
    upload: FrameUpload,
) -> ServiceResult<Submitted> {
    let Some(cluster) = state.cluster.as_ref().filter(|c| !c.owns(camera.site_id)) else {
        return Ok(Submitted::Here(Box::new(
            submit(state, camera, mode, upload).await?,
        )));
    };
    check_upload(&camera, &upload)?;
    cluster.check_frame_size(
        upload.rgb.len(),
        upload.depth.as_ref().map_or(0, Bytes::len),
    )?;
    let frame_id = state
        .store
        .create_frame(camera.id, mode, upload.captured_at)
        .await?;
    let meta = crate::cluster::wire::FrameMeta {
        camera_id: camera.id,
        frame_id,
        mode: mode.as_text().to_owned(),
        captured_ms: upload.captured_at.timestamp_millis(),
        rgb_len: upload.rgb.len(),
    };
    let forwarded = cluster
        .forward_frame(camera.site_id, &meta, &upload.rgb, upload.depth.as_deref())
        .await;
    if let Err(error) = forwarded {
        let failed = FrameResult::failed(frame_id, camera.id, mode, upload.captured_at, &error);
        record(state, &failed).await?;
        return Err(error.into());
    }
    Ok(Submitted::Forwarded { frame_id })
}

/// How long a request with `wait=true` waits for a frame another instance processes.
pub const FORWARDED_WAIT: std::time::Duration = std::time::Duration::from_secs(60);

/// The stored result of a frame processed elsewhere, once it is there.
pub async fn wait_stored(state: &AppState, camera_id: i64, frame_id: i64) -> ServiceResult<String> {
    let deadline = tokio::time::Instant::now() + FORWARDED_WAIT;
    loop {
        if let StoredResult::Finished(json) = stored_result(state, camera_id, frame_id).await? {
            return Ok(json);
        }
        if tokio::time::Instant::now() >= deadline {
            return Err(ServiceError::Busy {
                detail: format!(
                    "frame {frame_id} is still queued on the instance that runs its site; \
                     GET it later"
                ),
                retry_after_s: FRAME_RETRY_AFTER_S,
            });
        }
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
}

/// Records a frame that could not be processed as failed, saying why.
pub async fn record_failure(
    state: &AppState,
    camera: &StoredCamera,
    frame_id: i64,
    mode: Mode,
    captured_at: DateTime<Utc>,
    error: &impl std::fmt::Display,
) -> ServiceResult<()> {
    state.metrics.frame(FAILED, None);
    record(
        state,
        &FrameResult::failed(frame_id, camera.id, mode, captured_at, error),
    )
    .await
}

/// [`submit`], for a frame whose row exists already (`frame_id`: made by the instance of the
/// cluster that received it) or is to be made (`None`).
pub async fn submit_as(
    state: &AppState,
    camera: StoredCamera,
    mode: Mode,
    upload: FrameUpload,
    frame_id: Option<i64>,
) -> ServiceResult<PendingFrame> {
    check_upload(&camera, &upload)?;
    let runtime = lookup::site_runtime(state, camera.site_id).await?;
    let (targets, teaching) = if mode == Mode::Rfid {
        (Vec::new(), Vec::new())
    } else {
        targets(state, &runtime).await?
    };
    let job = FrameJob {
        camera: camera.model().map_err(ServiceError::internal)?,
        depth_scale_m: camera.depth_scale_m,
        rgb: upload.rgb.clone(),
        depth: upload.depth,
        mode,
        targets,
    };
    let queued = state.metrics.job_queued();
    let FrameTicket { decoded, done } =
        state
            .vision
            .submit_frame(job)
            .map_err(|full| ServiceError::Busy {
                detail: format!("{full}; retry in {FRAME_RETRY_AFTER_S} s"),
                retry_after_s: FRAME_RETRY_AFTER_S,
            })?;
    let frame_id = match frame_id {
        Some(id) => id,
        None => {
            state
                .store
                .create_frame(camera.id, mode, upload.captured_at)
                .await?
        }
    };
    let decoded = decoded.await;
    drop(queued);
    if let Ok(Err(error)) = decoded {
        state.metrics.frame(FAILED, None);
        let failed = FrameResult::failed(frame_id, camera.id, mode, upload.captured_at, &error);
        record(state, &failed).await?;
        return Err(error.into());
    }
    state
        .vision
        .keep_image(camera.id, frame_id, upload.rgb.clone());
    Ok(PendingFrame {
        state: state.clone(),
        camera,
        runtime,
        frame_id,
        mode,
        captured_at: upload.captured_at,
        done,
        rgb: upload.rgb,
        teaching,
    })
}

impl PendingFrame {
    pub fn frame_id(&self) -> i64 {
        self.frame_id
    }

    /// Waits for the workers, then records the result: stored, vision fixes offered to the
    /// tracker, event published.
    pub async fn finish(self) -> ServiceResult<FrameResult> {
        let computed = self.done.await.unwrap_or(Err(FrameJobError::WorkerGone));
        let (state, camera, frame_id) = (&self.state, &self.camera, self.frame_id);
        let (result, regions) = match computed {
            Ok(computed) => (
                FrameResult::done(frame_id, camera.id, self.mode, self.captured_at, &computed),
                computed.outcome.regions,
            ),
            Err(error) => (
                FrameResult::failed(frame_id, camera.id, self.mode, self.captured_at, error),
                Vec::new(),
            ),
        };
        record(state, &result).await?;
        observe(state, &result);
        for found in &result.detections {
            let fix = LocationFix {
                x: found.x,
                y: found.y,
                z: found.z,
                error_m: found.error_m,
                source: found.source,
                timestamp_ms: self.captured_at.timestamp_millis(),
            };
            let origin = FixOrigin {
                frame_id: Some(frame_id),
                camera_id: Some(camera.id),
            };
            state
                .tracker
                .offer_vision(
                    &self.runtime,
                    found.object_id,
                    fix,
                    found.confidence,
                    origin,
                )
                .await?;
        }
        let event = FrameEvent {
            kind: "frame",
            camera_id: camera.id,
            frame_id,
            detections: &result.detections,
            timings_ms: result.timings_ms,
        };
        state.tracker.events().publish(
            camera.site_id,
            EventKey::Camera(camera.id),
            Vec::new(),
            &event,
        );
        teaching::learn_from_frame(
            state,
            camera,
            frame_id,
            self.captured_at,
            &self.rgb,
            &self.teaching,
            &regions,
        )
        .await;
        Ok(result)
    }

    /// Records the result when it comes, without anyone waiting for it; a failure to record
    /// is logged.
    pub fn finish_in_background(self) {
        let frame_id = self.frame_id;
        tokio::spawn(async move {
            if let Err(error) = self.finish().await {
                tracing::error!(frame = frame_id, error = %error, "frame result could not be recorded");
            }
        });
    }
}

/// Counts a finished frame and, when it was processed, the time of each stage.
fn observe(state: &AppState, result: &FrameResult) {
    let t = result.timings_ms;
    match result.status {
        FrameStatus::Done => state.metrics.frame(
            DONE,
            Some([
                (FrameStage::Decode, t.decode),
                (FrameStage::Rfid, t.rfid),
                (FrameStage::Depth, t.depth),
                (FrameStage::Hog, t.hog),
                (FrameStage::Total, t.total),
            ]),
        ),
        _ => state.metrics.frame(FAILED, None),
    }
}

/// A frame's stored result, or its placeholder while it is queued.
pub async fn stored_result(
    state: &AppState,
    camera_id: i64,
    frame_id: i64,
) -> ServiceResult<StoredResult> {
    let frame = state
        .store
        .frame(camera_id, frame_id)
        .await?
        .ok_or_else(|| ServiceError::not_found("frame", frame_id))?;
    Ok(match frame.result_json {
        Some(json) => StoredResult::Finished(json),
        None => StoredResult::Pending(FrameResult::empty(
            frame_id,
            camera_id,
            frame.status,
            frame.mode,
            frame.captured_at,
        )),
    })
}

/// The stored result of the camera's newest processed frame: what the stream last said about
/// it, for a client that connected after.
pub async fn latest_result(state: &AppState, camera_id: i64) -> ServiceResult<String> {
    lookup::existing_camera(state, camera_id).await?;
    state
        .store
        .latest_finished_frame(camera_id)
        .await?
        .ok_or_else(|| {
            ServiceError::NotFound(format!("camera {camera_id} has no processed frame yet"))
        })
}

/// The uploaded image of one of the camera's latest frames, with its content type.
pub fn kept_image(
    state: &AppState,
    camera_id: i64,
    frame_id: i64,
) -> ServiceResult<(Bytes, &'static str)> {
    let image = state.vision.image(camera_id, frame_id).ok_or_else(|| {
        ServiceError::NotFound(format!(
            "frame {frame_id} of camera {camera_id} is not kept (only the latest are)"
        ))
    })?;
    let content_type = match codec::probe("rgb", &image) {
        Ok(info) if info.format == image::ImageFormat::Jpeg => "image/jpeg",
        _ => "image/png",
    };
    Ok((image, content_type))
}
