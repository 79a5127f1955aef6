//! The vision layer's error: what is wrong with an image, a parameter set or a training set.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum VisionError {
    #[error("image buffer holds {actual} bytes but {width}x{height}x{channels} needs {expected}")]
    BufferSize {
        width: usize,
        height: usize,
        channels: usize,
        expected: usize,
        actual: usize,
    },
    #[error("images must have 1 (gray) or 3 (RGB) channels, not {0}")]
    Channels(usize),
    #[error("invalid HOG parameters: {0}")]
    HogParams(String),
    #[error("window stride must be positive, got {0}x{1}")]
    WindowStride(usize, usize),
    #[error("detector has {actual} weights but the HOG layout has {expected} features")]
    DetectorLength { expected: usize, actual: usize },
    #[error("invalid detection options: {0}")]
    DetectOptions(String),
    #[error("invalid training set: {0}")]
    TrainingSet(String),
    #[error("invalid training options: {0}")]
    TrainOptions(String),
    #[error("cannot read image {path}: {source}")]
    ImageRead {
        path: String,
        #[source]
        source: image::ImageError,
    },
}
