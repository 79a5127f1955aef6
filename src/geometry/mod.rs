//! Camera model, world/camera transforms, the floor plane and the regions of search.
//!
//! Conventions: world z up with the floor at z = 0; camera frame as OpenCV
//! (x right, y down, z forward); `X_cam = R X_world + t`; pixel centres at integers.

pub mod camera;
pub mod depth_view;
pub mod error;
pub mod floor_fit;
pub mod floorplan;
pub mod intrinsics;
pub mod plane;
pub mod pose;
pub mod position;
pub mod rect;
pub mod region_of_search;
#[cfg(test)]
mod test_cameras;
pub mod unprojection;

pub use camera::{Camera, NEAR_PLANE_M};
pub use depth_view::{DEFAULT_DEPTH_SCALE_M, DepthView};
pub use error::GeometryError;
pub use floor_fit::{FloorFit, FloorFitParams, fit_floor_plane, fit_plane_ransac};
pub use floorplan::FloorPlan;
pub use intrinsics::{Intrinsics, KINECT_V1_RGB, KINECT_V1_RGB_SIZE};
pub use plane::{Plane, Ray};
pub use pose::{Pose, ROTATION_TOLERANCE, validate_rotation};
pub use position::Position;
pub use rect::PixelRect;
pub use region_of_search::{FloorSquare, Ros1Rule};
pub use unprojection::UnprojectionTable;
