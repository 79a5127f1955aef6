//! Writing the report: the target checks (see the `TARGET_*` constants), report.json,
//! report.md with the paper's figures beside ours, and the PNG figures.

use std::fmt::Write as _;
use std::path::Path;

use super::canvas::{BLUE, GREEN, ORANGE, PURPLE, RED};
use super::localization::ExampleFrame;
use super::metrics::ErrorStats;
use super::paper;
use super::plots::{self, FloorMapScene, Series};
use super::records::MissCause;
use super::rfid_cases::{VariantResult, missing_name};
use super::summary::{MethodResult, Table2, fused_failures};
use super::{EvalError, Report, TargetCheck};
use crate::sim::SimSite;

/// Targets of the fused pipeline: RMSE at most 0.10 m, precision 100%, recall at least 99%.
pub const TARGET_FUSED_RMSE_M: f64 = 0.10;
pub const TARGET_FUSED_PRECISION_PERCENT: f64 = 100.0;
pub const TARGET_FUSED_RECALL_PERCENT: f64 = 99.0;
/// Target time of the fused pipeline per frame, excluding decode: median at most 5 ms.
pub const TARGET_FUSED_MEDIAN_MS: f64 = 5.0;
/// "RFID-only RMSE close to the paper's ~1 m": within this band around its 1.02 m (the band
/// the simulator's own calibration test accepts for the four-survey case).
pub const RFID_RMSE_BAND_M: (f64, f64) = (0.7, 1.4);

/// What the figures need beyond the report.
pub struct Figures<'a> {
    pub site: &'a SimSite,
    pub example: Option<&'a ExampleFrame>,
    /// Table I: located query errors per case.
    pub case_errors: Vec<Vec<f64>>,
    pub camera_xy: (f64, f64),
    pub detector: &'a crate::fusion::pipeline::ObjectDetector,
}

pub fn targets(table2: &Table2, variants: &[VariantResult]) -> Vec<TargetCheck> {
    let fused = &table2.fused;
    let rfid = table2.rfid.rmse_m;
    let rmse_of = |pick: fn(&VariantResult) -> bool| {
        variants
            .iter()
            .find(|v| pick(v))
            .and_then(|v| v.table2.map(|s| s.rmse_m))
    };
    let default_rmse = rmse_of(|v| v.default);
    let printed_rmse = rmse_of(|v| v.paper_as_printed);
    vec![
        TargetCheck {
            what: "RFID+RGB-D RMSE (m)".into(),
            target: format!("<= {TARGET_FUSED_RMSE_M:.2}"),
            value: fused.rmse_m,
            met: fused.rmse_m.is_some_and(|v| v <= TARGET_FUSED_RMSE_M),
            timing: false,
        },
        TargetCheck {
            what: "RFID+RGB-D precision (%)".into(),
            target: format!("{TARGET_FUSED_PRECISION_PERCENT:.0}"),
            value: fused.precision,
            met: fused
                .precision
                .is_some_and(|v| v >= TARGET_FUSED_PRECISION_PERCENT),
            timing: false,
        },
        TargetCheck {
            what: "RFID+RGB-D recall (%)".into(),
            target: format!(">= {TARGET_FUSED_RECALL_PERCENT:.0}"),
            value: fused.recall,
            met: fused
                .recall
                .is_some_and(|v| v >= TARGET_FUSED_RECALL_PERCENT),
            timing: false,
        },
        TargetCheck {
            what: "RFID-only RMSE, paper layout (m)".into(),
            target: format!(
                "close to the paper's {:.2}: {:.1}..{:.1}",
                paper::RFID_RMSE_M,
                RFID_RMSE_BAND_M.0,
                RFID_RMSE_BAND_M.1
            ),
            value: rfid,
            met: rfid.is_some_and(|v| (RFID_RMSE_BAND_M.0..=RFID_RMSE_BAND_M.1).contains(&v)),
            timing: false,
        },
        TargetCheck {
            what: "RFID-only RMSE, default matching vs the paper's Algorithm 1 as printed (m)"
                .into(),
            target: format!(
                "below the printed algorithm's {}",
                printed_rmse.map_or("-".into(), |v| format!("{v:.3}"))
            ),
            value: default_rmse,
            // Compared at the report's millimetre precision: a smaller difference is a tie.
            met: matches!((default_rmse, printed_rmse),
                (Some(d), Some(p)) if (d * 1e3).round() < (p * 1e3).round()),
            timing: false,
        },
        TargetCheck {
            what: "RFID+RGB-D time per frame, median (ms)".into(),
            target: format!("<= {TARGET_FUSED_MEDIAN_MS:.0}"),
            value: Some(fused.time_median_ms),
            met: fused.time_median_ms <= TARGET_FUSED_MEDIAN_MS,
            timing: true,
        },
    ]
}

