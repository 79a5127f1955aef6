//! Replays Table II's fused pipeline over many seeds with each seed's detector trained once and
//! cached, so that a change to fusion (not to training) is judged on the held-out seeds in
//! minutes rather than the full eval's half hour. Prints a row per seed, the aggregate, and every
//! frame the fused pipeline got wrong or missed, then the table `tagsight eval --seeds` writes
//! (RFID only, RGB only and fused; also saved as `seeds-MODE.md` in the cache).
//!
//! `cargo run --release --example fusion_replay -- 11-30 [CACHE_DIR] [exact|fast]`
//!
//! The cache (default `target/fusion-replay`) holds `seed-N.json`, the detector
//! `eval::run` would train for seed N; delete it after changing the training recipe or the
//! simulator. The pyramid mode (default exact) is how the detectors search frames, as
//! `tagsight eval --pyramid` sets it; the records go to `records-MODE.json` in the cache.

use std::path::PathBuf;

use rayon::prelude::*;

use tagsight::eval::localization::{self, Table2Setup};
use tagsight::eval::metrics::FrameVerdict;
use tagsight::eval::seeds::{self, SeedRow, SeedsReport, parse_seed_list};
use tagsight::eval::summary;
use tagsight::eval::{self, EvalOptions, FrameRecord};
use tagsight::fusion::pipeline::ObjectDetector;
use tagsight::stats::rmse;
use tagsight::vision::PyramidMode;

fn detector_for(options: &EvalOptions, cache: &std::path::Path) -> ObjectDetector {
    let path = cache.join(format!("seed-{}.json", options.seed));
    if let Ok(text) = std::fs::read_to_string(&path) {
        return serde_json::from_str(&text).expect("cached detector");
    }
    let detector = eval::train_detector(options)
        .expect("training")
        .trained
        .detector;
    std::fs::write(&path, serde_json::to_string(&detector).unwrap()).unwrap();
    detector
}

fn records_for(seed: u64, cache: &std::path::Path, pyramid: PyramidMode) -> Vec<FrameRecord> {
    let options = EvalOptions::paper(seed);
    let mut detector = detector_for(&options, cache);
    detector.options.pyramid = pyramid;
    let inputs = eval::table2_inputs(&options);
    let setup = Table2Setup {
        scene: &options.scene,
        site: &inputs.site,
        survey: &inputs.survey,
        locate: &options.locate,
        delta_m: inputs.delta_m,
        detector: &detector,
        window_aspect: options.samples.window_aspect(),
    };
    localization::run_frames(&setup, &inputs.placements, &inputs.queries, 8)
        .expect("frames")
        .0
}

