//! Depth segmentation on real data: the Middlebury 2014 "Motorcycle" scene (as shipped with
//! scikit-image), converted to a 16-bit depth map by tests/fixtures/depth/generate.py.

use serde::Deserialize;
use tagsight::geometry::{
    Camera, DepthView, FloorFitParams, FloorSquare, Intrinsics, PixelRect, Pose, UnprojectionTable,
    fit_floor_plane,
};
use tagsight::vision::depth::{DepthParams, DepthSegmenter, ObjectSize};

#[derive(Deserialize)]
struct CameraFixture {
    width: u32,
    height: u32,
    intrinsics: Intrinsics,
    depth_scale_m: f64,
}

fn load() -> (CameraFixture, Vec<u16>) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/depth");
    let json = std::fs::read_to_string(format!("{dir}/motorcycle_camera.json")).unwrap();
    let camera: CameraFixture = serde_json::from_str(&json).unwrap();
    let image = image::open(format!("{dir}/motorcycle_depth.png"))
        .unwrap()
        .into_luma16();
    assert_eq!(
        (image.width(), image.height()),
        (camera.width, camera.height)
    );
    (camera, image.into_raw())
}

/// The motorcycle's bounding box in the fixture's pixels, read off the image by hand (rear
/// light to front tyre, headlight bracket to tyres).
const MOTORCYCLE_BOX: PixelRect = PixelRect::new(47, 46, 299, 180);

#[test]
fn floor_plane_found_by_ransac() {
    let (fixture, data) = load();
    let depth =
        DepthView::new(fixture.width, fixture.height, &data, fixture.depth_scale_m).unwrap();
    let table = UnprojectionTable::new(&fixture.intrinsics, fixture.width, fixture.height);
    let fit = fit_floor_plane(&depth, &table, &FloorFitParams::default()).expect("a floor");
    let up = fit.plane.normal.into_inner();
    // The camera looks slightly down at a garage floor: up is mostly -y, tilted towards -z.
    assert!(up.y < -0.9 && up.z < 0.0, "{up}");
    // A tripod-height camera: between 0.5 m and 2 m above the floor.
    assert!(
        (0.5..2.0).contains(&fit.plane.offset),
        "{}",
        fit.plane.offset
    );
    // The floor covers the lower part of the frame: roughly a third of the valid pixels.
    assert!(
        (0.2..0.5).contains(&fit.inlier_ratio),
        "{}",
        fit.inlier_ratio
    );
    let again = fit_floor_plane(&depth, &table, &FloorFitParams::default()).unwrap();
    assert_eq!(fit, again, "same seed, same answer");
}

#[test]
fn motorcycle_isolated_as_one_component() {
    let (fixture, data) = load();
    let depth =
        DepthView::new(fixture.width, fixture.height, &data, fixture.depth_scale_m).unwrap();
    let table = UnprojectionTable::new(&fixture.intrinsics, fixture.width, fixture.height);
    let fit = fit_floor_plane(&depth, &table, &FloorFitParams::default()).unwrap();
    let pose = Pose::from_camera_floor(&fit.plane).unwrap();
    let camera = Camera::new(fixture.width, fixture.height, fixture.intrinsics, pose).unwrap();
    // The "RFID estimate": the floor point under the engine (pixel (200, 160)).
    let engine = camera.backproject(200.0, 160.0, depth.depth_m(200, 160).unwrap());
    let square = FloorSquare::new(engine.x, engine.y, 1.0);
    let motorcycle = ObjectSize {
        width_m: 2.1,
        height_m: 1.1,
    };
    let ros1 = camera.ros1_volume(&square, motorcycle.height_m);
    let mut segmenter = DepthSegmenter::new(DepthParams::default());
    let ros2 = segmenter
        .ros2(&depth, &camera, &fit.plane, ros1, &square, &motorcycle)
        .expect("the motorcycle is found");
    assert_eq!(ros2.groups, 1, "{ros2:?}");
    let iou = ros2.tight.iou(&MOTORCYCLE_BOX);
    assert!(
        iou > 0.85,
        "RoS2 {:?} vs {MOTORCYCLE_BOX:?}: IoU {iou}",
        ros2.tight
    );
    // The engine pixel's world point is about 0.3-0.6 m above the floor.
    assert!((0.2..0.8).contains(&engine.z), "{}", engine.z);
}
