//! `tagsight eval --seeds`: the experiments on many seeds (each its own room, see
//! `SceneConfig::for_seed`), a row per seed and the aggregate per method in ISO/IEC 18305's
//! terms: CEP (circular error probable, the median horizontal error) and CE95 (its 95th
//! percentile), over every reported frame of the seeds pooled.
//!
//! Seeds 1-10 are for development, 11-30 are held out: a change is judged on the held-out
//! aggregate, which the report gives on its own.

use std::fmt::Write as _;
use std::ops::RangeInclusive;
use std::path::Path;
use std::str::FromStr;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use super::metrics::DetectionCounts;
use super::summary::MissCount;
use super::{EvalError, EvalOptions, Report};
use crate::stats::{mean, median, percentile_linear, rmse};

/// Seeds a change may be developed on.
pub const DEVELOPMENT_SEEDS: RangeInclusive<u64> = 1..=10;
/// Seeds only ever reported.
pub const HELD_OUT_SEEDS: RangeInclusive<u64> = 11..=30;

/// ISO/IEC 18305's circular error percentiles.
const CEP_PERCENT: f64 = 50.0;
const CE95_PERCENT: f64 = 95.0;

/// Most seeds one list may name: a typo such as `1-100000` should fail, not run for days.
pub const MAX_SEEDS: usize = 1000;

/// Which use a seed is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    Development,
    HeldOut,
    Other,
}

impl Split {
    pub fn of(seed: u64) -> Self {
        if DEVELOPMENT_SEEDS.contains(&seed) {
            Split::Development
        } else if HELD_OUT_SEEDS.contains(&seed) {
            Split::HeldOut
        } else {
            Split::Other
        }
    }

    fn label(self) -> &'static str {
        match self {
            Split::Development => "development",
            Split::HeldOut => "held out",
            Split::Other => "other",
        }
    }
}

/// A list of seeds as the command line spells it: `1-30`, `11,12,20-25`. Ascending, without
/// repeats.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SeedList(pub Vec<u64>);

impl FromStr for SeedList {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        parse_seed_list(text).map(SeedList)
    }
}

/// Parses comma-separated seeds and inclusive ranges `a-b` (a <= b).
pub fn parse_seed_list(text: &str) -> Result<Vec<u64>, String> {
    let number = |s: &str| {
        s.trim()
            .parse::<u64>()
            .map_err(|_| format!("{s:?} is not a seed (a whole number)"))
    };
    let mut seeds = Vec::new();
    for item in text.split(',') {
        let item = item.trim();
        if item.is_empty() {
            return Err(format!("empty item in seed list {text:?}"));
        }
        let (first, last) = match item.split_once('-') {
            Some((a, b)) => (number(a)?, number(b)?),
            None => {
                let n = number(item)?;
                (n, n)
            }
        };
        if first > last {
            return Err(format!("range {item:?} runs backwards"));
        }
        if last - first >= MAX_SEEDS as u64 || seeds.len() + (last - first) as usize >= MAX_SEEDS {
            return Err(format!(
                "seed list {text:?} names more than {MAX_SEEDS} seeds"
            ));
        }
        seeds.extend(first..=last);
    }
    seeds.sort_unstable();
    seeds.dedup();
    Ok(seeds)
}

/// One method on one seed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeRow {
    pub rmse_m: Option<f64>,
    pub cep_m: Option<f64>,
    pub ce95_m: Option<f64>,
    /// Percent, over the seed's frames.
    pub precision: Option<f64>,
    pub recall: Option<f64>,
    pub counts: DetectionCounts,
    /// Errors of the positions reported, metres (pooled into the aggregate's CEP and CE95).
    #[serde(skip)]
    pub errors: Vec<f64>,
}

