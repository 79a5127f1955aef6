//! One detection case, repeated, for `valgrind --tool=callgrind` instruction counts (repeatable
//! on a shared machine, unlike times). Run it with 1 and 3 repetitions: half the difference is
//! one detection without the start-up and the first frame's allocations.
//!
//! `cargo build --release --example vision_callgrind`, then
//! `valgrind --tool=callgrind target/release/examples/vision_callgrind CASE MODE REPS`,
//! CASE one of `whole_gray`, `whole_rgb`, `ros_gray`, `ros_rgb`, `grid_gray`, `grid_rgb`, MODE
//! `exact` or `fast`.

#[path = "../benches/support/paper_detectors.rs"]
mod paper_detectors;

use std::path::Path;

use tagsight::geometry::PixelRect;
use tagsight::vision::hog::{self, BlockGrid, HogParams, HogScratch};
use tagsight::vision::{DetectOptions, DetectScratch, LoadedImage, detect_multiscale};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: vision_callgrind CASE MODE REPS";
    let case = args.get(1).expect(usage);
    let mode = args.get(2).expect(usage);
    let reps: usize = args.get(3).expect(usage).parse().expect("REPS is a number");
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/hog");
    let (frontal, side, threshold) = paper_detectors::detectors_and_threshold(&fixtures);
    let (what, color) = case.split_once('_').expect(usage);
    let image =
        LoadedImage::open(&fixtures.join(format!("motorcycle_640x480_{color}.png"))).unwrap();
    let view = image.view();
    let region = match what {
        "whole" | "grid" => view.bounds(),
        "ros" => PixelRect::new(300, 150, 120, 240),
        _ => panic!("{usage}"),
    };
    let options = DetectOptions {
        hit_threshold: threshold,
        pyramid: mode.parse().expect("MODE is exact or fast"),
        ..DetectOptions::default()
    };
    let params = HogParams::PAPER;
    let mut scratch = DetectScratch::default();
    let (mut hog_scratch, mut grid) = (HogScratch::default(), BlockGrid::default());
    let mut found = 0;
    for _ in 0..reps {
        if what == "grid" {
            hog::block_grid(view, &params, (8, 8), &mut hog_scratch, &mut grid).unwrap();
            found += grid.dims().0;
        } else {
            let hits = detect_multiscale(
                view,
                region,
                &[&frontal, &side],
                &params,
                &options,
                &mut scratch,
            )
            .unwrap();
            found += hits.iter().map(Vec::len).sum::<usize>();
        }
    }
    println!("{found}");
}
