//! The one recipe that turns an object's samples (frontal and side positives, negatives) into
//! its [`ObjectDetector`]. The API's training endpoint, the demo (through the API) and the eval
//! all call [`train_object_detector`], so the people who use tagsight get the detector the eval
//! measures.
//!
//! 1. Every positive also trains mirrored left to right (Dalal and Triggs): a guitar's mirror
//!    image is a guitar, and a side view's is the other side's.
//! 2. Window-shaped crops of each positive's upper and lower half train as negatives: a window
//!    on part of the object fails IoU 0.5, and without them the detector fires on the body alone.
//! 3. Hard negatives are mined over the negative scenes (whole frames and larger crops) for
//!    several rounds.
//! 4. The final training sets are cross-validated with folds grouped by source image (a positive
//!    and its mirror, a scene and the windows mined from it stay together). Each view's held-out
//!    scores fit its own Platt calibration, and the side SVM is mapped onto the frontal one's
//!    scale; the pooled scores then choose the hit threshold (the lowest with the best F1), fit
//!    the one calibration both views share, and give the precision and recall reported.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::error::VisionError;
use super::hog::HogParams;
use super::image::{ImageBuf, ImageRef};
use super::object_detector::{ObjectDetector, PlattScaling, default_detect_options};
use super::pyramid::{ResizeScratch, resize_linear_exact};
use super::svm::{self, LinearSvm, TrainOptions};
use super::training::{DetectorTrainOptions, GroupedSet, TrainedDetector, train_detector_grouped};
use crate::geometry::PixelRect;

/// Context above the object in a positive crop, as a fraction of the object's height: Dalal
/// and Triggs keep a margin around the person in the window.
pub const POSITIVE_MARGIN_ABOVE: f64 = 0.12;
/// None below: without depth the pipeline takes a window's bottom edge as the object's foot.
pub const POSITIVE_MARGIN_BELOW: f64 = 0.0;
/// Hard-negative mining rounds: each round's detector finds the windows the last one missed.
pub const MINING_ROUNDS: usize = 3;
/// Folds of the grouped cross-validation that chooses the threshold and the calibration.
pub const HELD_OUT_FOLDS: usize = 3;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecipeOptions {
    pub training: DetectorTrainOptions,
    /// How positives are cropped: context above and below the object, fractions of its height.
    pub margin_above: f64,
    pub margin_below: f64,
    /// Whether the halves of every positive train as negatives.
    pub part_negatives: bool,
    pub folds: usize,
}

impl Default for RecipeOptions {
    /// C chosen by 3-fold cross-validation over three decades (with hundreds of positives the
    /// choice is stable, at a third of the cost of the SVM's default 5 x 5 grid).
    fn default() -> Self {
        Self {
            training: DetectorTrainOptions {
                svm: TrainOptions {
                    c_grid: vec![0.01, 0.1, 1.0],
                    folds: 3,
                    ..TrainOptions::default()
                },
                mining_rounds: MINING_ROUNDS,
                ..DetectorTrainOptions::default()
            },
            margin_above: POSITIVE_MARGIN_ABOVE,
            margin_below: POSITIVE_MARGIN_BELOW,
            part_negatives: true,
            folds: HELD_OUT_FOLDS,
        }
    }
}

impl RecipeOptions {
    fn validate(&self) -> Result<(), VisionError> {
        let margin_ok = |m: f64| m.is_finite() && (0.0..0.5).contains(&m);
        if !margin_ok(self.margin_above) || !margin_ok(self.margin_below) {
            return Err(VisionError::TrainOptions(format!(
                "margins {} above and {} below must lie in [0, 0.5)",
                self.margin_above, self.margin_below
            )));
        }
        if self.folds < 2 {
            return Err(VisionError::TrainOptions(
                "held-out scores need at least 2 folds".into(),
            ));
        }
        Ok(())
    }
}

/// How the detector did on samples its SVMs were not trained on, at its hit threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeldOut {
    /// Held-out windows of each class (both views pooled, mirrors and hard negatives counted).
    pub positives: usize,
    pub negatives: usize,
    pub precision: f64,
    pub recall: f64,
}

/// The detector and how it was trained.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainedObjectDetector {
    pub detector: ObjectDetector,
    pub frontal: TrainedDetector,
    /// The side view as trained; `detector.side` is its SVM mapped onto the frontal scale.
    pub side: TrainedDetector,
    pub part_negatives: usize,
    pub held_out: HeldOut,
}

