//! Detector use cases: each object's newest detector (cached), training samples, and training
//! in the worker pool into a new stored version.

use std::sync::Arc;

use bytes::Bytes;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::{ServiceError, ServiceResult, TrainingError};
use crate::fusion::pipeline::ObjectDetector;
use crate::state::AppState;
use crate::store::{Object, SampleCounts, SampleLabel, SampleOrigin, TextEnum};
use crate::vision::codec;
use crate::vision::recipe::{self, HeldOut, RecipeOptions};
use crate::vision::{HogParams, ImageRef, PyramidMode, TrainedDetector};

/// Thinner samples carry no shape to learn from, whatever they are resized to.
pub const MIN_SAMPLE_SIDE_PX: u32 = 4;
/// Seconds to wait before retrying a training the full worker queue refused: a training takes
/// seconds, so a frame's one-second retry would only be refused again.
pub const TRAINING_RETRY_AFTER_S: u32 = 5;

/// How one view's SVM (frontal or side) was trained.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[schema(as = ViewSummary)]
pub struct DetectorViewSummary {
    pub positives: usize,
    pub negatives: usize,
    pub hard_negatives: usize,
    pub c: f64,
    pub train_accuracy: f64,
    pub cv_accuracy: Option<f64>,
}

/// The training summaries of a detector's two views.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[schema(as = Views)]
pub struct DetectorViews {
    pub frontal: DetectorViewSummary,
    pub side: DetectorViewSummary,
}

/// How the detector did on samples held out of its training (grouped cross-validation), at the
/// hit threshold chosen there.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct HeldOutSummary {
    /// Held-out object windows (mirror images included) and other windows (mined ones included).
    pub positives: usize,
    pub negatives: usize,
    pub precision: f64,
    pub recall: f64,
    /// SVM score a window needs to count as a detection.
    pub hit_threshold: f32,
}

/// How the detector's pyramid levels are computed: `exact` (OpenCV's, bit for bit) or `fast`
/// (one exact octave, the levels between approximated; several times faster).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Pyramid {
    #[default]
    Exact,
    Fast,
}

impl From<Pyramid> for PyramidMode {
    fn from(pyramid: Pyramid) -> Self {
        match pyramid {
            Pyramid::Exact => PyramidMode::Exact,
            Pyramid::Fast => PyramidMode::Fast,
        }
    }
}

/// A trained detector as shown, and as stored beside its model.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct DetectorSummary {
    pub object_id: i64,
    pub version: i64,
    pub window: [usize; 2],
    pub views: DetectorViews,
    /// Absent for detectors trained before held-out scores were kept.
    #[serde(default)]
    pub held_out: Option<HeldOutSummary>,
    /// Absent for detectors trained before the fast pyramid existed (they are exact).
    #[serde(default)]
    pub pyramid: Pyramid,
    pub trained_at: chrono::DateTime<chrono::Utc>,
}

impl From<&TrainedDetector> for DetectorViewSummary {
    fn from(trained: &TrainedDetector) -> Self {
        Self {
            positives: trained.positives,
            negatives: trained.negatives,
            hard_negatives: trained.hard_negatives,
            c: trained.c,
            train_accuracy: trained.train_accuracy,
            cv_accuracy: trained.cv_accuracy,
        }
    }
}

impl HeldOutSummary {
    fn new(held_out: &HeldOut, hit_threshold: f32) -> Self {
        Self {
            positives: held_out.positives,
            negatives: held_out.negatives,
            precision: held_out.precision,
            recall: held_out.recall,
            hit_threshold,
        }
    }
}

/// The object's newest detector, from the cache or the store; `None` until one is trained.
pub async fn detector(
    state: &AppState,
    object_id: i64,
) -> ServiceResult<Option<Arc<ObjectDetector>>> {
    if let Some(cached) = state.vision.cached_detector(object_id) {
        return Ok(cached);
    }
    let detector = match state.store.latest_detector(object_id).await? {
        Some(stored) => Some(Arc::new(
            serde_json::from_str::<ObjectDetector>(&stored.model_json)
                .map_err(ServiceError::internal)?,
        )),
        None => None,
    };
    state.vision.cache_detector(object_id, detector.clone());
    Ok(detector)
}

/// Checks every image (a PNG or JPEG at least `MIN_SAMPLE_SIDE_PX` a side that decodes), then
/// stores them all under `label`, saying where they came from; returns the object's sample
/// counts. Uploads and samples cut from live frames alike come through here.
pub async fn add_samples(
    state: &AppState,
    object_id: i64,
    label: SampleLabel,
    origin: SampleOrigin,
    images: Vec<Bytes>,
) -> ServiceResult<SampleCounts> {
    let checked = tokio::task::spawn_blocking(move || {
        images
            .into_iter()
            .enumerate()
            .map(|(i, bytes)| {
                let info = codec::probe("image", &bytes)?;
                if info.width < MIN_SAMPLE_SIDE_PX || info.height < MIN_SAMPLE_SIDE_PX {
                    return Err(ServiceError::invalid(format!(
                        "image {i}: {}x{} is smaller than {MIN_SAMPLE_SIDE_PX}x{MIN_SAMPLE_SIDE_PX}",
                        info.width, info.height
                    )));
                }
                codec::decode_rgb(&bytes, (info.width, info.height))
                    .map_err(|e| ServiceError::invalid(format!("image {i}: {e}")))?;
                Ok((label, info.width, info.height, bytes.to_vec()))
            })
            .collect::<ServiceResult<Vec<_>>>()
    })
    .await??;
    state.store.add_samples(object_id, origin, &checked).await?;
    Ok(state.store.sample_counts(object_id).await?)
}