impl ModeRow {
    pub fn new(errors: Vec<f64>, counts: DetectionCounts) -> Self {
        let (cep_m, ce95_m) = circular_errors(&errors);
        Self {
            rmse_m: (!errors.is_empty()).then(|| rmse(&errors)),
            cep_m,
            ce95_m,
            precision: counts.precision_percent(),
            recall: counts.recall_percent(),
            counts,
            errors,
        }
    }
}

/// CEP and CE95 of `errors` (linear interpolation between order statistics).
pub fn circular_errors(errors: &[f64]) -> (Option<f64>, Option<f64>) {
    if errors.is_empty() {
        return (None, None);
    }
    let mut sorted = errors.to_vec();
    sorted.sort_by(f64::total_cmp);
    (
        Some(percentile_linear(&sorted, CEP_PERCENT)),
        Some(percentile_linear(&sorted, CE95_PERCENT)),
    )
}

/// One seed's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedRow {
    pub seed: u64,
    pub split: Split,
    pub rfid: ModeRow,
    pub rgb: ModeRow,
    pub fused: ModeRow,
    /// Fused RMSE above RFID-only RMSE on this seed.
    pub fused_worse_than_rfid: bool,
    /// Median fused time per frame, milliseconds (single-threaded, but with other seeds running
    /// beside it when the seeds run in parallel).
    pub fused_time_median_ms: f64,
    /// Frames the fused pipeline missed, by the stage that lost them.
    pub fused_miss_causes: Vec<MissCount>,
    pub seconds: f64,
}

impl SeedRow {
    pub fn from_report(report: &Report) -> Self {
        Self::from_frames(
            report.seed,
            &report.frames,
            &report.table2,
            report.stage_seconds.total,
        )
    }

    /// The row of a seed whose frames were run (and summed up in `table2`) in `seconds`.
    pub fn from_frames(
        seed: u64,
        frames: &[super::FrameRecord],
        table2: &super::summary::Table2,
        seconds: f64,
    ) -> Self {
        let rfid = frames.iter().filter_map(|r| r.rfid.map(|e| e.error_m));
        let found = |mode: fn(&super::FrameRecord) -> &super::records::ModeRecord| {
            frames
                .iter()
                .filter_map(|r| mode(r).found.map(|f| f.estimate.error_m))
                .collect::<Vec<_>>()
        };
        Self::new(
            seed,
            ModeRow::new(rfid.collect(), table2.rfid.counts),
            ModeRow::new(found(|r| &r.rgb), table2.rgb.counts),
            ModeRow::new(found(|r| &r.fused), table2.fused.counts),
            table2.fused.time_median_ms,
            table2.fused_details.miss_causes.clone(),
            seconds,
        )
    }

    pub fn new(
        seed: u64,
        rfid: ModeRow,
        rgb: ModeRow,
        fused: ModeRow,
        fused_time_median_ms: f64,
        fused_miss_causes: Vec<MissCount>,
        seconds: f64,
    ) -> Self {
        let fused_worse_than_rfid = match (fused.rmse_m, rfid.rmse_m) {
            (Some(f), Some(r)) => f > r,
            _ => false,
        };
        Self {
            seed,
            split: Split::of(seed),
            rfid,
            rgb,
            fused,
            fused_worse_than_rfid,
            fused_time_median_ms,
            fused_miss_causes,
            seconds,
        }
    }
}

/// One method over a set of seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeAggregate {
    /// Mean, median and worst of the per-seed RMSEs (seeds with no reported position left out).
    pub rmse_mean_m: Option<f64>,
    pub rmse_median_m: Option<f64>,
    pub rmse_worst_m: Option<f64>,
    pub worst_seed: Option<u64>,
    /// Over every reported frame of the seeds pooled.
    pub cep_m: Option<f64>,
    pub ce95_m: Option<f64>,
    /// Percent, over every frame of the seeds pooled.
    pub precision: Option<f64>,
    pub recall: Option<f64>,
    pub counts: DetectionCounts,
}

