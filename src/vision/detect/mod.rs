//! Sliding-window detection over an image region: OpenCV's `detect` (one scale) and
//! `detectMultiScale` (pyramid, then grouping), for several detectors over one feature pyramid.
//!
//! Per pyramid level, one gradient/histogram pass ([`block_grid`](super::hog::block_grid))
//! serves every detector. A window's score is a sum over its block rows of one contiguous dot
//! product each: the weights are re-laid out once per call so that the window's blocks of one
//! grid row line up with them. The AVX2 kernel instead scores each block once against every
//! (window block, detector) it can be in, and sums a window's partial scores.
//!
//! `score` scores every window of a level (its AVX2 kernel is in `x86_64`), `scan` slides the
//! windows over one scale or the pyramid, and `mining` collects hard negatives for training.

mod mining;
mod scan;
mod score;
#[cfg(target_arch = "x86_64")]
mod x86_64;

pub use mining::hard_negatives;
pub use scan::{LevelRegion, detect_multiscale, detect_multiscale_where, detect_single_scale};

use serde::{Deserialize, Serialize};

use super::error::VisionError;
use super::grouping::Grouping;
use super::hog::{BlockGrid, HogParams, HogScratch};
use super::image::{ImageBuf, ImageRef};
use super::pyramid::{self, FastScratch, ResizeScratch};
use super::svm::LinearSvm;
use crate::geometry::PixelRect;
use score::PackedDetectors;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DetectOptions {
    /// A window is a hit when its score (w.x + bias) is at least this (OpenCV's hitThreshold).
    pub hit_threshold: f32,
    /// Window step in pixels at each level (OpenCV's winStride).
    pub win_stride: (usize, usize),
    /// Ratio between consecutive pyramid levels (OpenCV's `scale`, 1.05).
    pub scale_step: f64,
    /// At most this many levels (OpenCV's `nlevels`, 64).
    pub max_levels: usize,
    pub grouping: Grouping,
    /// How the levels' features are computed (absent in detectors stored before it existed).
    #[serde(default)]
    pub pyramid: PyramidMode,
}

/// How a pyramid's levels get their block grids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PyramidMode {
    /// Every level resized and computed exactly, as OpenCV does (bit for bit).
    #[default]
    Exact,
    /// One exact grid per octave, the levels between resampled from it with a power law
    /// (Dollár et al. 2014, see `pyramid::fast`): several times faster, close but not equal.
    Fast,
}

impl PyramidMode {
    pub fn as_str(self) -> &'static str {
        match self {
            PyramidMode::Exact => "exact",
            PyramidMode::Fast => "fast",
        }
    }
}

impl std::str::FromStr for PyramidMode {
    type Err = VisionError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "exact" => Ok(PyramidMode::Exact),
            "fast" => Ok(PyramidMode::Fast),
            _ => Err(VisionError::DetectOptions(format!(
                "pyramid must be exact or fast, not {s:?}"
            ))),
        }
    }
}

impl Default for DetectOptions {
    /// `detectMultiScale(img, 0, (8, 8), (0, 0), 1.05, 2)`.
    fn default() -> Self {
        Self {
            hit_threshold: 0.0,
            win_stride: (8, 8),
            scale_step: pyramid::OPENCV_SCALE_STEP,
            max_levels: pyramid::OPENCV_MAX_LEVELS,
            grouping: Grouping::OPENCV_DEFAULT,
            pyramid: PyramidMode::Exact,
        }
    }
}

impl DetectOptions {
    fn validate(&self, params: &HogParams) -> Result<(), VisionError> {
        params.validate()?;
        let (sx, sy) = self.win_stride;
        if sx == 0 || sy == 0 {
            return Err(VisionError::WindowStride(sx, sy));
        }
        if !self.hit_threshold.is_finite() && self.hit_threshold != f32::NEG_INFINITY {
            return Err(VisionError::DetectOptions(
                "hit_threshold must be a number".into(),
            ));
        }
        if !(self.scale_step.is_finite() && self.scale_step > 0.0) || self.max_levels == 0 {
            return Err(VisionError::DetectOptions(format!(
                "scale_step {} and max_levels {} must be positive",
                self.scale_step, self.max_levels
            )));
        }
        Ok(())
    }
}

/// Buffers for one worker: after the first frame of a given size, detection allocates nothing
/// but its results.
#[derive(Debug, Default)]
pub struct DetectScratch {
    hog: HogScratch,
    grid: BlockGrid,
    region: ImageBuf,
    /// A level's own part of the region, when the caller narrows levels.
    band: ImageBuf,
    level: ImageBuf,
    resize: ResizeScratch,
    /// The fast pyramid's octave: its image (two buffers for the halving chain) and grid.
    anchor_images: [ImageBuf; 2],
    anchor: BlockGrid,
    fast: FastScratch,
    packed: PackedDetectors,
    descriptor: Vec<f32>,
}

/// Checks inputs and returns the region clipped to the image (None if no window fits).
fn prepare(
    image: ImageRef<'_>,
    region: PixelRect,
    detectors: &[&LinearSvm],
    params: &HogParams,
    options: &DetectOptions,
    scratch: &mut DetectScratch,
) -> Result<Option<PixelRect>, VisionError> {
    options.validate(params)?;
    let expected = params.descriptor_len();
    for svm in detectors {
        if svm.weights.len() != expected {
            return Err(VisionError::DetectorLength {
                expected,
                actual: svm.weights.len(),
            });
        }
    }
    scratch.packed.pack(detectors, params);
    let region = region.clip(image.width() as u32, image.height() as u32);
    if region.w < params.window.0 as i32 || region.h < params.window.1 as i32 {
        return Ok(None);
    }
    if region != image.bounds() {
        scratch.region.copy_from(image, region);
    }
    Ok(Some(region))
}

/// A 96x160 gray image with a bright 32x80 bar whose edges give strong vertical gradients.
#[cfg(test)]
fn bar_image() -> Vec<u8> {
    (0..160)
        .flat_map(|y| {
            (0..96).map(move |x| {
                if (40..56).contains(&x) && (40..120).contains(&y) {
                    220
                } else {
                    30
                }
            })
        })
        .collect()
}