/// Trains the object's detector on its samples with the one recipe (`vision::recipe`) in the
/// worker pool, stores it as its newest version and caches it. `c` fixes the SVM cost instead of choosing it by
/// cross-validation; `pyramid` is how frames are then searched.
pub async fn train(
    state: &AppState,
    object: &Object,
    c: Option<f64>,
    pyramid: Pyramid,
) -> ServiceResult<DetectorSummary> {
    let object_id = object.id;
    let mut options = RecipeOptions::default();
    if let Some(c) = c {
        options.training.svm.c_grid = vec![c];
    }
    let samples = state.store.samples(object_id).await?;
    for &label in SampleLabel::ALL {
        if !samples.iter().any(|s| s.label == label) {
            return Err(ServiceError::invalid(format!(
                "no {} samples yet: upload some to POST /api/v1/objects/{object_id}/samples",
                label.as_str()
            )));
        }
    }
    let params =
        HogParams::with_window(object.window.width as usize, object.window.height as usize);
    let work = move || -> Result<(ObjectDetector, DetectorViews, HeldOutSummary), TrainingError> {
        let decoded: Vec<(SampleLabel, image::RgbImage)> = samples
            .iter()
            .map(|s| {
                let info = codec::probe("image", &s.image)?;
                let rgb = codec::decode_rgb(&s.image, (info.width, info.height))?;
                Ok((s.label, rgb))
            })
            .collect::<Result<_, TrainingError>>()?;
        let views = |label: SampleLabel| -> Result<Vec<ImageRef<'_>>, TrainingError> {
            decoded
                .iter()
                .filter(|(l, _)| *l == label)
                .map(|(_, rgb)| {
                    Ok(ImageRef::new(
                        rgb.width() as usize,
                        rgb.height() as usize,
                        3,
                        rgb.as_raw(),
                    )?)
                })
                .collect()
        };
        let trained = recipe::train_object_detector(
            &views(SampleLabel::Frontal)?,
            &views(SampleLabel::Side)?,
            &views(SampleLabel::Negative)?,
            &params,
            &options,
        )?;
        let summary = DetectorViews {
            frontal: (&trained.frontal).into(),
            side: (&trained.side).into(),
        };
        let held_out =
            HeldOutSummary::new(&trained.held_out, trained.detector.options.hit_threshold);
        Ok((trained.detector, summary, held_out))
    };
    let queued = state.metrics.job_queued();
    let finished = state
        .vision
        .submit(move || {
            drop(queued);
            work()
        })
        .map_err(|full| ServiceError::Busy {
            detail: format!("{full}; retry in a few seconds"),
            retry_after_s: TRAINING_RETRY_AFTER_S,
        })?;
    let (mut detector, views, held_out) = finished.await.map_err(ServiceError::internal)??;
    detector.options.pyramid = pyramid.into();
    let model_json = serde_json::to_string(&detector).expect("a detector serialises");
    let mut summary = DetectorSummary {
        object_id,
        version: 0,
        window: [params.window.0, params.window.1],
        views,
        held_out: Some(held_out),
        pyramid,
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
    Ok(summary)
}

/// The summary of the object's newest detector.
pub async fn summary(state: &AppState, object_id: i64) -> ServiceResult<DetectorSummary> {
    let stored = state
        .store
        .latest_detector(object_id)
        .await?
        .ok_or_else(|| {
            ServiceError::NotFound(format!("object {object_id} has no trained detector yet"))
        })?;
    let mut summary: DetectorSummary =
        serde_json::from_str(&stored.summary_json).map_err(ServiceError::internal)?;
    // An imported detector's summary was written for the object it was exported from.
    summary.object_id = object_id;
    summary.version = stored.version;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::LinearSvm;

    /// Rows stored before calibration and held-out scores existed still load: the detector
    /// without a calibration (even odds at its threshold), the summary without held-out figures.
    #[test]
    fn detectors_stored_before_calibration_still_load() {
        let params = HogParams::PAPER;
        let svm = LinearSvm {
            weights: vec![0.0; params.descriptor_len()],
            bias: 0.0,
        };
        let mut options = crate::vision::default_detect_options();
        options.hit_threshold = 0.3;
        let detector = ObjectDetector {
            params,
            frontal: svm.clone(),
            side: svm,
            options,
            calibration: None,
        };
        let mut old = serde_json::to_value(&detector).unwrap();
        old.as_object_mut().unwrap().remove("calibration");
        let loaded: ObjectDetector = serde_json::from_value(old).unwrap();
        assert_eq!(loaded, detector);
        assert!((loaded.probability(0.3) - 0.5).abs() < 1e-12);

        let view = r#"{"positives": 1, "negatives": 2, "hard_negatives": 0, "c": 0.1,
                       "train_accuracy": 1.0, "cv_accuracy": null}"#;
        let old_summary = format!(
            r#"{{"object_id": 1, "version": 1, "window": [32, 80],
                 "views": {{"frontal": {view}, "side": {view}}},
                 "trained_at": "2026-01-01T00:00:00Z"}}"#
        );
        let summary: DetectorSummary = serde_json::from_str(&old_summary).unwrap();
        assert!(summary.held_out.is_none());
    }
}
