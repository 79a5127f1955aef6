//! Frames: RGB-D uploads through the fused pipeline, and their results.

use axum::body::Bytes;
use axum::extract::State;
use axum::extract::multipart::{Multipart, MultipartError, MultipartRejection};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::cameras::{camera_model, existing_camera};
use super::extract::{Json, Path, Query};
use super::problem::{ApiError, ApiResult, Problem};
use super::validate;
use crate::app::AppState;
use crate::fusion::pipeline::{Mode, RfidPrior};
use crate::fusion::{FixSource, LocationFix};
use crate::geometry::PixelRect;
use crate::store::Camera;
use crate::tracking::vision::{FrameComputed, FrameError, FrameJob, FrameTicket, OwnedTarget};
use crate::tracking::{FixOrigin, SiteRuntime};
use crate::vision::codec::{self, DecodeError};
use crate::vision::depth::ObjectSize;

/// A 640x480 RGB PNG is about 1 MB and its 16-bit depth about 0.6 MB; 1920x1080 pairs fit too.
pub const FRAME_BODY_LIMIT: usize = 32 * 1024 * 1024;
/// Seconds a client should wait after a 503 before sending the next frame.
pub const RETRY_AFTER_S: u32 = 1;

#[derive(Debug, Deserialize, IntoParams)]
pub struct FrameQuery {
    /// Answer with the result (200) instead of 202 at once.
    pub wait: Option<bool>,
    /// `fused` (default), `rgb` (whole image, no RFID) or `rfid` (no vision).
    pub mode: Option<String>,
}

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
    /// `depth` or `rgb`.
    pub source: String,
    pub score: f32,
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

#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FrameResult {
    pub frame_id: i64,
    pub camera_id: i64,
    /// `queued`, `done` or `failed`.
    pub status: String,
    pub mode: String,
    pub captured_at: DateTime<Utc>,
    pub timings_ms: TimingsMs,
    pub detections: Vec<DetectionView>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct FrameAccepted {
    pub frame_id: i64,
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

fn parse_mode(mode: Option<&str>) -> ApiResult<Mode> {
    match mode.unwrap_or("fused") {
        "fused" => Ok(Mode::Fused),
        "rgb" => Ok(Mode::Rgb),
        "rfid" => Ok(Mode::Rfid),
        other => Err(ApiError::invalid(format!(
            "mode must be fused, rgb or rfid, got {other:?}"
        ))),
    }
}

fn multipart_problem(error: MultipartError) -> ApiError {
    if error.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::PayloadTooLarge(format!("the frame is larger than {FRAME_BODY_LIMIT} bytes"))
    } else {
        ApiError::BadRequest(format!("malformed multipart body: {}", error.body_text()))
    }
}

pub fn multipart_rejection(rejection: MultipartRejection) -> ApiError {
    ApiError::UnsupportedMediaType(format!(
        "send multipart/form-data: {}",
        rejection.body_text()
    ))
}

pub fn decode_problem(error: DecodeError) -> ApiError {
    match error {
        DecodeError::UnsupportedFormat { .. } => ApiError::UnsupportedMediaType(error.to_string()),
        other => ApiError::invalid(other.to_string()),
    }
}

struct Upload {
    rgb: Bytes,
    depth: Option<Bytes>,
    captured_at: DateTime<Utc>,
}

async fn read_upload(mut multipart: Multipart) -> ApiResult<Upload> {
    let (mut rgb, mut depth, mut captured_at) = (None, None, None);
    while let Some(field) = multipart.next_field().await.map_err(multipart_problem)? {
        let name = field.name().unwrap_or("").to_owned();
        let bytes = field.bytes().await.map_err(multipart_problem)?;
        match name.as_str() {
            "rgb" => rgb = Some(bytes),
            "depth" => depth = Some(bytes),
            "timestamp" => {
                let text = std::str::from_utf8(&bytes)
                    .map_err(|_| ApiError::invalid("timestamp must be text"))?;
                let parsed = DateTime::parse_from_rfc3339(text.trim()).map_err(|e| {
                    ApiError::invalid(format!("timestamp: {e} (RFC 3339 expected)"))
                })?;
                captured_at = Some(parsed.with_timezone(&Utc));
            }
            other => {
                return Err(ApiError::invalid(format!(
                    "unknown form field {other:?}: send rgb, depth and timestamp"
                )));
            }
        }
    }
    Ok(Upload {
        rgb: rgb.ok_or_else(|| ApiError::invalid("the rgb image is missing"))?,
        depth,
        captured_at: match captured_at {
            Some(at) => {
                let now_ms = Utc::now().timestamp_millis();
                validate::not_future("timestamp", at.timestamp_millis(), now_ms)?;
                at
            }
            None => Utc::now(),
        },
    })
}

