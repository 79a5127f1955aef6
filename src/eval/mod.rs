//! `tagsight eval`: the paper's experiments (section IV) reproduced on the simulator.
//!
//! Table I (RFID only, four case studies, 18 positions), Table II (RFID only, RGB only over the
//! whole image, and RFID+RGB-D, over 20 positions x 4 object directions), the WKNN matching
//! variants and the two RoS1 rules side by side, with the paper's figures beside ours. [`run`]
//! writes report.md, report.json and PNG figures to a directory.
//!
//! Deterministic for a seed except for the measured times: every random stream is derived from
//! the seed and a purpose, and parallel work gives each item its own stream.

pub mod calibration;
pub mod canvas;
pub mod glyphs;
pub mod localization;
pub mod metrics;
pub mod paper;
pub mod plots;
pub mod records;
pub mod report;
pub mod rfid_cases;
pub mod seeds;
pub mod summary;

use std::path::{Path, PathBuf};
use std::time::Instant;

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::Serialize;
use thiserror::Error;

use crate::rfid::{self, LocateParams};
use crate::sim::SimSite;
use crate::sim::samples::{self, SampleError, SamplePlan};
use crate::sim::scene::SceneConfig;
use crate::vision::PyramidMode;
use crate::vision::object_detector::PlattScaling;
use crate::vision::recipe::{self, HeldOut, RecipeOptions};
use crate::vision::{HogParams, TrainedDetector, VisionError};

pub use crate::seed::stream_seed;
pub use records::FrameRecord;
pub use rfid_cases::{CaseResult, VariantResult};
pub use summary::{MethodResult, Ros1RuleResult, Table2};

/// Random stream purposes (see [`stream_seed`]).
pub const STREAM_SCENES: u64 = 1;
pub const STREAM_TABLE2_READS: u64 = 2;
pub const STREAM_SURVEY: u64 = 3;
pub const STREAM_SAMPLES: u64 = 4;
pub const STREAM_CALIBRATION: u64 = 5;

/// Validation placements for the hit threshold: the part of the floor the camera sees whole,
/// as Table II's positions, but drawn at random.
const CALIBRATION_X_RANGE_M: (f64, f64) = (1.2, 4.6);
const CALIBRATION_Y_RANGE_M: (f64, f64) = (0.3, 2.1);

/// [`EvalOptions::quick`] keeps one in this many samples, positions and validation frames.
const QUICK_SHARE: usize = 4;

/// Frames rendered at once before the pipeline runs over them: a few per core, so rendering
/// keeps both cores busy while memory stays at a few dozen frames.
const RENDER_BATCH: usize = 8;

