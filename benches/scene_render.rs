//! One simulated 640 x 480 RGB-D frame (ray casting, Kinect noise), on the current thread
//! pool: run with RAYON_NUM_THREADS=1 for the one-core figure.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use tagsight::sim::scene::{Scene, SceneConfig};

fn bench(c: &mut Criterion) {
    let config = SceneConfig::default();
    let scene = Scene::random(&config, 3);
    c.bench_function("render_640x480", |b| b.iter(|| black_box(scene.render())));
}

criterion_group!(benches, bench);
criterion_main!(benches);