impl ModeAggregate {
    pub fn of<'a>(rows: impl IntoIterator<Item = (u64, &'a ModeRow)>) -> Self {
        let mut per_seed: Vec<(u64, f64)> = Vec::new();
        let mut pooled: Vec<f64> = Vec::new();
        let mut counts = DetectionCounts::default();
        for (seed, row) in rows {
            if let Some(r) = row.rmse_m {
                per_seed.push((seed, r));
            }
            pooled.extend_from_slice(&row.errors);
            counts.true_positives += row.counts.true_positives;
            counts.false_positives += row.counts.false_positives;
            counts.false_negatives += row.counts.false_negatives;
        }
        let rmses: Vec<f64> = per_seed.iter().map(|&(_, r)| r).collect();
        let worst = per_seed.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1));
        let (cep_m, ce95_m) = circular_errors(&pooled);
        Self {
            rmse_mean_m: (!rmses.is_empty()).then(|| mean(&rmses)),
            rmse_median_m: (!rmses.is_empty()).then(|| median(&rmses)),
            rmse_worst_m: worst.map(|w| w.1),
            worst_seed: worst.map(|w| w.0),
            cep_m,
            ce95_m,
            precision: counts.precision_percent(),
            recall: counts.recall_percent(),
            counts,
        }
    }
}

/// Every method over a set of seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Aggregate {
    pub seeds: Vec<u64>,
    pub rfid: ModeAggregate,
    pub rgb: ModeAggregate,
    pub fused: ModeAggregate,
    /// Seeds where fused RMSE is above RFID-only RMSE.
    pub fused_worse_than_rfid: Vec<u64>,
    /// Median over the seeds of their median fused time per frame, milliseconds.
    pub fused_time_median_ms: f64,
}

impl Aggregate {
    /// `None` for no rows.
    pub fn of(rows: &[&SeedRow]) -> Option<Self> {
        if rows.is_empty() {
            return None;
        }
        let times: Vec<f64> = rows.iter().map(|r| r.fused_time_median_ms).collect();
        Some(Self {
            seeds: rows.iter().map(|r| r.seed).collect(),
            rfid: ModeAggregate::of(rows.iter().map(|r| (r.seed, &r.rfid))),
            rgb: ModeAggregate::of(rows.iter().map(|r| (r.seed, &r.rgb))),
            fused: ModeAggregate::of(rows.iter().map(|r| (r.seed, &r.fused))),
            fused_worse_than_rfid: rows
                .iter()
                .filter(|r| r.fused_worse_than_rfid)
                .map(|r| r.seed)
                .collect(),
            fused_time_median_ms: median(&times),
        })
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedsReport {
    pub rows: Vec<SeedRow>,
    pub held_out: Option<Aggregate>,
    pub development: Option<Aggregate>,
    pub all: Option<Aggregate>,
    pub seconds: f64,
    /// Seeds run at once.
    pub parallel: usize,
}

impl SeedsReport {
    pub fn new(rows: Vec<SeedRow>, seconds: f64, parallel: usize) -> Self {
        let of = |split: Option<Split>| {
            let chosen: Vec<&SeedRow> = rows
                .iter()
                .filter(|r| split.is_none_or(|s| r.split == s))
                .collect();
            Aggregate::of(&chosen)
        };
        Self {
            held_out: of(Some(Split::HeldOut)),
            development: of(Some(Split::Development)),
            all: of(None),
            rows,
            seconds,
            parallel,
        }
    }
}

/// Runs `options(seed)` for every seed, each seed's full report in `out_dir/seed-N/`, as many
/// seeds at once as rayon's pool has threads (the available parallelism), and writes
/// seeds.md, seeds.csv and seeds.json into `out_dir`.
pub fn run_seeds(
    seeds: &[u64],
    options: impl Fn(u64) -> EvalOptions + Sync,
    out_dir: &Path,
) -> Result<SeedsReport, EvalError> {
    if seeds.is_empty() {
        return Err(EvalError::Options("no seeds to run".into()));
    }
    let started = Instant::now();
    let rows = seeds
        .par_iter()
        .map(|&seed| {
            let report = super::run(&options(seed), &out_dir.join(format!("seed-{seed}")))
                .map_err(|e| EvalError::Seed {
                    seed,
                    source: Box::new(e),
                })?;
            Ok(SeedRow::from_report(&report))
        })
        .collect::<Result<Vec<_>, EvalError>>()?;
    let parallel = rayon::current_num_threads().min(seeds.len());
    let report = SeedsReport::new(rows, started.elapsed().as_secs_f64(), parallel);
    write(out_dir, &report)?;
    Ok(report)
}

fn write(out_dir: &Path, report: &SeedsReport) -> Result<(), EvalError> {
    let save = |name: &str, text: &str| {
        let path = out_dir.join(name);
        std::fs::write(&path, text).map_err(|source| EvalError::Write { path, source })
    };
    save("seeds.md", &markdown(report))?;
    save("seeds.csv", &csv(report))?;
    save("seeds.json", &serde_json::to_string_pretty(report)?)?;
    Ok(())
}

fn metres(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.3}"))
}

fn percent(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.1}%"))
}

