//! Teaching from live frames: when a frame's search region around a confident RFID fix is worth
//! proposing as the object's positive sample (and as which view), and when a whole frame is a
//! negative because the object's tag is heard out of the camera's view.

use serde::{Deserialize, Serialize};

use super::pipeline::{RfidPrior, SearchRegion};
use super::tracker::{TrackerParams, confidence};
use crate::geometry::{Camera, FloorSquare, PixelRect};

/// An RFID fix teaches only when the object is more likely than not within a metre of it
/// (the answers' `confidence`): a claimed error of about 1.3 m or less, recently heard.
pub const MIN_RFID_CONFIDENCE: f64 = 0.5;
/// A box whose width-to-height ratio is below this share of the detector window's is taken
/// for the narrow side view; the frontal window is sized for the object's face.
pub const SIDE_ASPECT_SHARE: f64 = 0.6;
/// Proposed crops smaller than this a side show too little of the object to learn from.
pub const MIN_PROPOSAL_SIDE_PX: i32 = 8;

/// Which of the detector's two views a proposed crop looks like.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProposedView {
    Frontal,
    Side,
}

impl ProposedView {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Frontal => "frontal",
            Self::Side => "side",
        }
    }
}

/// A crop of the frame proposed as the object's positive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Proposal {
    pub rect: PixelRect,
    pub view: ProposedView,
}

/// Whether an RFID fix claiming `error_m`, heard `age_ms` before the frame, is sure enough of
/// where the object is to teach from.
pub fn rfid_confident(error_m: f64, age_ms: i64) -> bool {
    confidence(error_m, age_ms, 1.0, &TrackerParams::default()) >= MIN_RFID_CONFIDENCE
}

/// The view a box of this size suggests: side when it is markedly narrower than the detector
/// window `(width, height)`, frontal otherwise and when no detector (so no window) is known.
pub fn suggested_view(rect: PixelRect, window: Option<(usize, usize)>) -> ProposedView {
    let Some((w, h)) = window.filter(|&(w, h)| w > 0 && h > 0) else {
        return ProposedView::Frontal;
    };
    let window_aspect = w as f64 / h as f64;
    let aspect = f64::from(rect.w) / f64::from(rect.h.max(1));
    if aspect < SIDE_ASPECT_SHARE * window_aspect {
        ProposedView::Side
    } else {
        ProposedView::Frontal
    }
}

/// The crop to propose from a region searched around a confident RFID fix: the tight box of
/// RoS2's depth pixels when RoS2 holds exactly one group of the object's size, else none (two
/// groups could be the object and something else, and nobody could tell which).
pub fn proposal(
    region: &SearchRegion,
    window: Option<(usize, usize)>,
    image: (u32, u32),
) -> Option<Proposal> {
    let ros2 = region.ros2.filter(|r| r.groups == 1)?;
    let rect = ros2.tight.clip(image.0, image.1);
    if rect.w < MIN_PROPOSAL_SIDE_PX || rect.h < MIN_PROPOSAL_SIDE_PX {
        return None;
    }
    Some(Proposal {
        rect,
        view: suggested_view(rect, window),
    })
}

/// Whether the object, located by `prior`, is surely out of the camera's view: no part of its
/// volume (`height_m` tall) over the fix's whole error region (grown by the site's `delta_m`)
/// projects into the image. Such a frame shows everything but the object.
pub fn out_of_view(camera: &Camera, prior: &RfidPrior, delta_m: f64, height_m: f64) -> bool {
    let square = FloorSquare::new(prior.x, prior.y, prior.gate_m(delta_m));
    camera
        .ros1_volume(&square, height_m.max(0.0))
        .clip(camera.width, camera.height)
        .is_empty()
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point3, Vector3};

    use super::*;
    use crate::geometry::Pose;
    use crate::vision::depth::Ros2;

    /// The simulator's Kinect: 1.5 m up behind the site's short edge, looking down the site.
    fn camera() -> Camera {
        let pose = Pose::looking_at(
            Point3::new(-0.6, 1.2, 1.5),
            Point3::new(2.4, 1.2, 0.0),
            Vector3::z(),
        )
        .unwrap();
        Camera::kinect_v1(pose)
    }

    fn region(groups: usize, tight: PixelRect) -> SearchRegion {
        SearchRegion {
            object_id: 1,
            ros1: PixelRect::new(0, 0, 640, 480),
            ros2: Some(Ros2 {
                rect: tight,
                tight,
                groups,
                pixels: 100,
            }),
        }
    }

    #[test]
    fn confidence_needs_a_small_recent_error() {
        assert!(rfid_confident(0.8, 0));
        assert!(rfid_confident(1.2, 1_000));
        assert!(!rfid_confident(1.5, 0));
        assert!(!rfid_confident(0.8, 3_600_000), "an hour-old fix is stale");
    }

    #[test]
    fn narrow_boxes_are_side_views_and_no_window_means_frontal() {
        let window = Some((32, 80));
        assert_eq!(
            suggested_view(PixelRect::new(0, 0, 40, 100), window),
            ProposedView::Frontal
        );
        assert_eq!(
            suggested_view(PixelRect::new(0, 0, 12, 100), window),
            ProposedView::Side
        );
        assert_eq!(
            suggested_view(PixelRect::new(0, 0, 12, 100), None),
            ProposedView::Frontal
        );
    }

    #[test]
    fn only_one_group_is_proposed_and_only_inside_the_image() {
        let tight = PixelRect::new(600, 100, 60, 150);
        let proposed = proposal(&region(1, tight), Some((32, 80)), (640, 480)).unwrap();
        assert_eq!(proposed.rect, PixelRect::new(600, 100, 40, 150));
        assert_eq!(proposed.view, ProposedView::Frontal);
        assert_eq!(proposal(&region(2, tight), None, (640, 480)), None);
        let tiny = PixelRect::new(10, 10, 5, 40);
        assert_eq!(proposal(&region(1, tiny), None, (640, 480)), None);
        let no_depth = SearchRegion {
            ros2: None,
            ..region(1, tight)
        };
        assert_eq!(proposal(&no_depth, None, (640, 480)), None);
    }

    #[test]
    fn a_fix_behind_the_camera_is_out_of_view_and_one_in_front_is_not() {
        let camera = camera();
        let behind = RfidPrior::new(-2.5, 1.2, 0.5);
        assert!(out_of_view(&camera, &behind, 0.3, 1.0));
        let ahead = RfidPrior::new(2.4, 1.2, 0.5);
        assert!(!out_of_view(&camera, &ahead, 0.3, 1.0));
        // Just behind the camera, but its error region reaches into the view.
        let near = RfidPrior::new(-0.8, 1.2, 1.0);
        assert!(!out_of_view(&camera, &near, 0.3, 1.0));
    }
}