/// Every object of the site with what the pipeline needs to look for it.
async fn targets(
    state: &AppState,
    runtime: &std::sync::Arc<SiteRuntime>,
) -> ApiResult<Vec<OwnedTarget>> {
    let delta_m = super::sites::effective_delta_m(runtime).await?;
    let mut targets = Vec::with_capacity(runtime.objects.len());
    for (&object_id, object) in &runtime.objects {
        targets.push(OwnedTarget {
            object_id,
            size: ObjectSize {
                width_m: object.width_m,
                height_m: object.height_m,
            },
            rfid: state
                .tracker
                .latest_rfid_fix(object_id)
                .map(|f| RfidPrior::new(f.x, f.y, f.error_m)),
            delta_m,
            detector: super::detectors::detector(state, object_id).await?,
        });
    }
    Ok(targets)
}

fn result_view(
    camera: &Camera,
    frame_id: i64,
    mode: Mode,
    captured_at: DateTime<Utc>,
    computed: &FrameComputed,
) -> FrameResult {
    let t = computed.outcome.timings;
    FrameResult {
        frame_id,
        camera_id: camera.id,
        status: "done".into(),
        mode: mode.as_str().into(),
        captured_at,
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
                source: f.source.as_str().into(),
                score: f.score,
                bbox: f.bbox.into(),
                ros1: f.ros1.into(),
                ros2: f.ros2.map(Into::into),
            })
            .collect(),
        error: None,
    }
}

/// Records a processed frame: result stored, vision fixes offered, event published.
async fn finish(
    state: &AppState,
    camera: &Camera,
    runtime: &SiteRuntime,
    frame_id: i64,
    mode: Mode,
    captured_at: DateTime<Utc>,
    done: Result<FrameComputed, FrameError>,
) -> ApiResult<FrameResult> {
    let result = match done {
        Ok(computed) => result_view(camera, frame_id, mode, captured_at, &computed),
        Err(error) => FrameResult {
            frame_id,
            camera_id: camera.id,
            status: "failed".into(),
            mode: mode.as_str().into(),
            captured_at,
            timings_ms: TimingsMs::default(),
            detections: Vec::new(),
            error: Some(error.to_string()),
        },
    };
    let json = serde_json::to_string(&result).expect("a frame result serialises");
    state
        .store
        .finish_frame(frame_id, &result.status, &json)
        .await?;
    for found in &result.detections {
        let source = if found.source == "depth" {
            FixSource::Depth
        } else {
            FixSource::Rgb
        };
        let fix = LocationFix {
            x: found.x,
            y: found.y,
            z: found.z,
            error_m: found.error_m,
            source,
            timestamp_ms: captured_at.timestamp_millis(),
        };
        let origin = FixOrigin {
            frame_id: Some(frame_id),
            camera_id: Some(camera.id),
        };
        state
            .tracker
            .offer(runtime, found.object_id, fix, origin)
            .await?;
    }
    let event = FrameEvent {
        kind: "frame",
        camera_id: camera.id,
        frame_id,
        detections: &result.detections,
        timings_ms: result.timings_ms,
    };
    state
        .tracker
        .events()
        .publish(camera.site_id, Vec::new(), &event);
    Ok(result)
}

#[utoipa::path(operation_id = "frames_upload", post, path = "/api/v1/cameras/{camera}/frames", tag = "frames",
    params(("camera" = i64, Path), FrameQuery),
    request_body(content = String, description = "multipart/form-data: `rgb` (PNG or JPEG, the camera's size), `depth` (optional 16-bit PNG), `timestamp` (optional RFC 3339)",
        content_type = "multipart/form-data"),
    responses((status = 200, description = "With wait=true: the result", body = FrameResult),
              (status = 202, description = "Queued", body = FrameAccepted),
              (status = 400, description = "Malformed multipart body", body = Problem),
              (status = 404, description = "No such camera", body = Problem),
              (status = 413, description = "Body too large", body = Problem),
              (status = 415, description = "Not multipart, or an image neither PNG nor JPEG", body = Problem),
              (status = 422, description = "Wrong image size, 8-bit depth, truncated image, bad mode", body = Problem),
              (status = 503, description = "The worker queue is full; retry after the Retry-After seconds", body = Problem)))]