/// Writes the figures, report.json and report.md into `out_dir`, recording their names in
/// `report.files`.
pub fn write(out_dir: &Path, report: &mut Report, figures: &Figures<'_>) -> Result<(), EvalError> {
    std::fs::create_dir_all(out_dir).map_err(|source| EvalError::Write {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let save = |name: &str, image: &image::RgbImage| {
        let path = out_dir.join(name);
        image
            .save(&path)
            .map_err(|source| EvalError::Image { path, source })
    };
    let mut files = Vec::new();

    let scene = FloorMapScene {
        floor_m: (figures.site.floor().width_m, figures.site.floor().length_m),
        readers: figures
            .site
            .readers()
            .iter()
            .map(|r| (r.name.to_uppercase(), r.antenna.position_m))
            .collect(),
        camera_xy: figures.camera_xy,
    };
    save("error_map.png", &plots::floor_map(&scene, &report.frames))?;
    files.push("error_map.png".to_owned());

    let rfid: Vec<f64> = report
        .frames
        .iter()
        .filter_map(|r| r.rfid.map(|e| e.error_m))
        .collect();
    let fused: Vec<f64> = report
        .frames
        .iter()
        .filter_map(|r| r.fused.found.map(|f| f.estimate.error_m))
        .collect();
    let rgb: Vec<f64> = report
        .frames
        .iter()
        .filter_map(|r| r.rgb.found.map(|f| f.estimate.error_m))
        .collect();
    let cdf = plots::cdf_plot(
        "TABLE II: ERROR CDF",
        &[
            Series {
                name: "RFID ONLY",
                colour: RED,
                errors: &rfid,
            },
            Series {
                name: "RGB ONLY (WHOLE IMAGE)",
                colour: BLUE,
                errors: &rgb,
            },
            Series {
                name: "RFID+RGB-D",
                colour: GREEN,
                errors: &fused,
            },
        ],
    );
    save("error_cdf.png", &cdf)?;
    files.push("error_cdf.png".to_owned());

    let names: Vec<String> = report
        .table1
        .iter()
        .map(|c| format!("CASE {}", c.case))
        .collect();
    let colours = [RED, BLUE, GREEN, ORANGE, PURPLE];
    let series: Vec<Series<'_>> = figures
        .case_errors
        .iter()
        .zip(&names)
        .enumerate()
        .map(|(i, (errors, name))| Series {
            name,
            colour: colours[i % colours.len()],
            errors,
        })
        .collect();
    save(
        "table1_cdf.png",
        &plots::cdf_plot("TABLE I: RFID ERROR CDF PER CASE", &series),
    )?;
    files.push("table1_cdf.png".to_owned());

    if let Some(example) = figures.example {
        save("example_frame.png", &example.image)?;
        files.push("example_frame.png".to_owned());
    }
    let detector_path = out_dir.join("detector.json");
    std::fs::write(&detector_path, serde_json::to_string(figures.detector)?).map_err(|source| {
        EvalError::Write {
            path: detector_path.clone(),
            source,
        }
    })?;
    files.push("detector.json".to_owned());
    files.push("report.json".to_owned());
    files.push("report.md".to_owned());
    report.files = files;

    let json_path = out_dir.join("report.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(report)?).map_err(|source| {
        EvalError::Write {
            path: json_path.clone(),
            source,
        }
    })?;
    let md_path = out_dir.join("report.md");
    std::fs::write(&md_path, markdown(report)).map_err(|source| EvalError::Write {
        path: md_path.clone(),
        source,
    })
}

fn miss_text(cause: MissCause) -> &'static str {
    match cause {
        MissCause::NoRfidFix => "no RFID fix (tag unheard or too few shared readers)",
        MissCause::SquareOutOfView => "delta-square out of view",
        MissCause::Ros1MissesObject => "RoS1 does not hold the object (RFID error beyond delta)",
        MissCause::Ros2MissesObject => {
            "RoS2 does not hold the object (depth kept something else; RoS1 is searched only when RoS2 gives no hit)"
        }
        MissCause::Ros2NarrowerThanWindow => {
            "RoS2 holds the object but is narrower than a window-shaped box around it"
        }
        MissCause::Detector => "detector below threshold in a region that fits the window",
    }
}

