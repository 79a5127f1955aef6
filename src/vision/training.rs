//! Training a view detector (frontal or side) from example images: positives are crops of the
//! object, negatives are scenes without it. Hard-negative mining (Dalal and Triggs) runs the
//! first detector over the negative scenes, adds the windows it wrongly fires on, and retrains.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::detect::{self, DetectOptions, DetectScratch};
use super::error::VisionError;
use super::grouping::Grouping;
use super::hog::{self, BlockGrid, HogParams, HogScratch};
use super::image::{ImageBuf, ImageRef};
use super::pyramid::{self, ResizeScratch};
use super::svm::{self, LinearSvm, SampleSet, TrainOptions};
use crate::geometry::PixelRect;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectorTrainOptions {
    pub svm: TrainOptions,
    /// Random windows taken from each negative scene larger than the window.
    pub windows_per_negative_scene: usize,
    /// Rounds of hard-negative mining after the first training (0 = none).
    pub mining_rounds: usize,
    /// At most this many false positives taken from one scene per round, strongest first.
    pub hard_negatives_per_scene: usize,
    /// Pyramid and threshold used while mining (grouping is ignored: every window counts).
    pub mining: DetectOptions,
    /// Seeds the negative windows; same images, same detector.
    pub seed: u64,
}

impl Default for DetectorTrainOptions {
    fn default() -> Self {
        Self {
            svm: TrainOptions::default(),
            windows_per_negative_scene: 10,
            mining_rounds: 1,
            hard_negatives_per_scene: 20,
            mining: DetectOptions {
                grouping: Grouping::None,
                ..DetectOptions::default()
            },
            seed: 0x7a95,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainedDetector {
    pub svm: LinearSvm,
    pub params: HogParams,
    pub positives: usize,
    /// All negatives in the final training set, hard ones included.
    pub negatives: usize,
    pub hard_negatives: usize,
    pub c: f64,
    pub train_accuracy: f64,
    pub cv_accuracy: Option<f64>,
}

/// Feature extraction with reused buffers.
#[derive(Default)]
struct Featurizer {
    hog: HogScratch,
    grid: BlockGrid,
    crop: ImageBuf,
    resized: ImageBuf,
    resize: ResizeScratch,
    out: Vec<f32>,
}

impl Featurizer {
    /// Descriptor of `rect` of `image` resized (bilinear) to the window.
    fn window(
        &mut self,
        image: ImageRef<'_>,
        rect: PixelRect,
        params: &HogParams,
    ) -> Result<&[f32], VisionError> {
        let (ww, wh) = params.window;
        let crop = if rect == image.bounds() {
            image
        } else {
            self.crop.copy_from(image, rect);
            self.crop.view()
        };
        let sample = if (crop.width(), crop.height()) == (ww, wh) {
            crop
        } else {
            pyramid::resize_linear_exact(crop, ww, wh, &mut self.resized, &mut self.resize);
            self.resized.view()
        };
        hog::window_descriptor(sample, params, &mut self.hog, &mut self.grid, &mut self.out)?;
        Ok(&self.out)
    }
}

/// Random window-shaped rectangles inside a scene, at random scales between 1 and the largest
/// that fits.
fn random_windows(
    width: usize,
    height: usize,
    window: (usize, usize),
    count: usize,
    rng: &mut Pcg64,
) -> Vec<PixelRect> {
    let max_scale = (width as f64 / window.0 as f64).min(height as f64 / window.1 as f64);
    (0..count)
        .map(|_| {
            let scale = if max_scale > 1.0 {
                rng.gen_range(1.0..max_scale)
            } else {
                1.0
            };
            let w = ((window.0 as f64 * scale) as usize).clamp(1, width);
            let h = ((window.1 as f64 * scale) as usize).clamp(1, height);
            let x = rng.gen_range(0..=width - w);
            let y = rng.gen_range(0..=height - h);
            PixelRect::new(x as i32, y as i32, w as i32, h as i32)
        })
        .collect()
}

/// Trains one view's detector. Positives may be any size (resized to the window); a negative
/// no larger than the window is used whole, a larger one is a scene: random windows are taken
/// from it, and it is searched for false positives when mining.
pub fn train_detector(
    positives: &[ImageRef<'_>],
    negatives: &[ImageRef<'_>],
    params: &HogParams,
    options: &DetectorTrainOptions,
) -> Result<TrainedDetector, VisionError> {
    let positive_groups: Vec<usize> = (0..positives.len()).collect();
    let negative_groups: Vec<usize> = (0..negatives.len()).collect();
    train_detector_grouped(
        positives,
        &positive_groups,
        negatives,
        &negative_groups,
        params,
        options,
    )
    .map(|(trained, _)| trained)
}

/// The final training set of a detector (hard negatives included) and the group of every
/// sample: samples of one group come from one source image (a positive and its mirror image, a
/// scene's random and hard windows), so held-out folds keep a group together.
#[derive(Debug, Clone)]
pub struct GroupedSet {
    pub set: SampleSet,
    /// Per sample: (is positive, group id within its class).
    pub groups: Vec<(bool, usize)>,
}

/// [`train_detector`], with a group per positive and per negative image, returning the final
/// training set with the groups of its samples (for cross-validation by source image).
pub fn train_detector_grouped(
    positives: &[ImageRef<'_>],
    positive_groups: &[usize],
    negatives: &[ImageRef<'_>],
    negative_groups: &[usize],
    params: &HogParams,
    options: &DetectorTrainOptions,
) -> Result<(TrainedDetector, GroupedSet), VisionError> {
    params.validate()?;
    if positive_groups.len() != positives.len() || negative_groups.len() != negatives.len() {
        return Err(VisionError::TrainingSet(
            "one group per positive and per negative image".into(),
        ));
    }
    let mut groups: Vec<(bool, usize)> = Vec::new();
    if positives.is_empty() || negatives.is_empty() {
        return Err(VisionError::TrainingSet(format!(
            "need positive and negative images, got {} and {}",
            positives.len(),
            negatives.len()
        )));
    }
    let mut featurizer = Featurizer::default();
    let mut set = SampleSet::new(params.descriptor_len());
    for (image, &group) in positives.iter().zip(positive_groups) {
        let features = featurizer.window(*image, image.bounds(), params)?;
        set.push(features, true)?;
        groups.push((true, group));
    }
    let mut rng = Pcg64::seed_from_u64(options.seed);
    let is_scene = |image: &ImageRef<'_>| {
        image.width() >= params.window.0
            && image.height() >= params.window.1
            && (image.width(), image.height()) != params.window
    };
    for (image, &group) in negatives.iter().zip(negative_groups) {
        let rects = if is_scene(image) {
            random_windows(
                image.width(),
                image.height(),
                params.window,
                options.windows_per_negative_scene,
                &mut rng,
            )
        } else {
            vec![image.bounds()]
        };
        for rect in rects {
            let features = featurizer.window(*image, rect, params)?;
            set.push(features, false)?;
            groups.push((false, group));
        }
    }

    let mut model = svm::train(&set, &options.svm)?;
    let mut hard = 0;
    let fixed_c = TrainOptions {
        c_grid: vec![model.c],
        ..options.svm.clone()
    };
    let mining = DetectOptions {
        grouping: Grouping::None,
        ..options.mining
    };
    let mut scratch = DetectScratch::default();
    for round in 0..options.mining_rounds {
        let mut added = 0;
        for (image, &group) in negatives
            .iter()
            .zip(negative_groups)
            .filter(|(i, _)| is_scene(i))
        {
            let found = detect::hard_negatives(
                *image,
                &model.svm,
                params,
                &mining,
                options.hard_negatives_per_scene,
                &mut scratch,
            )?;
            for (_, features) in &found {
                set.push(features, false)?;
                groups.push((false, group));
            }
            added += found.len();
        }
        hard += added;
        if added == 0 {
            break;
        }
        let last_round = round + 1 == options.mining_rounds;
        model = svm::train(&set, if last_round { &options.svm } else { &fixed_c })?;
    }
    let trained = TrainedDetector {
        svm: model.svm,
        params: *params,
        positives: set.positives(),
        negatives: set.negatives(),
        hard_negatives: hard,
        c: model.c,
        train_accuracy: model.train_accuracy,
        cv_accuracy: model.cv_accuracy,
    };
    Ok((trained, GroupedSet { set, groups }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gray image with a bright upright bar (the "object") of the given size at (x, y).
    fn scene(
        width: usize,
        height: usize,
        bar: Option<(usize, usize, usize, usize)>,
        seed: u64,
    ) -> Vec<u8> {
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut data: Vec<u8> = (0..width * height).map(|_| rng.gen_range(40..90)).collect();
        if let Some((x, y, w, h)) = bar {
            for yy in y..y + h {
                for xx in x..x + w {
                    data[yy * width + xx] = 230;
                }
            }
        }
        data
    }

    #[test]
    fn learns_a_bar_detector_and_mines_hard_negatives() {
        let params = HogParams::PAPER;
        // Positives: bars filling the middle of 32x80 crops, and a larger crop to be resized.
        let positives: Vec<(usize, usize, Vec<u8>)> = (0..12)
            .map(|k| {
                let (w, h) = if k % 3 == 0 { (48, 120) } else { (32, 80) };
                let bar = (w * 3 / 8, h / 8, w / 4, h * 3 / 4);
                (w, h, scene(w, h, Some(bar), k))
            })
            .collect();
        // Negative scenes: texture only.
        let negatives: Vec<Vec<u8>> = (0..6).map(|k| scene(160, 160, None, 100 + k)).collect();
        let pos: Vec<ImageRef<'_>> = positives
            .iter()
            .map(|(w, h, d)| ImageRef::new(*w, *h, 1, d).unwrap())
            .collect();
        let neg: Vec<ImageRef<'_>> = negatives
            .iter()
            .map(|d| ImageRef::new(160, 160, 1, d).unwrap())
            .collect();
        let options = DetectorTrainOptions {
            svm: TrainOptions {
                c_grid: vec![0.01, 0.1],
                folds: 3,
                ..TrainOptions::default()
            },
            ..DetectorTrainOptions::default()
        };
        let trained = train_detector(&pos, &neg, &params, &options).unwrap();
        assert_eq!(trained.positives, 12);
        assert_eq!(trained.negatives, 60 + trained.hard_negatives);
        assert!(trained.train_accuracy > 0.95, "{trained:?}");

        // The detector finds a bar in a new scene, near where it is.
        let data = scene(160, 160, Some((70, 40, 8, 60)), 999);
        let image = ImageRef::new(160, 160, 1, &data).unwrap();
        let found = detect::detect_multiscale(
            image,
            image.bounds(),
            &[&trained.svm],
            &params,
            &DetectOptions {
                grouping: Grouping::Nms { iou: 0.3 },
                ..DetectOptions::default()
            },
            &mut DetectScratch::default(),
        )
        .unwrap();
        let best = found[0].first().expect("the bar is found");
        let truth = PixelRect::new(70 - 12, 40 - 10, 32, 80);
        assert!(best.rect.iou(&truth) > 0.3, "{best:?}");

        // Deterministic: the same inputs give the same detector.
        let again = train_detector(&pos, &neg, &params, &options).unwrap();
        assert_eq!(trained, again);
    }

    #[test]
    fn refuses_empty_inputs() {
        let data = vec![0u8; 32 * 80];
        let one = [ImageRef::new(32, 80, 1, &data).unwrap()];
        let params = HogParams::PAPER;
        let options = DetectorTrainOptions::default();
        assert!(train_detector(&[], &one, &params, &options).is_err());
        assert!(train_detector(&one, &[], &params, &options).is_err());
    }
}
