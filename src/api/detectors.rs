//! Detector training: sample upload, training in the worker pool, versioned models.

use std::sync::Arc;

use axum::extract::State;
use axum::extract::multipart::{Multipart, MultipartRejection};
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::frames::{decode_problem, multipart_rejection};
use super::objects::existing_object;
use super::problem::{ApiError, ApiResult, Problem};
use super::validate;
use crate::app::AppState;
use crate::fusion::pipeline::{ObjectDetector, default_detect_options};
use crate::vision::codec;
use crate::vision::{DetectorTrainOptions, HogParams, ImageRef, TrainedDetector, train_detector};

/// Upload bodies of many training images; 330 positives and 600 scenes as PNG fit well.
pub const SAMPLES_BODY_LIMIT: usize = 256 * 1024 * 1024;
/// Thinner samples carry no shape to learn from, whatever they are resized to.
const MIN_SAMPLE_SIDE_PX: u32 = 4;
pub const LABELS: &[&str] = &["frontal", "side", "negative"];

#[derive(Debug, Serialize, ToSchema)]
pub struct SampleCounts {
    pub frontal: i64,
    pub side: i64,
    pub negative: i64,
}

#[derive(Debug, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TrainRequest {
    /// SVM cost; absent = chosen by 5-fold cross-validation.
    pub c: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ViewSummary {
    pub positives: usize,
    pub negatives: usize,
    pub hard_negatives: usize,
    pub c: f64,
    pub train_accuracy: f64,
    pub cv_accuracy: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct Views {
    pub frontal: ViewSummary,
    pub side: ViewSummary,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct DetectorSummary {
    pub object_id: i64,
    pub version: i64,
    pub window: [usize; 2],
    pub views: Views,
    pub trained_at: chrono::DateTime<chrono::Utc>,
}

fn view_summary(trained: &TrainedDetector) -> ViewSummary {
    ViewSummary {
        positives: trained.positives,
        negatives: trained.negatives,
        hard_negatives: trained.hard_negatives,
        c: trained.c,
        train_accuracy: trained.train_accuracy,
        cv_accuracy: trained.cv_accuracy,
    }
}

/// The object's newest detector, from the cache or the store.
pub async fn detector(state: &AppState, object_id: i64) -> ApiResult<Option<Arc<ObjectDetector>>> {
    if let Some(cached) = state.vision.cached_detector(object_id) {
        return Ok(cached);
    }
    let detector = match state.store.latest_detector(object_id).await? {
        Some(stored) => Some(Arc::new(
            serde_json::from_str::<ObjectDetector>(&stored.model_json)
                .map_err(ApiError::internal)?,
        )),
        None => None,
    };
    state.vision.cache_detector(object_id, detector.clone());
    Ok(detector)
}

#[utoipa::path(operation_id = "detectors_add_samples", post, path = "/api/v1/objects/{object}/samples", tag = "detectors", params(("object" = i64, Path)),
    request_body(content = String, description = "multipart/form-data: `label` (frontal, side or negative) then one or more `image` parts (PNG or JPEG); positives are resized to the window, negatives may be whole scenes",
        content_type = "multipart/form-data"),
    responses((status = 201, description = "Stored; the object's sample counts", body = SampleCounts),
              (status = 400, description = "Malformed multipart body", body = Problem),
              (status = 404, description = "No such object", body = Problem),
              (status = 415, description = "Not multipart, or an image neither PNG nor JPEG", body = Problem),
              (status = 422, description = "Missing or unknown label, no image, corrupt image", body = Problem)))]
pub async fn add_samples(
    State(state): State<AppState>,
    Path(object_id): Path<i64>,
    multipart: Result<Multipart, MultipartRejection>,
) -> ApiResult<(StatusCode, Json<SampleCounts>)> {
    existing_object(&state, object_id).await?;
    let mut multipart = multipart.map_err(multipart_rejection)?;
    let mut label: Option<String> = None;
    let mut images = Vec::new();
    while let Some(field) = multipart
        .next_field()
        .await
        .map_err(|e| ApiError::BadRequest(format!("malformed multipart body: {}", e.body_text())))?
    {
        let name = field.name().unwrap_or("").to_owned();
        let bytes = field.bytes().await.map_err(|e| {
            ApiError::BadRequest(format!("malformed multipart body: {}", e.body_text()))
        })?;
        match name.as_str() {
            "label" => {
                let text = String::from_utf8_lossy(&bytes).trim().to_owned();
                label = Some(validate::one_of("label", &text, LABELS)?.to_owned());
            }
            "image" => images.push(bytes),
            other => {
                return Err(ApiError::invalid(format!(
                    "unknown form field {other:?}: send label and image"
                )));
            }
        }
    }
    let label =
        label.ok_or_else(|| ApiError::invalid("label is missing: frontal, side or negative"))?;
    if images.is_empty() {
        return Err(ApiError::invalid("no image part"));
    }
    let checked = tokio::task::spawn_blocking(move || {
        images
            .into_iter()
            .enumerate()
            .map(|(i, bytes)| {
                let info = codec::probe("image", &bytes).map_err(decode_problem)?;
                if info.width < MIN_SAMPLE_SIDE_PX || info.height < MIN_SAMPLE_SIDE_PX {
                    return Err(ApiError::invalid(format!("image {i}: {}x{} is smaller than {MIN_SAMPLE_SIDE_PX}x{MIN_SAMPLE_SIDE_PX}", info.width, info.height)));
                }
                codec::decode_rgb(&bytes, (info.width, info.height)).map_err(|e| ApiError::invalid(format!("image {i}: {e}")))?;
                Ok((label.clone(), info.width, info.height, bytes.to_vec()))
            })
            .collect::<ApiResult<Vec<_>>>()
    })
    .await
    .map_err(ApiError::internal)??;
    state.store.add_samples(object_id, &checked).await?;
    let (frontal, side, negative) = state.store.sample_counts(object_id).await?;
    Ok((
        StatusCode::CREATED,
        Json(SampleCounts {
            frontal,
            side,
            negative,
        }),
    ))
}

