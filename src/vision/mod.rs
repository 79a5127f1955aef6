//! Dense HOG, linear SVM detectors and the depth-based region of search.

mod cpu;
pub mod depth;
pub mod error;
pub mod hog;
pub mod image;

pub use error::VisionError;
pub use hog::{BlockGrid, HogDescriptors, HogParams, HogScratch};
pub use image::{ImageBuf, ImageRef, LoadedImage};
