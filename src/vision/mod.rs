//! Dense HOG, linear SVM detectors and the depth-based region of search.

pub mod depth;
