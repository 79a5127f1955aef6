//! How detection scales across cores (issue 15: frames on two workers at least 1.9 times as
//! fast as on one). A batch of frames, each the whole 640x480 RGB fixture searched by both
//! paper detectors (exact pyramid), is split between one and then two threads, each with its
//! own scratch, as the service's frame workers have. Wall time, since the point is how much
//! the second core adds; run it on a quiet machine.
//!
//!     cargo bench --bench workers
//!
//! It prints the speed-up from the two medians of the same run.

#[path = "support/paper_detectors.rs"]
mod paper_detectors;

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use tagsight::vision::hog::HogParams;
use tagsight::vision::{DetectOptions, DetectScratch, ImageRef, LinearSvm, LoadedImage};

/// Frames per iteration: an even split, so that neither worker waits for the other.
const BATCH: usize = 8;
const GROUP: &str = "workers_640x480_rgb_two_detectors";

/// Searches `frames` whole frames on `workers` threads, `frames / workers` each.
fn run_batch(
    view: ImageRef<'_>,
    detectors: &[&LinearSvm],
    options: &DetectOptions,
    workers: usize,
    scratches: &mut [DetectScratch],
) -> usize {
    let per_worker = BATCH / workers;
    std::thread::scope(|scope| {
        let handles: Vec<_> = scratches[..workers]
            .iter_mut()
            .map(|scratch| {
                scope.spawn(move || {
                    (0..per_worker)
                        .map(|_| {
                            tagsight::vision::detect_multiscale(
                                view,
                                view.bounds(),
                                detectors,
                                &HogParams::PAPER,
                                options,
                                scratch,
                            )
                            .expect("the fixture is searchable")
                            .len()
                        })
                        .sum::<usize>()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a worker finished"))
            .sum()
    })
}

/// The median of one benchmark of this run, in nanoseconds, from criterion's estimates.
fn median_ns(function: &str) -> Option<f64> {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    let path = target
        .join("criterion")
        .join(GROUP)
        .join(function)
        .join("new/estimates.json");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
    json["median"]["point_estimate"].as_f64()
}

fn bench(c: &mut Criterion) {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/hog");
    let (frontal, side, threshold) = paper_detectors::detectors_and_threshold(&fixtures);
    let image = LoadedImage::open(&fixtures.join("motorcycle_640x480_rgb.png")).unwrap();
    let view = image.view();
    let options = DetectOptions {
        hit_threshold: threshold,
        ..DetectOptions::default()
    };
    let detectors = [&frontal, &side];
    let mut scratches = vec![DetectScratch::default(), DetectScratch::default()];

    let mut group = c.benchmark_group(GROUP);
    group.throughput(Throughput::Elements(BATCH as u64));
    group.sample_size(20);
    for (name, workers) in [("one_worker", 1), ("two_workers", 2)] {
        group.bench_function(name, |b| {
            b.iter(|| run_batch(view, &detectors, &options, workers, &mut scratches))
        });
    }
    group.finish();

    if let (Some(one), Some(two)) = (median_ns("one_worker"), median_ns("two_workers")) {
        println!(
            "{GROUP}: {:.1} frames/s on one worker, {:.1} on two: {:.2}x (target 1.9x)",
            BATCH as f64 / one * 1e9,
            BATCH as f64 / two * 1e9,
            one / two
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