/// The report as markdown: the aggregates (held out first), then a row per seed.
pub fn markdown(report: &SeedsReport) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# tagsight eval over {} seeds\n", report.rows.len());
    let _ = writeln!(
        md,
        "Seeds {}-{} are for development, {}-{} are held out (a change is judged on the held-out \
         aggregate). CEP and CE95 (ISO/IEC 18305) are the 50th and 95th percentiles of the \
         horizontal error over every reported frame of the seeds pooled; precision and recall are \
         over all frames. {:.0} s, {} seeds at a time.\n",
        DEVELOPMENT_SEEDS.start(),
        DEVELOPMENT_SEEDS.end(),
        HELD_OUT_SEEDS.start(),
        HELD_OUT_SEEDS.end(),
        report.seconds,
        report.parallel,
    );
    for (title, aggregate) in [
        ("Held out", &report.held_out),
        ("Development", &report.development),
        ("All seeds", &report.all),
    ] {
        let Some(a) = aggregate else { continue };
        let _ = writeln!(md, "## {title} ({} seeds)\n", a.seeds.len());
        let _ = writeln!(
            md,
            "| method | mean RMSE | median RMSE | worst RMSE (seed) | CEP | CE95 | precision | recall |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
        for (name, m) in [
            ("RFID only", &a.rfid),
            ("RGB only", &a.rgb),
            ("fused", &a.fused),
        ] {
            let worst = match (m.rmse_worst_m, m.worst_seed) {
                (Some(w), Some(s)) => format!("{w:.3} ({s})"),
                _ => "-".into(),
            };
            let _ = writeln!(
                md,
                "| {name} | {} | {} | {worst} | {} | {} | {} | {} |",
                metres(m.rmse_mean_m),
                metres(m.rmse_median_m),
                metres(m.cep_m),
                metres(m.ce95_m),
                percent(m.precision),
                percent(m.recall),
            );
        }
        let worse = if a.fused_worse_than_rfid.is_empty() {
            "none".to_owned()
        } else {
            format!("{:?}", a.fused_worse_than_rfid)
        };
        let _ = writeln!(
            md,
            "\nFused worse than RFID only on seeds: {worse}. Median fused time per frame: {:.2} ms.\n",
            a.fused_time_median_ms
        );
    }
    let _ = writeln!(md, "## Per seed (metres)\n");
    let _ = writeln!(
        md,
        "| seed | split | RFID RMSE | RFID CEP | RFID CE95 | RGB RMSE | RGB precision | RGB recall \
         | fused RMSE | fused CEP | fused CE95 | fused precision | fused recall | fused missed by |"
    );
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in &report.rows {
        let causes: Vec<String> = r
            .fused_miss_causes
            .iter()
            .map(|m| format!("{:?} {}", m.cause, m.frames))
            .collect();
        let flag = if r.fused_worse_than_rfid {
            " **(worse than RFID)**"
        } else {
            ""
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {}{flag} | {} | {} | {} | {} | {} |",
            r.seed,
            r.split.label(),
            metres(r.rfid.rmse_m),
            metres(r.rfid.cep_m),
            metres(r.rfid.ce95_m),
            metres(r.rgb.rmse_m),
            percent(r.rgb.precision),
            percent(r.rgb.recall),
            metres(r.fused.rmse_m),
            metres(r.fused.cep_m),
            metres(r.fused.ce95_m),
            percent(r.fused.precision),
            percent(r.fused.recall),
            if causes.is_empty() {
                "-".into()
            } else {
                causes.join(", ")
            },
        );
    }
    md
}