fn main() {
    let mut args = std::env::args().skip(1);
    let seeds = parse_seed_list(&args.next().unwrap_or_else(|| "11-30".into())).unwrap();
    let cache = PathBuf::from(args.next().unwrap_or_else(|| "target/fusion-replay".into()));
    let pyramid: PyramidMode = args
        .next()
        .map_or(Ok(PyramidMode::Exact), |mode| mode.parse())
        .expect("the pyramid mode is exact or fast");
    std::fs::create_dir_all(&cache).unwrap();

    let started = std::time::Instant::now();
    let (per_seed, seconds): (Vec<(u64, Vec<FrameRecord>)>, Vec<f64>) = seeds
        .par_iter()
        .map(|&seed| {
            let started = std::time::Instant::now();
            let records = records_for(seed, &cache, pyramid);
            ((seed, records), started.elapsed().as_secs_f64())
        })
        .unzip();

    let (mut tp, mut fp, mut fn_) = (0, 0, 0);
    let mut rmses = Vec::new();
    let mut times = Vec::new();
    println!("seed  rfid_rmse  fused_rmse  fallback_rmse  P%     R%     tp fp fn  misses");
    for (seed, records) in &per_seed {
        let rfid: Vec<f64> = records
            .iter()
            .filter_map(|r| r.rfid.map(|e| e.error_m))
            .collect();
        let fused: Vec<f64> = records
            .iter()
            .filter_map(|r| r.fused.found.map(|f| f.estimate.error_m))
            .collect();
        let fallback: Vec<f64> = records
            .iter()
            .filter_map(|r| {
                r.fused
                    .found
                    .map(|f| f.estimate.error_m)
                    .or(r.rfid.map(|e| e.error_m))
            })
            .collect();
        let counts = tagsight::eval::metrics::DetectionCounts::from_verdicts(
            records.iter().map(|r| r.fused.verdict),
        );
        tp += counts.true_positives;
        fp += counts.false_positives;
        fn_ += counts.false_negatives;
        times.extend(records.iter().map(|r| r.fused.time_ms));
        let fused_rmse = if fused.is_empty() {
            f64::NAN
        } else {
            rmse(&fused)
        };
        rmses.push(fused_rmse);
        let mut causes: Vec<String> = records
            .iter()
            .filter_map(|r| r.fused_miss.map(|c| format!("{c:?}")))
            .collect();
        causes.sort();
        println!(
            "{seed:>4}  {:>9.3}  {:>10.3}  {:>13.3}  {:>5.1}  {:>5.1}  {:>2} {:>2} {:>2}  {}",
            rmse(&rfid),
            fused_rmse,
            rmse(&fallback),
            counts.precision_percent().unwrap_or(f64::NAN),
            counts.recall_percent().unwrap_or(f64::NAN),
            counts.true_positives,
            counts.false_positives,
            counts.false_negatives,
            causes.join(",")
        );
    }
    let mut sorted = rmses.clone();
    sorted.sort_by(f64::total_cmp);
    times.sort_by(f64::total_cmp);
    println!(
        "mean {:.3}  median {:.3}  worst {:.3}  P {:.2}%  R {:.2}%  (tp {tp} fp {fp} fn {fn_})  median {:.2} ms/frame",
        tagsight::stats::mean(&rmses),
        tagsight::stats::median(&rmses),
        sorted.last().copied().unwrap_or(f64::NAN),
        100.0 * tp as f64 / (tp + fp).max(1) as f64,
        100.0 * tp as f64 / (tp + fn_).max(1) as f64,
        times.get(times.len() / 2).copied().unwrap_or(f64::NAN),
    );
    println!(
        "\nframes not right (seed index view yaw vis depth rfid_err verdict err source score cause):"
    );
    for (seed, records) in &per_seed {
        for r in records {
            let wrong = !matches!(
                r.fused.verdict,
                FrameVerdict::TruePositive | FrameVerdict::Nothing
            ) || r.fused.found.is_some_and(|f| f.estimate.error_m > 0.25);
            if !wrong {
                continue;
            }
            println!(
                "{seed:>3} {:>3} {:<5} {:>3} {:.2} {:.2} {:>5.2} {:<11} {:>5} {:<5} {:>6} {}",
                r.index,
                r.view,
                r.yaw_deg,
                r.visible_fraction,
                r.depth_fraction,
                r.rfid.map_or(f64::NAN, |e| e.error_m),
                format!("{:?}", r.fused.verdict),
                r.fused
                    .found
                    .map_or("-".into(), |f| format!("{:.2}", f.estimate.error_m)),
                r.fused
                    .found
                    .map_or("-".into(), |f| format!("{:?}", f.source)),
                r.fused
                    .found
                    .map_or("-".into(), |f| format!("{:.2}", f.score)),
                r.fused_miss.map_or("-".into(), |c| format!("{c:?}")),
            );
        }
    }
    // The table's rows need neither delta nor the claimed-error scale that `table2` also sums.
    let rows: Vec<SeedRow> = per_seed
        .iter()
        .zip(&seconds)
        .map(|((seed, records), &seconds)| {
            SeedRow::from_frames(*seed, records, &summary::table2(records, 0.0, 1.0), seconds)
        })
        .collect();
    let table = seeds::markdown(&SeedsReport::new(
        rows,
        started.elapsed().as_secs_f64(),
        rayon::current_num_threads(),
    ));
    println!("\n{table}");
    std::fs::write(cache.join(format!("seeds-{}.md", pyramid.as_str())), table).unwrap();
    let out = cache.join(format!("records-{}.json", pyramid.as_str()));
    std::fs::write(&out, serde_json::to_string(&per_seed).unwrap()).unwrap();
    eprintln!("records: {}", out.display());
}
