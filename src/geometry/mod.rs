//! Camera model, world/camera transforms, the floor plane and the regions of search.

pub mod rect;

pub use rect::PixelRect;