#[derive(Debug, Error)]
pub enum EvalError {
    #[error("eval options: {0}")]
    Options(String),
    #[error("training samples: {0}")]
    Samples(#[from] SampleError),
    #[error("detector training: {0}")]
    Training(#[from] VisionError),
    #[error("Table II frames: {0}")]
    Frames(#[from] localization::FrameError),
    #[error("writing {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("writing {path}: {source}")]
    Image {
        path: PathBuf,
        source: image::ImageError,
    },
    #[error("encoding the report: {0}")]
    Json(#[from] serde_json::Error),
    #[error("seed {seed}: {source}")]
    Seed { seed: u64, source: Box<EvalError> },
}

/// What to run. `Default` is the paper's protocol with seed 1.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalOptions {
    pub seed: u64,
    pub scene: SceneConfig,
    pub samples: SamplePlan,
    pub training: RecipeOptions,
    /// Matching used for every RFID fix (see [`rfid_cases::eval_locate_params`]).
    pub locate: LocateParams,
    pub table1_positions: Vec<(f64, f64)>,
    /// One-second queries per Table I position; each position's RMSE is over these.
    pub table1_windows: usize,
    pub table2_positions: Vec<(f64, f64)>,
    pub table2_orientations_deg: Vec<f64>,
    /// Validation renders the detector's hit threshold is checked on (see [`calibration`]).
    pub calibration_frames: usize,
    /// How the trained detector searches frames (`--pyramid`), to compare the fast pyramid's
    /// accuracy with the exact one's.
    pub pyramid: PyramidMode,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self::paper(1)
    }
}

impl EvalOptions {
    /// The paper's protocol: its sample counts, 18 Table I positions (5 queries each), 20
    /// Table II positions in 4 directions, in the seed's room (the paper's for seed 1).
    pub fn paper(seed: u64) -> Self {
        Self {
            seed,
            scene: SceneConfig::for_seed(seed),
            samples: SamplePlan::default(),
            training: RecipeOptions::default(),
            locate: rfid_cases::eval_locate_params(),
            table1_positions: rfid_cases::table1_positions(),
            table1_windows: 5,
            table2_positions: localization::table2_positions(),
            table2_orientations_deg: localization::table2_orientations_deg(),
            calibration_frames: 120,
            pyramid: PyramidMode::Exact,
        }
    }

    /// A smoke run of the paper's protocol: a quarter of its samples, validation frames and
    /// Table II positions (every direction), one query per Table I position. For trying a
    /// change across many seeds quickly; its figures are not the paper protocol's.
    pub fn quick(seed: u64) -> Self {
        let paper = Self::paper(seed);
        Self {
            samples: SamplePlan {
                frontal: paper.samples.frontal / QUICK_SHARE,
                side: paper.samples.side / QUICK_SHARE,
                negatives: paper.samples.negatives / QUICK_SHARE,
                ..paper.samples.clone()
            },
            table1_windows: 1,
            table2_positions: paper
                .table2_positions
                .iter()
                .copied()
                .step_by(QUICK_SHARE)
                .collect(),
            calibration_frames: paper.calibration_frames / QUICK_SHARE,
            ..paper
        }
    }

    fn validate(&self) -> Result<(), EvalError> {
        let fail = |why: &str| Err(EvalError::Options(why.to_owned()));
        if self.table1_positions.is_empty() || self.table1_windows == 0 {
            return fail("Table I needs at least one position and one query per position");
        }
        if self.table2_positions.is_empty() || self.table2_orientations_deg.is_empty() {
            return fail("Table II needs at least one position and one direction");
        }
        let finite = |(x, y): &(f64, f64)| x.is_finite() && y.is_finite();
        if !self
            .table1_positions
            .iter()
            .chain(&self.table2_positions)
            .all(finite)
            || !self.table2_orientations_deg.iter().all(|d| d.is_finite())
        {
            return fail("positions and directions must be finite");
        }
        if self.calibration_frames == 0 {
            return fail("the hit threshold needs at least one validation frame");
        }
        if self.samples.frontal == 0 || self.samples.side == 0 || self.samples.negatives == 0 {
            return fail("the detector needs frontal, side and negative samples");
        }
        self.locate
            .validate()
            .or_else(|e| fail(&format!("locate parameters: {e}")))
    }
}

/// The experiment's settings as the report records them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Protocol {
    pub table1_positions: Vec<(f64, f64)>,
    pub table1_windows: usize,
    pub table2_positions: Vec<(f64, f64)>,
    pub table2_orientations_deg: Vec<f64>,
    pub locate: LocateParams,
    pub query_window_ms: i64,
    pub survey_day: u32,
    pub query_day: u32,
    pub window_aspect: f64,
    pub iou_threshold: f64,
}

/// How the detector was trained.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrainingSummary {
    pub frontal_samples: usize,
    /// Of the frontal samples, seen from behind.
    pub back_samples: usize,
    pub side_samples: usize,
    pub negative_samples: usize,
    /// Window-shaped crops of the object's halves, trained as negatives.
    pub part_negative_samples: usize,
    pub frontal: ViewTraining,
    pub side: ViewTraining,
    /// Mirror images added to the positives.
    pub mirrored: bool,
    /// Precision and recall of the recipe's cross-validation, at the hit threshold it chose.
    pub held_out: HeldOut,
    /// The Platt calibration fitted on the held-out scores.
    pub platt: Option<PlattScaling>,
    pub calibration: calibration::Calibration,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViewTraining {
    pub positives: usize,
    pub negatives: usize,
    pub hard_negatives: usize,
    pub c: f64,
    pub train_accuracy: f64,
    pub cv_accuracy: Option<f64>,
}

impl From<&TrainedDetector> for ViewTraining {
    fn from(t: &TrainedDetector) -> Self {
        Self {
            positives: t.positives,
            negatives: t.negatives,
            hard_negatives: t.hard_negatives,
            c: t.c,
            train_accuracy: t.train_accuracy,
            cv_accuracy: t.cv_accuracy,
        }
    }
}

/// One of the project's targets (see `report`: fused accuracy and speed, RFID-only accuracy
/// near the paper's) and this run's value for it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetCheck {
    pub what: String,
    pub target: String,
    pub value: Option<f64>,
    pub met: bool,
    /// Depends on measured time, so it varies between runs of one seed.
    pub timing: bool,
}