pub async fn upload(
    State(state): State<AppState>,
    Path(camera_id): Path<i64>,
    Query(query): Query<FrameQuery>,
    multipart: Result<Multipart, MultipartRejection>,
) -> ApiResult<Response> {
    let camera = existing_camera(&state, camera_id).await?;
    let mode = parse_mode(query.mode.as_deref())?;
    let upload = read_upload(multipart.map_err(multipart_rejection)?).await?;
    let size = (camera.width, camera.height);
    // Header checks before queueing, so a wrong upload costs no decode.
    let info = codec::probe("rgb", &upload.rgb).map_err(decode_problem)?;
    if (info.width, info.height) != size {
        return Err(ApiError::invalid(format!(
            "rgb: the image is {}x{}, the camera's is {}x{}",
            info.width, info.height, size.0, size.1
        )));
    }
    if let Some(depth) = &upload.depth {
        codec::check_depth(depth, size).map_err(decode_problem)?;
    }
    let runtime = state.runtime(camera.site_id).await?;
    let job = FrameJob {
        camera: camera_model(&camera).map_err(ApiError::internal)?,
        depth_scale_m: camera.depth_scale_m,
        rgb: upload.rgb.clone(),
        depth: upload.depth,
        mode,
        targets: if mode == Mode::Rfid {
            Vec::new()
        } else {
            targets(&state, &runtime).await?
        },
    };
    let FrameTicket { decoded, done } =
        state
            .vision
            .submit_frame(job)
            .map_err(|full| ApiError::Unavailable {
                detail: format!("{full}; retry in {RETRY_AFTER_S} s"),
                retry_after_s: RETRY_AFTER_S,
            })?;
    let frame_id = state
        .store
        .create_frame(camera.id, mode.as_str(), upload.captured_at)
        .await?;
    if let Ok(Err(error)) = decoded.await {
        let failed = FrameResult {
            frame_id,
            camera_id: camera.id,
            status: "failed".into(),
            mode: mode.as_str().into(),
            captured_at: upload.captured_at,
            timings_ms: TimingsMs::default(),
            detections: Vec::new(),
            error: Some(error.to_string()),
        };
        let json = serde_json::to_string(&failed).expect("a frame result serialises");
        state.store.finish_frame(frame_id, "failed", &json).await?;
        return Err(decode_problem(error));
    }
    state.vision.keep_image(camera.id, frame_id, upload.rgb);
    let done = async move { done.await.unwrap_or(Err(FrameError::WorkerGone)) };
    if query.wait.unwrap_or(false) {
        let result = finish(
            &state,
            &camera,
            &runtime,
            frame_id,
            mode,
            upload.captured_at,
            done.await,
        )
        .await?;
        return Ok(Json(result).into_response());
    }
    tokio::spawn(async move {
        let computed = done.await;
        if let Err(error) = finish(
            &state,
            &camera,
            &runtime,
            frame_id,
            mode,
            upload.captured_at,
            computed,
        )
        .await
        {
            tracing::error!(frame = frame_id, error = %error, "frame result could not be recorded");
        }
    });
    Ok((StatusCode::ACCEPTED, Json(FrameAccepted { frame_id })).into_response())
}

#[utoipa::path(operation_id = "frames_get", get, path = "/api/v1/cameras/{camera}/frames/{frame}", tag = "frames",
    params(("camera" = i64, Path), ("frame" = i64, Path)),
    responses((status = 200, description = "The frame's result (status queued until processed)", body = FrameResult),
              (status = 404, description = "No such camera or frame", body = Problem)))]
pub async fn get(
    State(state): State<AppState>,
    Path((camera_id, frame_id)): Path<(i64, i64)>,
) -> ApiResult<Response> {
    let frame = state
        .store
        .frame(camera_id, frame_id)
        .await?
        .ok_or_else(|| ApiError::not_found("frame", frame_id))?;
    match frame.result_json {
        Some(json) => Ok(([(header::CONTENT_TYPE, "application/json")], json).into_response()),
        None => Ok(Json(FrameResult {
            frame_id,
            camera_id,
            status: frame.status,
            mode: frame.mode,
            captured_at: frame.captured_at,
            timings_ms: TimingsMs::default(),
            detections: Vec::new(),
            error: None,
        })
        .into_response()),
    }
}

#[utoipa::path(operation_id = "frames_rgb", get, path = "/api/v1/cameras/{camera}/frames/{frame}/rgb", tag = "frames",
    params(("camera" = i64, Path), ("frame" = i64, Path)),
    responses((status = 200, description = "The uploaded image of one of the camera's latest frames", content_type = "image/png"),
              (status = 404, description = "No such frame, or no longer kept", body = Problem)))]
pub async fn rgb(
    State(state): State<AppState>,
    Path((camera_id, frame_id)): Path<(i64, i64)>,
) -> ApiResult<Response> {
    let image = state.vision.image(camera_id, frame_id).ok_or_else(|| {
        ApiError::NotFound(format!(
            "frame {frame_id} of camera {camera_id} is not kept (only the latest are)"
        ))
    })?;
    let content_type = match codec::probe("rgb", &image) {
        Ok(info) if info.format == image::ImageFormat::Jpeg => "image/jpeg",
        _ => "image/png",
    };
    Ok(([(header::CONTENT_TYPE, content_type)], image).into_response())
}
