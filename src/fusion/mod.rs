//! Fusing RFID and vision: which fix an object's location is, and the per-frame pipeline.

pub mod ground;
pub mod guidance;
pub mod location_state;
pub mod pipeline;
pub mod teaching;
pub mod tracker;

pub use location_state::{FixSource, LocationFix};