/// Wall-clock seconds per stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageSeconds {
    pub table1: f64,
    pub samples: f64,
    pub training: f64,
    pub table2: f64,
    pub total: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub seed: u64,
    pub protocol: Protocol,
    pub table1: Vec<CaseResult>,
    pub table2: Table2,
    pub ros1_rules: Vec<Ros1RuleResult>,
    pub weighting: Vec<VariantResult>,
    pub training: TrainingSummary,
    pub targets: Vec<TargetCheck>,
    /// The frame shown annotated in example_frame.png.
    pub example_frame: Option<usize>,
    pub frames: Vec<FrameRecord>,
    pub stage_seconds: StageSeconds,
    /// Files written, relative to the output directory.
    pub files: Vec<String>,
}

impl Report {
    /// The report with every measured time zeroed (and time targets unmet): what must be equal
    /// between two runs of one seed.
    pub fn without_timings(&self) -> Report {
        let mut r = self.clone();
        let zero = |m: &mut MethodResult| {
            m.time_ms = 0.0;
            m.time_median_ms = 0.0;
            m.stages_median_ms = Default::default();
        };
        zero(&mut r.table2.rfid);
        zero(&mut r.table2.rgb);
        zero(&mut r.table2.fused);
        for rule in &mut r.ros1_rules {
            zero(&mut rule.result);
        }
        for frame in &mut r.frames {
            frame.rfid_time_ms = 0.0;
            for mode in [
                &mut frame.rgb,
                &mut frame.fused,
                &mut frame.fused_paper_square,
            ] {
                mode.time_ms = 0.0;
                mode.stages_ms = Default::default();
            }
        }
        for target in r.targets.iter_mut().filter(|t| t.timing) {
            target.value = None;
            target.met = false;
        }
        r.stage_seconds = StageSeconds::default();
        r
    }
}

/// Table II's inputs for one seed: the paper's site on the query day, its four orientation
/// surveys, their leave-one-out and the RFID error radius derived from it, and the frames'
/// placements with their RFID queries.
pub struct Table2Inputs {
    pub site: SimSite,
    pub survey: rfid::Survey,
    pub leave_one_out: rfid::Evaluation,
    pub delta_m: f64,
    pub placements: Vec<localization::Placement>,
    pub queries: Vec<rfid_cases::RssiQuery>,
}

pub fn table2_inputs(options: &EvalOptions) -> Table2Inputs {
    let seed = options.seed;
    let site = SimSite::paper(seed);
    let mut survey_rng = Pcg64Mcg::seed_from_u64(stream_seed(seed, STREAM_SURVEY, 0));
    let survey = rfid_cases::orientation_surveys(&site, &mut survey_rng);
    let floor = *site.floor();
    let leave_one_out = rfid::leave_one_out(&survey, &options.locate);
    let delta_m = rfid::derive_delta_m(&leave_one_out, &survey, floor.width_m, floor.length_m);
    let placements = localization::placements(
        &options.table2_positions,
        &options.table2_orientations_deg,
        seed,
    );
    let today = site.on_day(rfid_cases::QUERY_DAY);
    let queries = localization::rfid_queries(&today, &placements, seed);
    Table2Inputs {
        site: today,
        survey,
        leave_one_out,
        delta_m,
        placements,
        queries,
    }
}

/// How many samples of each kind a seed's detector was trained on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SampleCounts {
    pub frontal: usize,
    pub side: usize,
    pub negatives: usize,
}

/// A seed's trained detector, with what it was trained on and how long rendering took.
pub struct SeedDetector {
    pub trained: recipe::TrainedObjectDetector,
    pub counts: SampleCounts,
    pub samples_seconds: f64,
}

/// Renders the seed's training samples and trains its detector with the one recipe.
pub fn train_detector(options: &EvalOptions) -> Result<SeedDetector, EvalError> {
    let stage = Instant::now();
    tracing::info!(
        frontal = options.samples.frontal,
        side = options.samples.side,
        negatives = options.samples.negatives,
        "eval: rendering training samples"
    );
    let sets = samples::generate(
        &options.scene,
        &options.samples,
        stream_seed(options.seed, STREAM_SAMPLES, 0),
    )?;
    let samples_seconds = stage.elapsed().as_secs_f64();
    tracing::info!("eval: training the frontal and side detectors");
    let params = HogParams::with_window(options.samples.window.0, options.samples.window.1);
    let mut trained = recipe::train_object_detector(
        &recipe::image_refs(&sets.frontal),
        &recipe::image_refs(&sets.side),
        &recipe::image_refs(&sets.negatives),
        &params,
        &options.training,
    )?;
    trained.detector.options.pyramid = options.pyramid;
    Ok(SeedDetector {
        trained,
        counts: SampleCounts {
            frontal: sets.frontal.len(),
            side: sets.side.len(),
            negatives: sets.negatives.len(),
        },
        samples_seconds,
    })
}

