//! The pure-Rust computer-vision core (see docs/ARCHITECTURE.md, Vision): dense HOG that
//! reproduces OpenCV's, linear SVM detectors scanned over an image pyramid, the depth-based
//! region of search and the image codec for uploaded frames.
//!
//! Hot loops are written once as portable code generic over an instruction set (`cpu`), with
//! AVX2+FMA kernels in each module's `x86_64` submodule; those take an `Avx2Fma` token that only
//! run-time feature detection creates, so the features they need are proved by their types.

#![deny(clippy::undocumented_unsafe_blocks)]

pub mod codec;
mod cpu;
pub mod depth;
pub mod detect;
pub mod error;
pub mod foot;
pub mod grouping;
pub mod hog;
pub mod image;
pub mod object_detector;
pub mod pyramid;
pub mod recipe;
pub mod svm;
pub mod training;

pub use detect::{
    DetectOptions, DetectScratch, LevelRegion, PyramidMode, detect_multiscale,
    detect_multiscale_where, detect_single_scale,
};
pub use error::VisionError;
pub use foot::foot_row;
pub use grouping::{Detection, Grouping};
pub use hog::{BlockGrid, HogDescriptors, HogParams, HogScratch};
pub use image::{ImageBuf, ImageRef, LoadedImage};
pub use object_detector::{ObjectDetector, default_detect_options};
pub use svm::{LinearSvm, SampleSet, TrainOptions, TrainedModel};
pub use training::{DetectorTrainOptions, TrainedDetector, train_detector};
