//! `eval::run` on a tiny configuration: the same seed gives the same report (times aside),
//! another seed another one, and the report's files and required JSON keys are written.

use tagsight::eval::{EvalOptions, Report, run};
use tagsight::sim::samples::SamplePlan;
use tagsight::vision::recipe::RecipeOptions;
use tagsight::vision::{DetectorTrainOptions, TrainOptions};

/// A few samples, two Table I positions, one Table II position in two directions.
fn tiny(seed: u64) -> EvalOptions {
    EvalOptions {
        samples: SamplePlan {
            frontal: 4,
            side: 4,
            negatives: 6,
            ..SamplePlan::default()
        },
        training: RecipeOptions {
            training: DetectorTrainOptions {
                svm: TrainOptions {
                    c_grid: vec![0.1],
                    ..TrainOptions::default()
                },
                windows_per_negative_scene: 4,
                ..DetectorTrainOptions::default()
            },
            ..RecipeOptions::default()
        },
        table1_positions: vec![(1.4, 0.6), (3.0, 1.4)],
        table1_windows: 1,
        table2_positions: vec![(2.2, 0.9)],
        table2_orientations_deg: vec![180.0, 90.0],
        calibration_frames: 2,
        ..EvalOptions::paper(seed)
    }
}

fn run_in_temp(options: &EvalOptions) -> (Report, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("temp dir");
    let report = run(options, dir.path()).expect("tiny eval runs");
    (report, dir)
}

#[test]
fn same_seed_same_report_and_the_files_are_written() {
    let (first, dir) = run_in_temp(&tiny(7));
    let (second, _) = run_in_temp(&tiny(7));
    assert_eq!(first.without_timings(), second.without_timings());
    assert_eq!(first.frames.len(), 2);
    assert_eq!(first.table1.len(), 4);

    for file in [
        "report.md",
        "report.json",
        "error_map.png",
        "error_cdf.png",
        "table1_cdf.png",
        "detector.json",
    ] {
        assert!(dir.path().join(file).is_file(), "{file} missing");
        assert!(first.files.iter().any(|f| f == file), "{file} not listed");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("report.json")).unwrap())
            .unwrap();
    let table2 = &json["table2"];
    assert!(table2["rfid"]["rmse_m"].is_number());
    for key in ["precision", "recall", "time_ms"] {
        // Precision and recall may be null (nothing found) but must be present.
        assert!(table2["rgb"].get(key).is_some(), "rgb.{key}");
        assert!(table2["fused"].get(key).is_some(), "fused.{key}");
    }
    assert!(table2["fused"].get("rmse_m").is_some());
    assert!(table2["rgb"]["time_ms"].as_f64().unwrap() > 0.0);
    let markdown = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(
        markdown.contains("| RFID+RGB-D | 0.16 |"),
        "the paper's figure beside ours"
    );

    let (other, _) = run_in_temp(&tiny(8));
    assert_ne!(
        first.table1[0].query_errors, other.table1[0].query_errors,
        "another seed is another room"
    );
}

#[test]
fn empty_protocols_are_refused() {
    let options = EvalOptions {
        table2_orientations_deg: vec![],
        ..tiny(1)
    };
    let dir = tempfile::tempdir().unwrap();
    assert!(run(&options, dir.path()).is_err());
}

#[test]
fn many_seeds_give_a_row_each_and_the_split_aggregates() {
    use tagsight::eval::seeds::{Split, run_seeds};
    let dir = tempfile::tempdir().unwrap();
    let report = run_seeds(&[1, 12], tiny, dir.path()).expect("tiny multi-seed eval runs");
    let seeds: Vec<u64> = report.rows.iter().map(|r| r.seed).collect();
    assert_eq!(seeds, vec![1, 12]);
    assert_eq!(report.rows[1].split, Split::HeldOut);
    assert_eq!(report.held_out.as_ref().unwrap().seeds, vec![12]);
    assert_eq!(report.development.as_ref().unwrap().seeds, vec![1]);
    let all = report.all.as_ref().unwrap();
    // Two frames per seed: RFID locates every one of them.
    assert_eq!(all.rfid.counts.true_positives, 4);
    for file in [
        "seeds.md",
        "seeds.csv",
        "seeds.json",
        "seed-1/report.md",
        "seed-12/report.md",
    ] {
        assert!(dir.path().join(file).is_file(), "{file} missing");
    }
    let csv = std::fs::read_to_string(dir.path().join("seeds.csv")).unwrap();
    assert!(csv.lines().nth(2).unwrap().starts_with("12,held out,"));
    assert!(run_seeds(&[], tiny, dir.path()).is_err());
}