/// The box of `rect` grown by `above` and `below` times its height at its top and bottom, and
/// widened or narrowed about its centre to `aspect` (width over height): what a window-shaped
/// detector fires on. Rounded to whole pixels.
pub fn window_shaped(rect: &PixelRect, aspect: f64, above: f64, below: f64) -> PixelRect {
    let object_h = f64::from(rect.h);
    let top = f64::from(rect.y) - above * object_h;
    let height = object_h * (1.0 + above + below);
    let cx = f64::from(rect.x) + f64::from(rect.w) / 2.0;
    let (w, h) = ((height * aspect).round() as i32, height.round() as i32);
    PixelRect::new(
        (cx - f64::from(w) / 2.0).round() as i32,
        top.round() as i32,
        w,
        h,
    )
}

/// Window-shaped boxes around the upper and lower halves of the object in a positive crop of
/// `width x height` cut with the given margins; the ones that fit inside the crop.
pub fn part_rects(
    width: usize,
    height: usize,
    window: (usize, usize),
    above: f64,
    below: f64,
) -> Vec<PixelRect> {
    let object_h = height as f64 / (1.0 + above + below);
    let top = (above * object_h).round() as i32;
    let object_h = object_h.round() as i32;
    let upper = object_h / 2;
    let halves = [
        PixelRect::new(0, top, width as i32, upper),
        PixelRect::new(0, top + upper, width as i32, object_h - upper),
    ];
    let aspect = window.0 as f64 / window.1 as f64;
    let crop = PixelRect::new(0, 0, width as i32, height as i32);
    halves
        .iter()
        .map(|half| window_shaped(half, aspect, above, below))
        .filter(|part| !part.is_empty() && part.intersect(&crop) == *part)
        .collect()
}

