//! Depth segmentation on simulated Kinect frames: RoS2 around the true position finds the
//! guitar that the renderer's ground truth outlines.

use tagsight::geometry::{DepthView, FloorSquare};
use tagsight::sim::scene::{GuitarPlacement, Scene, SceneConfig};
use tagsight::vision::depth::{DepthParams, DepthSegmenter, ObjectSize};

#[test]
fn ros2_outlines_the_simulated_guitar() {
    let config = SceneConfig::default();
    let guitar = ObjectSize {
        width_m: 0.4,
        height_m: 1.0,
    };
    let mut segmenter = DepthSegmenter::new(DepthParams::default());
    // Front, side and three-quarter views within depth range (Z < 4 m), with distractors.
    let placements = [
        (1.2, 0.9, std::f64::consts::PI),
        (2.0, 1.6, std::f64::consts::FRAC_PI_2),
        (2.6, 1.0, 2.4),
        (1.6, 1.4, -2.8),
    ];
    let mut checked = 0;
    for (k, &(x, y, yaw_rad)) in placements.iter().enumerate() {
        let scene = Scene::with_guitar(&config, GuitarPlacement { x, y, yaw_rad }, 100 + k as u64);
        let frame = scene.render();
        let truth = frame.truth;
        let bbox = truth.bbox.expect("in view");
        if truth.visible_fraction < 0.9 {
            continue; // occluded by a distractor: not this test's concern
        }
        let depth = DepthView::new(640, 480, frame.depth.as_raw(), frame.depth_scale_m).unwrap();
        // An RFID estimate 0.3 m off, delta 0.6 m.
        let square = FloorSquare::new(x + 0.3, y - 0.2, 0.6);
        let camera = frame.camera;
        let ros1 = camera.ros1_volume(&square, guitar.height_m);
        let ros2 = segmenter
            .ros2(
                &depth,
                &camera,
                &camera.floor_in_camera(),
                ros1,
                &square,
                &guitar,
            )
            .unwrap_or_else(|| panic!("placement {k}: no RoS2"));
        let iou = ros2.tight.iou(&bbox);
        assert!(
            iou > 0.7,
            "placement {k}: {:?} vs truth {bbox:?} (IoU {iou})",
            ros2.tight
        );
        assert_eq!(
            ros2.rect.intersect(&bbox),
            bbox,
            "placement {k}: RoS2 holds the guitar"
        );
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} unoccluded placements");
}
