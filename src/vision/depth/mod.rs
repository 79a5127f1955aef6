//! Depth segmentation and the object's 3-D position (see docs/ARCHITECTURE.md, Vision).
//!
//! RoS2 ([`DepthSegmenter::ros2`]): inside the region of search that the RFID fix projects into
//! the image (RoS1), pixels on the floor are removed, the rest is opened, split into connected
//! components at depth jumps, fragments of one object (split by unmeasured black parts) are
//! merged when they stand in the RFID delta-square, and the groups of the object's size give a
//! padded box for the detector. Position ([`DepthSegmenter::object_position`]): the object's
//! floor position from the depth inside a detected window.
//!
//! [`DepthSegmenter`] owns its scratch buffers and per-camera lookup table, so one instance per
//! worker allocates only while its buffers grow.

mod components;
mod morphology;
mod params;
mod position;
mod segment;
#[cfg(test)]
mod test_scene;
mod union_find;

pub use params::{DepthParams, ObjectSize};
pub use position::{AxisDepth, DepthFix};
pub use segment::Ros2;

use crate::geometry::{Camera, UnprojectionTable};
use components::ComponentStats;

/// Depth segmentation with reusable buffers; see the module docs.
#[derive(Debug, Clone, Default)]
pub struct DepthSegmenter {
    pub params: DepthParams,
    table: Option<UnprojectionTable>,
    /// Per region pixel: depth in metres of a foreground pixel, 0 elsewhere.
    z: Vec<f32>,
    /// Per region pixel: height above the floor.
    height: Vec<f32>,
    /// Per region pixel: the largest depth step to a neighbour of the same component.
    jump: Vec<f32>,
    mask: Vec<u8>,
    scratch: Vec<u8>,
    labels: Vec<u32>,
    parent: Vec<u32>,
    stats: Vec<ComponentStats>,
    samples: Vec<[f32; 4]>,
    /// Horizontal ranges of the samples inside a window's core.
    core_ranges: Vec<f32>,
}

impl DepthSegmenter {
    pub fn new(params: DepthParams) -> Self {
        Self {
            params,
            ..Self::default()
        }
    }

    /// The per-pixel unprojection for `camera`, rebuilt only when the camera changes.
    fn table(&mut self, camera: &Camera) -> &UnprojectionTable {
        let stale = !self
            .table
            .as_ref()
            .is_some_and(|t| t.matches(&camera.intrinsics, camera.width, camera.height));
        if stale {
            self.table = Some(UnprojectionTable::new(
                &camera.intrinsics,
                camera.width,
                camera.height,
            ));
        }
        self.table.as_ref().expect("table was just built")
    }
}