/// Trains the object's frontal and side detectors on its samples (see the module doc).
pub fn train_object_detector(
    frontal: &[ImageRef<'_>],
    side: &[ImageRef<'_>],
    negatives: &[ImageRef<'_>],
    params: &HogParams,
    options: &RecipeOptions,
) -> Result<TrainedObjectDetector, VisionError> {
    options.validate()?;
    params.validate()?;
    let mut parts = Vec::new();
    if options.part_negatives {
        let mut scratch = ResizeScratch::default();
        for image in frontal.iter().chain(side) {
            for rect in part_rects(
                image.width(),
                image.height(),
                params.window,
                options.margin_above,
                options.margin_below,
            ) {
                let mut crop = ImageBuf::default();
                crop.copy_from(*image, rect);
                let mut part = ImageBuf::default();
                resize_linear_exact(
                    crop.view(),
                    params.window.0,
                    params.window.1,
                    &mut part,
                    &mut scratch,
                );
                parts.push(part);
            }
        }
    }
    let mut all_negatives: Vec<ImageRef<'_>> = negatives.to_vec();
    all_negatives.extend(parts.iter().map(ImageBuf::view));
    let negative_groups: Vec<usize> = (0..all_negatives.len()).collect();
    let view = |positives: &[ImageRef<'_>]| {
        let mirrors: Vec<ImageBuf> = positives.iter().map(|p| mirrored(*p)).collect();
        let mut images = Vec::with_capacity(2 * positives.len());
        let mut groups = Vec::with_capacity(2 * positives.len());
        for (group, (image, mirror)) in positives.iter().zip(&mirrors).enumerate() {
            images.extend([*image, mirror.view()]);
            groups.extend([group, group]);
        }
        let (trained, set) = train_detector_grouped(
            &images,
            &groups,
            &all_negatives,
            &negative_groups,
            params,
            &options.training,
        )?;
        let scores = held_out_scores(&set, trained.c, options.folds, &options.training.svm)?;
        Ok::<_, VisionError>((trained, scores))
    };
    let (frontal, side) = rayon::join(|| view(frontal), || view(side));
    let ((frontal, mut scores), (side, side_scores)) = (frontal?, side?);
    // The two SVMs' margins mean different things (a side view fills a tenth of its window, a
    // frontal one most of it), so each view is calibrated on its own held-out scores and the
    // side SVM is mapped onto the frontal one's scale: then one threshold and one calibration
    // serve both, and their windows compete on probability.
    let to_frontal_scale = match (PlattScaling::fit(&scores), PlattScaling::fit(&side_scores)) {
        (Some(frontal_fit), Some(side_fit)) => ScoreMap::between(side_fit, frontal_fit),
        _ => None,
    }
    .unwrap_or(ScoreMap::IDENTITY);
    scores.extend(
        side_scores
            .iter()
            .map(|&(score, is_object)| (to_frontal_scale.apply(score), is_object)),
    );
    let hit_threshold = best_f1_threshold(&scores);
    let calibration = PlattScaling::fit(&scores);
    let held_out = held_out_at(&scores, hit_threshold);
    let mut detect = default_detect_options();
    detect.hit_threshold = hit_threshold;
    Ok(TrainedObjectDetector {
        detector: ObjectDetector {
            params: *params,
            frontal: frontal.svm.clone(),
            side: to_frontal_scale.svm(&side.svm),
            options: detect,
            calibration,
        },
        frontal,
        side,
        part_negatives: parts.len(),
        held_out,
    })
}

/// An increasing affine map of SVM scores, `gain * score + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ScoreMap {
    gain: f64,
    offset: f64,
}

impl ScoreMap {
    const IDENTITY: Self = Self {
        gain: 1.0,
        offset: 0.0,
    };

    /// The map that gives a score calibrated by `from` the score with the same probability
    /// under `to`; `None` unless both calibrations increase with the score.
    fn between(from: PlattScaling, to: PlattScaling) -> Option<Self> {
        (from.a < 0.0 && to.a < 0.0).then(|| Self {
            gain: from.a / to.a,
            offset: (from.b - to.b) / to.a,
        })
    }

    fn apply(&self, score: f32) -> f32 {
        (self.gain * f64::from(score) + self.offset) as f32
    }

    /// The SVM whose scores are this map of `svm`'s.
    fn svm(&self, svm: &LinearSvm) -> LinearSvm {
        LinearSvm {
            weights: svm
                .weights
                .iter()
                .map(|&w| (self.gain * f64::from(w)) as f32)
                .collect(),
            bias: self.apply(svm.bias),
        }
    }
}

/// Borrowed views of decoded RGB images, as the recipe takes them.
pub fn image_refs(images: &[image::RgbImage]) -> Vec<ImageRef<'_>> {
    images.iter().map(ImageRef::from).collect()
}

/// The image flipped left to right.
fn mirrored(image: ImageRef<'_>) -> ImageBuf {
    let (w, cn) = (image.width(), image.channels());
    let mut out = ImageBuf::default();
    out.reshape(w, image.height(), cn);
    let data = out.data_mut();
    for y in 0..image.height() {
        let src = image.row(y);
        let dst = &mut data[y * w * cn..(y + 1) * w * cn];
        for x in 0..w {
            dst[x * cn..(x + 1) * cn].copy_from_slice(&src[(w - 1 - x) * cn..(w - x) * cn]);
        }
    }
    out
}

/// `(score, is_object)` of every sample of `set`, scored by an SVM (at the chosen `c`) trained
/// on the other folds; a group's samples share a fold, dealt round-robin per class.
fn held_out_scores(
    set: &GroupedSet,
    c: f64,
    folds: usize,
    options: &TrainOptions,
) -> Result<Vec<(f32, bool)>, VisionError> {
    let fold_of: Vec<usize> = set.groups.iter().map(|&(_, group)| group % folds).collect();
    let per_fold: Vec<Vec<(usize, f32)>> = (0..folds)
        .into_par_iter()
        .map(|k| -> Result<Vec<(usize, f32)>, VisionError> {
            let train: Vec<usize> = (0..set.set.len()).filter(|&i| fold_of[i] != k).collect();
            let svm = svm::fit(&set.set.subset(&train), c, options)?;
            Ok((0..set.set.len())
                .filter(|&i| fold_of[i] == k)
                .map(|i| (i, svm.score(set.set.features(i))))
                .collect())
        })
        .collect::<Result<_, VisionError>>()?;
    let mut scores = vec![(0.0, false); set.set.len()];
    for (i, score) in per_fold.into_iter().flatten() {
        scores[i] = (score, set.set.label(i));
    }
    Ok(scores)
}

/// The lowest threshold with the best F1 over `scores` (recall first: in the fused pipeline the
/// region of search keeps most false positives out). Candidates are the objects' scores.
fn best_f1_threshold(scores: &[(f32, bool)]) -> f32 {
    let mut sorted: Vec<(f32, bool)> = scores.to_vec();
    sorted.sort_by(|a, b| b.0.total_cmp(&a.0));
    let objects = sorted.iter().filter(|(_, y)| *y).count();
    let (mut true_pos, mut false_pos) = (0usize, 0usize);
    let mut best = (f64::NEG_INFINITY, default_detect_options().hit_threshold);
    let mut i = 0;
    while i < sorted.len() {
        // Every sample tied at this score is a hit at this threshold.
        let score = sorted[i].0;
        let mut has_object = false;
        while i < sorted.len() && sorted[i].0 == score {
            if sorted[i].1 {
                true_pos += 1;
                has_object = true;
            } else {
                false_pos += 1;
            }
            i += 1;
        }
        if !has_object {
            continue;
        }
        let f1 = 2.0 * true_pos as f64 / (true_pos + false_pos + objects) as f64;
        if f1 >= best.0 {
            best = (f1, score);
        }
    }
    best.1
}

/// Precision and recall of `scores` at `threshold` (a hit scores at least it).
fn held_out_at(scores: &[(f32, bool)], threshold: f32) -> HeldOut {
    let positives = scores.iter().filter(|(_, y)| *y).count();
    let hits: Vec<bool> = scores
        .iter()
        .filter(|(s, _)| *s >= threshold)
        .map(|&(_, y)| y)
        .collect();
    let true_pos = hits.iter().filter(|&&y| y).count();
    let ratio = |n: usize, d: usize| if d == 0 { 0.0 } else { n as f64 / d as f64 };
    HeldOut {
        positives,
        negatives: scores.len() - positives,
        precision: ratio(true_pos, hits.len()),
        recall: ratio(true_pos, positives),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_score_map_carries_one_calibration_onto_another() {
        let side = PlattScaling { a: -6.0, b: 2.5 };
        let frontal = PlattScaling { a: -2.0, b: -0.5 };
        let map = ScoreMap::between(side, frontal).unwrap();
        for score in [-2.0f32, -0.3, 0.0, 0.4, 1.5] {
            let mapped = map.apply(score);
            assert!((frontal.probability(mapped) - side.probability(score)).abs() < 1e-6);
        }
        let svm = LinearSvm {
            weights: vec![0.5, -1.25, 2.0],
            bias: -0.75,
        };
        let features = [0.2f32, 0.4, 0.1];
        let rescaled = map.svm(&svm);
        assert!((rescaled.score(&features) - map.apply(svm.score(&features))).abs() < 1e-6);
        // A calibration that does not rise with the score is not mapped onto.
        assert_eq!(
            ScoreMap::between(side, PlattScaling { a: 0.0, b: 0.0 }),
            None
        );
    }

    #[test]
    fn the_threshold_is_the_lowest_with_the_best_f1() {
        // Objects at 2, 1, 0.5; other windows at 1.5 and -1. At 2: F1 2/(1+0+3) = 0.5; at 1:
        // 4/(2+1+3) = 0.67; at 0.5: 6/(3+1+3) = 0.857; nothing better lower down.
        let scores = [
            (2.0, true),
            (1.5, false),
            (1.0, true),
            (0.5, true),
            (-1.0, false),
        ];
        assert_eq!(best_f1_threshold(&scores), 0.5);
        let held = held_out_at(&scores, 0.5);
        assert_eq!((held.positives, held.negatives), (3, 2));
        assert!((held.precision - 0.75).abs() < 1e-12 && held.recall == 1.0);
        // A tie between an object and another window counts both as hits.
        assert_eq!(best_f1_threshold(&[(1.0, true), (1.0, false)]), 1.0);
    }

    #[test]
    fn parts_are_window_shaped_halves_inside_the_crop() {
        // A 40 x 100 crop with 12% above: the object is 100 / 1.12 = 89.3 -> 89 px tall from
        // y = 10.7 -> 11; halves of 44 and 45 px, windows 49.3 and 50.4 px tall, 0.4 as wide.
        let parts = part_rects(40, 100, (32, 80), 0.12, 0.0);
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0], PixelRect::new(10, 6, 20, 49));
        assert_eq!(parts[1], PixelRect::new(10, 50, 20, 50));
    }

    #[test]
    fn mirror_flips_columns() {
        let data = [1u8, 2, 3, 4, 5, 6];
        let image = ImageRef::new(3, 2, 1, &data).unwrap();
        assert_eq!(mirrored(image).view().data(), &[3, 2, 1, 6, 5, 4]);
    }
}