#[utoipa::path(operation_id = "detectors_train", post, path = "/api/v1/objects/{object}/detector/train", tag = "detectors", params(("object" = i64, Path)),
    request_body = TrainRequest,
    responses((status = 200, description = "Trained and stored as the newest version", body = DetectorSummary),
              (status = 404, description = "No such object", body = Problem),
              (status = 422, description = "Samples missing for a view, or invalid C", body = Problem),
              (status = 503, description = "The worker queue is full", body = Problem)))]
pub async fn train(
    State(state): State<AppState>,
    Path(object_id): Path<i64>,
    Json(request): Json<TrainRequest>,
) -> ApiResult<Json<DetectorSummary>> {
    let object = existing_object(&state, object_id).await?;
    let mut options = DetectorTrainOptions::default();
    if let Some(c) = request.c {
        options.svm.c_grid = vec![validate::in_range("c", c, 1e-6, 1e6)?];
    }
    let samples = state.store.samples(object_id).await?;
    let count = |label: &str| samples.iter().filter(|s| s.label == label).count();
    for label in LABELS {
        if count(label) == 0 {
            return Err(ApiError::invalid(format!(
                "no {label} samples yet: upload some to POST /api/v1/objects/{object_id}/samples"
            )));
        }
    }
    let params =
        HogParams::with_window(object.window.width as usize, object.window.height as usize);
    let work = move || -> Result<(ObjectDetector, Views), String> {
        let decoded: Vec<(String, image::RgbImage)> = samples
            .iter()
            .map(|s| {
                let info = codec::probe("image", &s.image).map_err(|e| e.to_string())?;
                let rgb = codec::decode_rgb(&s.image, (info.width, info.height))
                    .map_err(|e| e.to_string())?;
                Ok((s.label.clone(), rgb))
            })
            .collect::<Result<_, String>>()?;
        let views = |label: &str| -> Result<Vec<ImageRef<'_>>, String> {
            decoded
                .iter()
                .filter(|(l, _)| l == label)
                .map(|(_, rgb)| {
                    ImageRef::new(rgb.width() as usize, rgb.height() as usize, 3, rgb.as_raw())
                        .map_err(|e| e.to_string())
                })
                .collect()
        };
        let negatives = views("negative")?;
        let frontal = train_detector(&views("frontal")?, &negatives, &params, &options)
            .map_err(|e| e.to_string())?;
        let side = train_detector(&views("side")?, &negatives, &params, &options)
            .map_err(|e| e.to_string())?;
        let summary = Views {
            frontal: view_summary(&frontal),
            side: view_summary(&side),
        };
        let detector = ObjectDetector {
            params,
            frontal: frontal.svm,
            side: side.svm,
            options: default_detect_options(),
            calibration: None,
        };
        Ok((detector, summary))
    };
    let finished = state
        .vision
        .submit(work)
        .map_err(|full| ApiError::Unavailable {
            detail: format!("{full}; retry in a few seconds"),
            retry_after_s: 5,
        })?;
    let (detector, views) = finished
        .await
        .map_err(ApiError::internal)?
        .map_err(|e| ApiError::invalid(format!("training failed: {e}")))?;
    let model_json = serde_json::to_string(&detector).expect("a detector serialises");
    let mut summary = DetectorSummary {
        object_id,
        version: 0,
        window: [params.window.0, params.window.1],
        views,
        trained_at: chrono::Utc::now(),
    };
    let summary_json = serde_json::to_string(&summary).expect("a summary serialises");
    summary.version = state
        .store
        .save_detector(object_id, &model_json, &summary_json)
        .await?;
    state
        .vision
        .cache_detector(object_id, Some(Arc::new(detector)));
    Ok(Json(summary))
}

#[utoipa::path(operation_id = "detectors_get", get, path = "/api/v1/objects/{object}/detector", tag = "detectors", params(("object" = i64, Path)),
    responses((status = 200, description = "The newest detector's summary", body = DetectorSummary),
              (status = 404, description = "No such object, or not trained yet", body = Problem)))]
pub async fn get(
    State(state): State<AppState>,
    Path(object_id): Path<i64>,
) -> ApiResult<Json<DetectorSummary>> {
    existing_object(&state, object_id).await?;
    let stored = state
        .store
        .latest_detector(object_id)
        .await?
        .ok_or_else(|| {
            ApiError::NotFound(format!("object {object_id} has no trained detector yet"))
        })?;
    let mut summary: DetectorSummary =
        serde_json::from_str(&stored.summary_json).map_err(ApiError::internal)?;
    summary.version = stored.version;
    Ok(Json(summary))
}
