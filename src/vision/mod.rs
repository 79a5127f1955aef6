//! Dense HOG, linear SVM detectors and the depth-based region of search.

mod cpu;
pub mod depth;
pub mod detect;
pub mod error;
pub mod grouping;
pub mod hog;
pub mod image;
pub mod object_detector;
pub mod pyramid;
pub mod svm;
pub mod training;

pub use detect::{
    DetectOptions, DetectScratch, LevelRegion, detect_multiscale, detect_multiscale_where,
    detect_single_scale,
};
pub use error::VisionError;
pub use grouping::{Detection, Grouping};
pub use hog::{BlockGrid, HogDescriptors, HogParams, HogScratch};
pub use image::{ImageBuf, ImageRef, LoadedImage};
pub use object_detector::{ObjectDetector, default_detect_options};
pub use svm::{LinearSvm, SampleSet, TrainOptions, TrainedModel};
pub use training::{DetectorTrainOptions, TrainedDetector, train_detector};