fn miss_label(cause: MissCause) -> &'static str {
    match cause {
        MissCause::NoRfidFix => "no RFID fix",
        MissCause::SquareOutOfView => "square out of view",
        MissCause::Ros1MissesObject => "RoS1",
        MissCause::Ros2MissesObject => "RoS2 elsewhere",
        MissCause::Ros2NarrowerThanWindow => "RoS2 too narrow",
        MissCause::Detector => "detector",
    }
}

fn m(value: Option<f64>) -> String {
    value.map_or("-".into(), |v| format!("{v:.3}"))
}

fn pct(value: Option<f64>) -> String {
    value.map_or("-".into(), |v| format!("{v:.2}"))
}

fn range(stats: &Option<ErrorStats>) -> String {
    stats.map_or("-".into(), |s| format!("[{:.2}-{:.2}]", s.min_m, s.max_m))
}

/// The report as Markdown.
pub fn markdown(report: &Report) -> String {
    let mut out = String::new();
    let t2 = &report.table2;
    let _ = writeln!(out, "# tagsight eval (seed {})\n", report.seed);
    let _ = writeln!(
        out,
        "The experiments of Nguyen, Tran and Vu, \"Accurate object localization using RFID and \
         Microsoft Kinect Sensor\" (KSE 2016, section IV), on the simulated site: a 4.8 m x 2.4 m \
         floor, two antennas on 1 m frames, a Kinect v1 at 1.5 m, a guitar-like object. \
         Reproduce with `tagsight eval --seed {} --out DIR`. Everything but the times is \
         deterministic for the seed. Precision and recall are percentages.\n",
        report.seed
    );

    let _ = writeln!(out, "## Targets\n");
    let _ = writeln!(out, "| what | target | this run | met |\n|---|---|---|---|");
    for t in &report.targets {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            t.what,
            t.target,
            t.value.map_or("-".into(), |v| format!("{v:.3}")),
            if t.met { "yes" } else { "**no**" }
        );
    }

    let _ = writeln!(
        out,
        "\n## Table I: RFID only, four case studies\n\n{} test positions (centres of the 0.4 m \
         survey cells), {} one-second queries each on the day after the survey; K = {}, {} \
         weighting, missing readers: {}. The paper gives each case's error range [0-max] and \
         average; ours are the range and mean of the per-position RMSE, and the RMSE over all \
         queries.\n",
        report.protocol.table1_positions.len(),
        report.protocol.table1_windows,
        report.protocol.locate.k,
        report.protocol.locate.weighting,
        missing_name(&report.protocol.locate.missing),
    );
    let _ = writeln!(
        out,
        "| case | setup | layout | paper range (m) | paper mean (m) | ours range (m) | ours mean (m) | ours RMSE (m) | unlocated |\n|---|---|---|---|---|---|---|---|---|"
    );
    for c in &report.table1 {
        let _ = writeln!(
            out,
            "| {} | {} | {} | [0-{:.2}] | {:.2} | {} | {} | {} | {} |",
            c.case,
            c.title,
            c.layout,
            c.paper.max_m,
            c.paper.mean_m,
            range(&c.position_rmse),
            m(c.position_rmse.map(|s| s.mean_m)),
            m(c.query_errors.map(|s| s.rmse_m)),
            c.unlocated
        );
    }

    let _ = writeln!(
        out,
        "\n## Table II: RFID only, RGB only and RFID+RGB-D\n\n{} positions x {} directions = {} \
         frames ({} with the object observable). RFID against the four orientation surveys of \
         the paper's layout; delta (leave-one-out p90) = {:.2} m (the paper: {:.2} m). Times are \
         per frame on one thread (RFID: locate; RGB only: the pipeline over the whole image; \
         RFID+RGB-D: locate + pipeline), mean / median; the paper's are seconds on its PC.\n",
        report.protocol.table2_positions.len(),
        report.protocol.table2_orientations_deg.len(),
        t2.frames,
        t2.observable,
        t2.delta_m,
        paper::DELTA_M
    );
    if let Some(coverage) = t2.rfid_details.claimed_coverage {
        let _ = writeln!(
            out,
            "RFID error claims: the true error is within the claimed error_m in {:.0}% of frames \
             ({:.0}% before the survey's leave-one-out calibration, factor {:.2}); the service \
             claims 68%.\n",
            coverage * 100.0,
            t2.rfid_details.claimed_coverage_raw.unwrap_or(f64::NAN) * 100.0,
            t2.rfid_details.error_scale
        );
    }
    let _ = writeln!(
        out,
        "| method | RMSE (m) paper | RMSE (m) ours | precision paper | precision ours | recall paper | recall ours | time paper (s) | time ours (ms) |\n|---|---|---|---|---|---|---|---|---|"
    );
    let row = |out: &mut String,
               name: &str,
               ours: &MethodResult,
               paper: (Option<f64>, f64, f64, Option<f64>),
               rmse_shown: bool| {
        let _ = writeln!(
            out,
            "| {name} | {} | {} | {:.2} | {} | {:.2} | {} | {} | {:.2} / {:.2} |",
            paper.0.map_or("-".into(), |v| format!("{v:.2}")),
            if rmse_shown {
                m(ours.rmse_m)
            } else {
                format!("({})", m(ours.rmse_m))
            },
            paper.1,
            pct(ours.precision),
            paper.2,
            pct(ours.recall),
            paper.3.map_or("-".into(), |v| format!("{v:.3}")),
            ours.time_ms,
            ours.time_median_ms
        );
    };
    row(
        &mut out,
        "Only RFID",
        &t2.rfid,
        (
            Some(paper::RFID_RMSE_M),
            paper::RFID_PRECISION_PERCENT,
            paper::RFID_RECALL_PERCENT,
            None,
        ),
        true,
    );
    row(
        &mut out,
        "Only RGB (whole image)",
        &t2.rgb,
        (
            None,
            paper::RGB_PRECISION_PERCENT,
            paper::RGB_RECALL_PERCENT,
            Some(paper::RGB_TIME_S),
        ),
        false,
    );
    row(
        &mut out,
        "RFID+RGB-D",
        &t2.fused,
        (
            Some(paper::FUSED_RMSE_M),
            paper::FUSED_PRECISION_PERCENT,
            paper::FUSED_RECALL_PERCENT,
            Some(paper::FUSED_TIME_S),
        ),
        true,
    );
    let counts = |r: &MethodResult| {
        format!(
            "TP {} / FP {} / FN {}",
            r.counts.true_positives, r.counts.false_positives, r.counts.false_negatives
        )
    };
    let fd = &t2.fused_details;
    let _ = writeln!(
        out,
        "\n- A detection is a true positive when its box has IoU >= {:.1} with the ground-truth \
         box widened about its centre to the window's shape ({:.2} = 32/80), as the Caltech \
         pedestrian benchmark standardises its boxes; seen from the side the guitar is a tenth \
         as wide as tall and no 32x80 window could reach IoU 0.5 with its raw box. Against the \
         raw box: RGB only precision {} / recall {}, RFID+RGB-D precision {} / recall {}.\n\
         - Counts: RGB only {}; RFID+RGB-D {}. An object less than half visible or cut by the \
         image border is not required (a detection on it counts neither way).\n\
         - RMSE is over the positions each method reported (the RGB-only one, in brackets, is \
         not in the paper). With the RFID fix standing in where the fused pipeline found \
         nothing: {} m. Fused positions from depth: {}, from the floor under the window (no \
         depth there): {}; RoS2 found in {} of {} detections; mean searched area {:.0} px \
         against RoS1's {:.0} px.\n\
         - RFID+RGB-D stage medians per frame: regions {:.2} ms, depth (RoS2 and the depth \
         fix) {:.2} ms, HOG-SVM search {:.2} ms.",
        report.protocol.iou_threshold,
        report.protocol.window_aspect,
        pct(t2.rgb.precision_raw_box),
        pct(t2.rgb.recall_raw_box),
        pct(t2.fused.precision_raw_box),
        pct(t2.fused.recall_raw_box),
        counts(&t2.rgb),
        counts(&t2.fused),
        m(fd.with_rfid_fallback.map(|s| s.rmse_m)),
        fd.from_depth,
        fd.from_floor,
        fd.with_ros2,
        t2.fused.reported,
        fd.mean_search_area_px,
        fd.mean_ros1_area_px,
        t2.fused.stages_median_ms.rfid,
        t2.fused.stages_median_ms.depth,
        t2.fused.stages_median_ms.hog,
    );

    if !fd.miss_causes.is_empty() {
        let _ = writeln!(
            out,
            "\n### Why RFID+RGB-D missed (the pipeline's region steps replayed on each missed frame)\n\n| first stage that lost the object | frames |\n|---|---|"
        );
        for c in &fd.miss_causes {
            let _ = writeln!(out, "| {} | {} |", miss_text(c.cause), c.frames);
        }
    }

    let _ = writeln!(
        out,
        "\n### By object direction (the paper's Fig. 11: fused RMSE {:.2} m from the front, {:.2} m from the back)\n",
        paper::FUSED_FRONT_RMSE_M,
        paper::FUSED_BACK_RMSE_M
    );
    let _ = writeln!(
        out,
        "| yaw (deg) | frames | views front/side/back | RFID RMSE (m) | fused RMSE (m) | fused recall | RGB-only precision |\n|---|---|---|---|---|---|---|"
    );
    for d in &t2.directions {
        let _ = writeln!(
            out,
            "| {:.0} | {} | {}/{}/{} | {} | {} | {} | {} |",
            d.yaw_deg,
            d.frames,
            d.front,
            d.side,
            d.back,
            m(d.rfid_rmse_m),
            m(d.fused_rmse_m),
            pct(d.fused_recall),
            pct(d.rgb_precision)
        );
    }

    let _ = writeln!(
        out,
        "\n## RoS1 rules (RFID+RGB-D)\n\n| rule | RMSE (m) | precision | recall | time mean / median (ms) | mean RoS1 (px) | mean searched (px) | RoS2 found |\n|---|---|---|---|---|---|---|---|"
    );
    for rule in &report.ros1_rules {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {:.2} / {:.2} | {:.0} | {:.0} | {} of {} |",
            rule.rule,
            m(rule.result.rmse_m),
            pct(rule.result.precision),
            pct(rule.result.recall),
            rule.result.time_ms,
            rule.result.time_median_ms,
            rule.details.mean_ros1_area_px,
            rule.details.mean_search_area_px,
            rule.details.with_ros2,
            rule.result.reported
        );
    }

    let _ = writeln!(
        out,
        "\n## WKNN matching variants (same surveys and queries)\n\n| weighting | missing readers | K | Table I case 1 RMSE (m) | Table II RFID RMSE (m) | leave-one-out RMSE (m) | unlocated (case 1 / Table II) | note |\n|---|---|---|---|---|---|---|---|"
    );
    for v in &report.weighting {
        let note = match (v.default, v.paper_as_printed) {
            (true, _) => "tagsight default",
            (_, true) => "the paper's Algorithm 1 as printed",
            _ => "",
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} / {} | {} |",
            v.weighting,
            v.missing,
            v.k,
            m(v.case1.map(|s| s.rmse_m)),
            m(v.table2.map(|s| s.rmse_m)),
            m(v.leave_one_out.map(|s| s.rmse_m)),
            v.case1_unlocated,
            v.table2_unlocated,
            note
        );
    }

    let tr = &report.training;
    let _ = writeln!(
        out,
        "\n## Detector\n\nHOG 32x80 (972 features), linear SVM, one round of hard-negative \
         mining. Samples (paper: {} frontal, {} side, {} negatives): {} frontal ({} of them from \
         behind), {} side, {} negatives from renders without the object, and {} crops of the object's upper or lower half as negatives.\n\n| view | positives | \
         negatives (hard) | C | train accuracy | CV accuracy |\n|---|---|---|---|---|---|",
        paper::FRONTAL_POSITIVES,
        paper::SIDE_POSITIVES,
        paper::NEGATIVES,
        tr.frontal_samples,
        tr.back_samples,
        tr.side_samples,
        tr.negative_samples,
        tr.part_negative_samples
    );
    for (name, v) in [("frontal", &tr.frontal), ("side", &tr.side)] {
        let _ = writeln!(
            out,
            "| {name} | {} | {} ({}) | {} | {:.4} | {} |",
            v.positives,
            v.negatives,
            v.hard_negatives,
            v.c,
            v.train_accuracy,
            v.cv_accuracy.map_or("-".into(), |a| format!("{a:.4}"))
        );
    }

    let c = &tr.calibration;
    let _ = writeln!(
        out,
        "\nEach positive also trains mirrored, and window-shaped crops of its halves train as negatives. Hit threshold {:.2} (OpenCV's default is 0), the lowest with the best F1 on the recipe's grouped cross-validation: held-out precision {:.1}% / recall {:.1}% over {} object and {} other windows; Platt calibration {}. On {} validation renders at random placements ({} observable), each located by its own simulated reads and searched by the fused pipeline: precision {} / recall {}.",
        c.hit_threshold,
        100.0 * tr.held_out.precision,
        100.0 * tr.held_out.recall,
        tr.held_out.positives,
        tr.held_out.negatives,
        tr.platt.map_or("none (one class only)".into(), |p| format!(
            "a = {:.3}, b = {:.3}",
            p.a, p.b
        )),
        c.frames,
        c.observable,
        pct(c.precision),
        pct(c.recall)
    );

    let failures = fused_failures(&report.frames);
    let _ = writeln!(
        out,
        "\n## Frames the fused pipeline got wrong ({})\n",
        failures.len()
    );
    if !failures.is_empty() {
        let _ = writeln!(
            out,
            "| frame | position (m) | yaw | view | visible | depth share | RFID error (m) | verdict | lost at | found box | truth box |\n|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for f in failures {
            let _ = writeln!(
                out,
                "| {} | ({:.1}, {:.1}) | {:.0} | {} | {:.2} | {:.2} | {} | {:?} | {} | {} | {} |",
                f.index,
                f.x,
                f.y,
                f.yaw_deg,
                f.view,
                f.visible_fraction,
                f.depth_fraction,
                m(f.rfid.map(|e| e.error_m)),
                f.fused.verdict,
                f.fused_miss.map_or("-", miss_label),
                f.fused
                    .found
                    .map_or("-".into(), |x| format!("{:?}", x.bbox)),
                f.truth_bbox.map_or("-".into(), |b| format!("{b:?}"))
            );
        }
    }

    let s = &report.stage_seconds;
    let _ = writeln!(
        out,
        "\n## Figures and run time\n\n{}\n\nStages (s): Table I {:.1}, samples {:.1}, training {:.1}, Table II {:.1}; total {:.1}.",
        report
            .files
            .iter()
            .filter(|f| f.ends_with(".png"))
            .map(|f| format!("![{f}]({f})"))
            .collect::<Vec<_>>()
            .join("\n"),
        s.table1,
        s.samples,
        s.training,
        s.table2,
        s.total
    );
    out
}