/// Runs the evaluation and writes report.md, report.json and the figures into `out_dir`
/// (created if missing).
pub fn run(options: &EvalOptions, out_dir: &Path) -> Result<Report, EvalError> {
    options.validate()?;
    let started = Instant::now();
    let mut stages = StageSeconds::default();
    let seed = options.seed;

    // Table I.
    let stage = Instant::now();
    tracing::info!(seed, "eval: Table I case studies");
    let studies = rfid_cases::paper_case_studies();
    let case_data = rfid_cases::all_case_data(
        &studies,
        seed,
        &options.table1_positions,
        options.table1_windows,
    );
    let table1: Vec<CaseResult> = case_data
        .iter()
        .map(|data| rfid_cases::case_result(data, &options.locate))
        .collect();
    stages.table1 = stage.elapsed().as_secs_f64();

    let Table2Inputs {
        site: today,
        survey,
        leave_one_out,
        delta_m,
        placements,
        queries,
    } = table2_inputs(options);

    // The detector.
    let stage = Instant::now();
    let SeedDetector {
        trained,
        counts,
        samples_seconds,
    } = train_detector(options)?;
    stages.samples = samples_seconds;
    let calibration = calibration::validate_hit_threshold(
        &localization::Table2Setup {
            scene: &options.scene,
            site: &today,
            survey: &survey,
            locate: &options.locate,
            delta_m,
            detector: &trained.detector,
            window_aspect: options.samples.window_aspect(),
        },
        &calibration::CalibrationPlan {
            frames: options.calibration_frames,
            x_range_m: CALIBRATION_X_RANGE_M,
            y_range_m: CALIBRATION_Y_RANGE_M,
        },
        seed,
    )?;
    stages.training = stage.elapsed().as_secs_f64() - samples_seconds;
    let training = TrainingSummary {
        frontal_samples: counts.frontal,
        back_samples: (options.samples.frontal as f64 * options.samples.back_share).round()
            as usize,
        side_samples: counts.side,
        negative_samples: counts.negatives,
        part_negative_samples: trained.part_negatives,
        frontal: (&trained.frontal).into(),
        side: (&trained.side).into(),
        mirrored: true,
        held_out: trained.held_out,
        platt: trained.detector.calibration,
        calibration,
    };

    // Table II.
    let stage = Instant::now();
    tracing::info!(frames = placements.len(), "eval: Table II frames");
    let setup = localization::Table2Setup {
        scene: &options.scene,
        site: &today,
        survey: &survey,
        locate: &options.locate,
        delta_m,
        detector: &trained.detector,
        window_aspect: options.samples.window_aspect(),
    };
    let (records, example) = localization::run_frames(&setup, &placements, &queries, RENDER_BATCH)?;
    stages.table2 = stage.elapsed().as_secs_f64();

    let error_scale = rfid::error_scale(&leave_one_out, crate::fusion::tracker::ERROR_COVERAGE);
    let table2 = summary::table2(&records, delta_m, error_scale);
    let ros1_rules = summary::ros1_rules(&records);
    let weighting = rfid_cases::compare_variants(&options.locate, &case_data[0], &survey, &queries);
    let targets = report::targets(&table2, &weighting);
    let mut report = Report {
        seed,
        protocol: Protocol {
            table1_positions: options.table1_positions.clone(),
            table1_windows: options.table1_windows,
            table2_positions: options.table2_positions.clone(),
            table2_orientations_deg: options.table2_orientations_deg.clone(),
            locate: options.locate,
            query_window_ms: rfid_cases::QUERY_WINDOW_MS,
            survey_day: 0,
            query_day: rfid_cases::QUERY_DAY,
            window_aspect: options.samples.window_aspect(),
            iou_threshold: metrics::IOU_TRUE_POSITIVE,
        },
        table1,
        table2,
        ros1_rules,
        weighting,
        training,
        targets,
        example_frame: example.as_ref().map(|e| e.index),
        frames: records,
        stage_seconds: stages,
        files: Vec::new(),
    };
    report.stage_seconds.total = started.elapsed().as_secs_f64();
    let figures = report::Figures {
        site: &today,
        example: example.as_ref(),
        case_errors: case_data
            .iter()
            .map(|data| {
                data.errors(&options.locate)
                    .into_iter()
                    .flatten()
                    .collect::<Vec<_>>()
            })
            .collect(),
        camera_xy: (options.scene.camera_eye.x, options.scene.camera_eye.y),
        detector: &trained.detector,
    };
    report::write(out_dir, &mut report, &figures)?;
    tracing::info!(
        seconds = report.stage_seconds.total,
        dir = %out_dir.display(),
        "eval: report written"
    );
    Ok(report)
}