/// A row per seed; empty cells where a method reported nothing.
pub fn csv(report: &SeedsReport) -> String {
    let mut out = String::from("seed,split");
    for mode in ["rfid", "rgb", "fused"] {
        for column in ["rmse_m", "cep_m", "ce95_m", "precision", "recall"] {
            let _ = write!(out, ",{mode}_{column}");
        }
    }
    out.push_str(",fused_worse_than_rfid,fused_time_median_ms,seconds\n");
    let cell = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6}"));
    for r in &report.rows {
        let _ = write!(out, "{},{}", r.seed, r.split.label());
        for m in [&r.rfid, &r.rgb, &r.fused] {
            for v in [m.rmse_m, m.cep_m, m.ce95_m, m.precision, m.recall] {
                let _ = write!(out, ",{}", cell(v));
            }
        }
        let _ = writeln!(
            out,
            ",{},{:.3},{:.1}",
            r.fused_worse_than_rfid, r.fused_time_median_ms, r.seconds
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_lists_parse_ranges_and_items() {
        assert_eq!(parse_seed_list("1-3").unwrap(), vec![1, 2, 3]);
        assert_eq!(
            parse_seed_list("11,12,20-25").unwrap(),
            vec![11, 12, 20, 21, 22, 23, 24, 25]
        );
        assert_eq!(parse_seed_list(" 5 , 2-3,3").unwrap(), vec![2, 3, 5]);
        assert_eq!(parse_seed_list("7").unwrap(), vec![7]);
        assert_eq!("1-30".parse::<SeedList>().unwrap().0.len(), 30);
        for bad in ["", "1,,2", "a", "3-1", "1-", "-2", "1-2-3", "1.5", "0-5000"] {
            assert!(parse_seed_list(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn splits_mark_development_and_held_out() {
        assert_eq!(Split::of(1), Split::Development);
        assert_eq!(Split::of(10), Split::Development);
        assert_eq!(Split::of(11), Split::HeldOut);
        assert_eq!(Split::of(30), Split::HeldOut);
        assert_eq!(Split::of(31), Split::Other);
        assert_eq!(Split::of(0), Split::Other);
    }

    fn counts(tp: usize, fp: usize, fneg: usize) -> DetectionCounts {
        DetectionCounts {
            true_positives: tp,
            false_positives: fp,
            false_negatives: fneg,
        }
    }

    fn row(seed: u64, rfid: Vec<f64>, fused: Vec<f64>, fused_counts: DetectionCounts) -> SeedRow {
        let n = rfid.len();
        SeedRow::new(
            seed,
            ModeRow::new(rfid, counts(n, 0, 0)),
            ModeRow::new(Vec::new(), counts(0, 0, 4)),
            ModeRow::new(fused, fused_counts),
            seed as f64,
            Vec::new(),
            1.0,
        )
    }

    #[test]
    fn cep_and_ce95_interpolate_between_order_statistics() {
        let errors: Vec<f64> = (0..=20).map(f64::from).collect();
        assert_eq!(circular_errors(&errors), (Some(10.0), Some(19.0)));
        let (cep, ce95) = circular_errors(&[4.0, 1.0]);
        assert_eq!(cep, Some(2.5));
        assert!((ce95.unwrap() - 3.85).abs() < 1e-12);
        assert_eq!(circular_errors(&[]), (None, None));
    }

    #[test]
    fn aggregate_mean_median_worst_and_pooled_percentiles() {
        let rows = [
            row(11, vec![1.0, 1.0], vec![0.3, 0.4], counts(2, 0, 0)),
            row(12, vec![2.0, 2.0], vec![3.0, 4.0], counts(1, 1, 2)),
            row(13, vec![1.0, 1.0], vec![0.0, 0.0], counts(2, 0, 0)),
        ];
        let refs: Vec<&SeedRow> = rows.iter().collect();
        let a = Aggregate::of(&refs).unwrap();
        assert_eq!(a.seeds, vec![11, 12, 13]);
        // Per-seed RMSEs: sqrt((0.09 + 0.16) / 2), sqrt(12.5), 0.
        let r11 = (0.125f64).sqrt();
        let r12 = (12.5f64).sqrt();
        assert!((a.fused.rmse_mean_m.unwrap() - (r11 + r12) / 3.0).abs() < 1e-12);
        assert!((a.fused.rmse_median_m.unwrap() - r11).abs() < 1e-12);
        assert_eq!(a.fused.rmse_worst_m, Some(r12));
        assert_eq!(a.fused.worst_seed, Some(12));
        // Pooled errors 0, 0, 0.3, 0.4, 3, 4: median 0.35, p95 at rank 4.75 -> 3.75.
        assert!((a.fused.cep_m.unwrap() - 0.35).abs() < 1e-12);
        assert!((a.fused.ce95_m.unwrap() - 3.75).abs() < 1e-12);
        // Precision and recall over all frames: 5 TP, 1 FP, 2 FN.
        assert_eq!(a.fused.counts, counts(5, 1, 2));
        assert!((a.fused.precision.unwrap() - 500.0 / 6.0).abs() < 1e-9);
        assert!((a.fused.recall.unwrap() - 500.0 / 7.0).abs() < 1e-9);
        // Seed 12's fused (3.54 m) is worse than its RFID (2 m); the others are not.
        assert_eq!(a.fused_worse_than_rfid, vec![12]);
        assert_eq!(a.rfid.rmse_worst_m, Some(2.0));
        // A method that reported nothing has no RMSE, percentiles or precision.
        assert_eq!(a.rgb.rmse_mean_m, None);
        assert_eq!(a.rgb.cep_m, None);
        assert_eq!(a.rgb.precision, None);
        assert_eq!(a.rgb.recall, Some(0.0));
        assert_eq!(a.fused_time_median_ms, 12.0);
    }

    #[test]
    fn report_splits_rows_and_writes_every_seed() {
        let rows = vec![
            row(3, vec![1.0], vec![0.1], counts(1, 0, 0)),
            row(11, vec![1.0], vec![0.2], counts(1, 0, 0)),
            row(40, vec![1.0], vec![0.3], counts(1, 0, 0)),
        ];
        let report = SeedsReport::new(rows, 2.0, 2);
        assert_eq!(report.held_out.as_ref().unwrap().seeds, vec![11]);
        assert_eq!(report.development.as_ref().unwrap().seeds, vec![3]);
        assert_eq!(report.all.as_ref().unwrap().seeds, vec![3, 11, 40]);
        let md = markdown(&report);
        assert!(md.contains("| 11 | held out |") && md.contains("| 3 | development |"));
        let csv = csv(&report);
        assert_eq!(csv.lines().count(), 4);
        assert!(
            csv.lines()
                .nth(2)
                .unwrap()
                .starts_with("11,held out,1.000000")
        );
        assert!(SeedsReport::new(Vec::new(), 0.0, 1).all.is_none());
    }
}
