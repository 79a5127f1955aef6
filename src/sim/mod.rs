//! sim

pub mod raycast;
pub mod scene;
pub mod texture;
