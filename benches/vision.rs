//! HOG-SVM detection speed on the paper's 640x480 frame (docs/ARCHITECTURE.md), one thread.
//!
//! Run with `cargo bench --bench vision`; `python3 benches/compare_opencv.py` runs this and
//! OpenCV 4.14 on the same image and parameters and prints the ratios.
//!
//! Rows ending in `_fast` use the fast pyramid (`PyramidMode::Fast`), the others the exact one.
//!
//! Detectors: the fixture's pseudo-random 972-weight detector ("paper_random", also what the
//! OpenCV comparison loads) and the same weights in reverse order, at the fixture's threshold,
//! so that a few percent of windows fire, as with a real detector.
//!
//! Times are the benchmark thread's CPU time (CLOCK_THREAD_CPUTIME_ID on Linux), not wall time:
//! on a shared machine the wall time counts other processes' turns on the CPU. The OpenCV side
//! of compare_opencv.py uses the same clock (`time.thread_time`).

#[path = "support/paper_detectors.rs"]
mod paper_detectors;

use std::hint::black_box;
use std::path::Path;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{Criterion, criterion_group, criterion_main};
use tagsight::geometry::PixelRect;
use tagsight::vision::hog::{self, BlockGrid, HogParams, HogScratch};
use tagsight::vision::{
    DetectOptions, DetectScratch, LoadedImage, PyramidMode, detect_multiscale, detect_single_scale,
};

/// The region of search used by the RoS benchmark (also in compare_opencv.py): ~120x240.
const ROS: PixelRect = PixelRect::new(300, 150, 120, 240);

fn fixture(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/hog")
        .join(name)
}

/// CPU time of the calling thread.
struct ThreadCpuTime;

#[cfg(target_os = "linux")]
fn thread_cpu_ns() -> u64 {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    /// Linux's CLOCK_THREAD_CPUTIME_ID (<time.h>).
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    unsafe extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

#[cfg(not(target_os = "linux"))]
fn thread_cpu_ns() -> u64 {
    // No portable thread clock: fall back to wall time.
    use std::sync::OnceLock;
    static START: OnceLock<std::time::Instant> = OnceLock::new();
    START
        .get_or_init(std::time::Instant::now)
        .elapsed()
        .as_nanos() as u64
}

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;

    fn start(&self) -> u64 {
        thread_cpu_ns()
    }

    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns() - start
    }

    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }

    fn zero(&self) -> u64 {
        0
    }

    fn to_f64(&self, value: &u64) -> f64 {
        *value as f64
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        // Values are nanoseconds, as WallTime's.
        static WALL: WallTime = WallTime;
        WALL.formatter()
    }
}

fn bench(c: &mut Criterion<ThreadCpuTime>) {
    let (frontal, side, threshold) = paper_detectors::detectors_and_threshold(&fixture(""));
    let params = HogParams::PAPER;
    let options = DetectOptions {
        hit_threshold: threshold,
        ..DetectOptions::default()
    };
    let mut scratch = DetectScratch::default();
    for mode in ["gray", "rgb"] {
        let image = LoadedImage::open(&fixture(&format!("motorcycle_640x480_{mode}.png"))).unwrap();
        let view = image.view();
        let whole = view.bounds();
        c.bench_function(&format!("multiscale_640x480_two_detectors_{mode}"), |b| {
            b.iter(|| {
                detect_multiscale(
                    view,
                    whole,
                    &[&frontal, &side],
                    &params,
                    &options,
                    &mut scratch,
                )
                .unwrap()
            })
        });
        c.bench_function(&format!("multiscale_640x480_one_detector_{mode}"), |b| {
            b.iter(|| {
                detect_multiscale(view, whole, &[&frontal], &params, &options, &mut scratch)
                    .unwrap()
            })
        });
        c.bench_function(&format!("single_scale_640x480_one_detector_{mode}"), |b| {
            b.iter(|| {
                detect_single_scale(view, whole, &[&frontal], &params, &options, &mut scratch)
                    .unwrap()
            })
        });
        c.bench_function(&format!("ros_120x240_two_detectors_{mode}"), |b| {
            b.iter(|| {
                detect_multiscale(
                    view,
                    ROS,
                    &[&frontal, &side],
                    &params,
                    &options,
                    &mut scratch,
                )
                .unwrap()
            })
        });
        // The fast pyramid (one exact octave, the levels between approximated).
        let fast = DetectOptions {
            pyramid: PyramidMode::Fast,
            ..options
        };
        for (name, region) in [("multiscale_640x480", whole), ("ros_120x240", ROS)] {
            c.bench_function(&format!("{name}_two_detectors_{mode}_fast"), |b| {
                b.iter(|| {
                    detect_multiscale(
                        view,
                        region,
                        &[&frontal, &side],
                        &params,
                        &fast,
                        &mut scratch,
                    )
                    .unwrap()
                })
            });
        }
        let mut hog_scratch = HogScratch::default();
        let mut grid = BlockGrid::default();
        c.bench_function(&format!("block_grid_640x480_{mode}"), |b| {
            b.iter(|| {
                hog::block_grid(view, &params, (8, 8), &mut hog_scratch, &mut grid).unwrap();
                black_box(grid.dims())
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(ThreadCpuTime).sample_size(30);
    targets = bench
}
criterion_main!(benches);
