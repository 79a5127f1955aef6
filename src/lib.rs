//! tagsight finds RFID-tagged objects indoors.
//!
//! RSSI fingerprints give a coarse floor position (weighted k-nearest neighbours); that position
//! bounds a region of an RGB-D frame where depth segmentation and a HOG-SVM detector find the
//! object, and depth back-projects the detection to world coordinates.
//!
//! The core (`rfid`, `geometry`, `vision`, `fusion`, `sim`) is synchronous Rust over plain data;
//! the shell adapts it to the outside: `api` (HTTP handlers) calls `service` (the use cases),
//! which works on `state` (store, tracker, workers), `store` (SQLite) and `tracking` (live
//! state); `mqtt` publishes locations to a broker; `cluster` shares sites between instances
//! through NATS JetStream; `app` wires them into a server.

pub mod api;
pub mod app;
pub mod auth;
pub mod cluster;
pub mod config;
pub mod demo;
pub mod eval;
pub mod events;
pub mod fusion;
pub mod geometry;
pub mod healthcheck;
pub mod ingest;
pub mod limits;
pub mod metrics;
pub mod mqtt;
pub mod rfid;
pub mod seed;
pub mod service;
pub mod sim;
pub mod state;
pub mod stats;
pub mod store;
pub mod tracking;
pub mod vision;
