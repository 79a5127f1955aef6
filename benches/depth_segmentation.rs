//! Depth RoS2 segmentation, depth position and RANSAC floor on the Middlebury "Motorcycle"
//! fixture (real depth), region 120 x 240 as a typical RoS1.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use serde::Deserialize;
use tagsight::geometry::{
    Camera, DepthView, FloorFitParams, FloorSquare, Intrinsics, PixelRect, Pose, UnprojectionTable,
    fit_floor_plane,
};
use tagsight::vision::depth::{AxisDepth, DepthParams, DepthSegmenter, ObjectSize};

#[derive(Deserialize)]
struct CameraFixture {
    width: u32,
    height: u32,
    intrinsics: Intrinsics,
    depth_scale_m: f64,
}

fn bench(c: &mut Criterion) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/depth");
    let json = std::fs::read_to_string(format!("{dir}/motorcycle_camera.json")).unwrap();
    let fixture: CameraFixture = serde_json::from_str(&json).unwrap();
    let data = image::open(format!("{dir}/motorcycle_depth.png"))
        .unwrap()
        .into_luma16()
        .into_raw();
    let depth =
        DepthView::new(fixture.width, fixture.height, &data, fixture.depth_scale_m).unwrap();
    let table = UnprojectionTable::new(&fixture.intrinsics, fixture.width, fixture.height);
    let fit = fit_floor_plane(&depth, &table, &FloorFitParams::default()).unwrap();
    let pose = Pose::from_camera_floor(&fit.plane).unwrap();
    let camera = Camera::new(fixture.width, fixture.height, fixture.intrinsics, pose).unwrap();
    let engine = camera.backproject(200.0, 160.0, depth.depth_m(200, 160).unwrap());
    let square = FloorSquare::new(engine.x, engine.y, 1.0);
    let object = ObjectSize {
        width_m: 2.1,
        height_m: 1.1,
    };
    let region = PixelRect::new(120, 5, 120, 240);
    let mut segmenter = DepthSegmenter::new(DepthParams::default());

    c.bench_function("ros2_120x240", |b| {
        b.iter(|| black_box(segmenter.ros2(&depth, &camera, &fit.plane, region, &square, &object)))
    });
    let window = PixelRect::new(150, 100, 32, 80);
    c.bench_function("object_position_32x80", |b| {
        b.iter(|| {
            black_box(segmenter.object_position(
                &depth,
                &camera,
                Some(&fit.plane),
                window,
                None,
                AxisDepth::round(0.1),
            ))
        })
    });
    c.bench_function("floor_ransac_371x250_stride4", |b| {
        b.iter(|| black_box(fit_floor_plane(&depth, &table, &FloorFitParams::default())))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
