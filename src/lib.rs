//! tagsight finds RFID-tagged objects indoors.
//!
//! RSSI fingerprints give a coarse floor position (weighted k-nearest neighbours); that position
//! bounds a region of an RGB-D frame where depth segmentation and a HOG-SVM detector find the
//! object, and depth back-projects the detection to world coordinates.
//!
//! The core (`rfid`, `geometry`, `vision`, `fusion`, `sim`) is synchronous Rust over plain data;
//! `api` and `store` adapt it to HTTP and SQLite.

pub mod api;
pub mod app;
pub mod config;
pub mod eval;
pub mod fusion;
pub mod geometry;
pub mod ingest;
pub mod rfid;
pub mod sim;
pub mod store;
pub mod vision;
