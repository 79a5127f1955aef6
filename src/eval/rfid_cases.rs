//! RFID-only localization on the simulated site: the paper's four case studies (Table I), the
//! surveys and live queries that Table II's RFID fixes come from, and the WKNN modes side by
//! side.
//!
//! Queries go the service's way: the simulated reads of one second are pushed into
//! `rfid::ReadingWindows`, the per-reader window means are located with `rfid::locate`, and an
//! object with several tags gets the mean of its tags' fixes (`rfid::mean_fix`). Surveys are
//! taken on day 0 and queries on day 1, so the room has drifted a little in between.

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::Serialize;

use super::metrics::ErrorStats;
use super::paper::{self, PaperCase};
use crate::rfid::{
    self, Fix, LocateParams, MissingReaders, ReadingWindows, ReferencePoint, Survey, Weighting,
};
use crate::sim::site::{SURVEY_DWELL_MS, mean_rssi_per_reader};
use crate::sim::{ReaderLayout, SimSite};
use crate::stats::rmse;

/// The locate window of the service's default site (a new site's `window_ms` is 1000), which
/// is the paper's one second of reads.
pub const QUERY_WINDOW_MS: i64 = 1000;

/// The day the queries are made; the survey is day 0.
pub const QUERY_DAY: u32 = 1;

/// The paper's fill value for an unheard reader (section IV.B: "we set a default value RSSI to
/// -90dB").
pub const PAPER_DEFAULT_RSSI_DBM: f64 = -90.0;

/// The matching of every RFID fix in the evaluation: K = 4 with inverse-distance weights (the
/// service's defaults), and an unheard reader read as -90 dBm, as the paper did and as a site
/// set to `missing: fill` with the API's default `default_rssi_dbm` does. The library's default
/// penalty mode asks for two shared readers, which on a two-antenna site leaves every tag that
/// one antenna misses unlocated (the variants table shows how many).
pub fn eval_locate_params() -> LocateParams {
    LocateParams {
        k: 4,
        weighting: Weighting::Idw,
        missing: MissingReaders::Fill {
            rssi_dbm: PAPER_DEFAULT_RSSI_DBM,
        },
    }
}

/// Which way a tag on the object faces.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TagFacing {
    /// Towards reader `reader` (an index into the site's readers), turned `turn_deg`
    /// counter-clockwise from it.
    Reader { reader: usize, turn_deg: f64 },
    /// A fixed world yaw, counter-clockwise from +x.
    Yaw { deg: f64 },
}

impl TagFacing {
    /// The tag's yaw at floor point (x, y) of `site`.
    pub fn orientation_deg(&self, site: &SimSite, x: f64, y: f64) -> f64 {
        match *self {
            TagFacing::Reader { reader, turn_deg } => {
                let [rx, ry, _] = site.readers()[reader].antenna.position_m;
                (ry - y).atan2(rx - x).to_degrees() + turn_deg
            }
            TagFacing::Yaw { deg } => deg,
        }
    }
}

/// One of the paper's case studies (section IV.B).
#[derive(Debug, Clone, PartialEq)]
pub struct CaseStudy {
    pub case: usize,
    pub title: &'static str,
    pub layout: ReaderLayout,
    /// One survey per tag, taken with the tag facing this way.
    pub tags: Vec<TagFacing>,
    pub paper: PaperCase,
}

/// The four case studies as the paper describes them.
pub fn paper_case_studies() -> Vec<CaseStudy> {
    let facing = |reader| TagFacing::Reader {
        reader,
        turn_deg: 0.0,
    };
    vec![
        CaseStudy {
            case: 1,
            title: "one tag, towards antenna 1",
            layout: ReaderLayout::Paper,
            tags: vec![facing(0)],
            paper: paper::TABLE1[0],
        },
        CaseStudy {
            case: 2,
            title: "one tag, at 45 degrees",
            layout: ReaderLayout::Paper,
            tags: vec![TagFacing::Reader {
                reader: 0,
                turn_deg: 45.0,
            }],
            paper: paper::TABLE1[1],
        },
        CaseStudy {
            case: 3,
            title: "two tags, one towards each antenna",
            layout: ReaderLayout::Paper,
            tags: vec![facing(0), facing(1)],
            paper: paper::TABLE1[2],
        },
        CaseStudy {
            case: 4,
            title: "two opposite antennas, a tag towards each",
            layout: ReaderLayout::Opposite,
            tags: vec![facing(0), facing(1)],
            paper: paper::TABLE1[3],
        },
    ]
}

/// Table I's test positions: 18 cell centres of the 0.4 m survey grid, 6 along x by 3 along y,
/// so no test point is a reference point.
pub fn table1_positions() -> Vec<(f64, f64)> {
    let xs = [0.6, 1.4, 2.2, 3.0, 3.8, 4.6];
    let ys = [0.6, 1.4, 2.2];
    ys.iter()
        .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
        .collect()
}

/// The reference survey of one tag setup: the tag held `dwell_ms` at every grid point of the
/// site's plan, facing as given; each reader's reads averaged (NaN = not heard).
pub fn grid_survey(site: &SimSite, facing: TagFacing, rng: &mut Pcg64Mcg) -> Survey {
    let names = site.readers().iter().map(|r| r.name.clone()).collect();
    let mut survey = Survey::new(names);
    for (index, (x, y)) in site.survey_points().into_iter().enumerate() {
        let tag = site.tag_at(x, y, facing.orientation_deg(site, x, y));
        let reads = site.reads(&tag, index as i64 * SURVEY_DWELL_MS, SURVEY_DWELL_MS, rng);
        push_point(&mut survey, index as i64, x, y, &reads);
    }
    survey
}

/// All of the site plan's orientation surveys in one survey, as the paper matched its four
/// (section IV.B) and as a site keeps them (one survey per tag orientation at each position).
pub fn orientation_surveys(site: &SimSite, rng: &mut Pcg64Mcg) -> Survey {
    let names = site.readers().iter().map(|r| r.name.clone()).collect();
    let mut survey = Survey::new(names);
    for (index, fingerprint) in site.surveys(rng).into_iter().enumerate() {
        let rssi_dbm = fingerprint
            .rssi_dbm
            .iter()
            .map(|m| m.map_or(f32::NAN, |v| v as f32))
            .collect();
        survey
            .push(ReferencePoint {
                id: index as i64,
                x: fingerprint.x,
                y: fingerprint.y,
                z: fingerprint.z,
                rssi_dbm,
            })
            .expect("one finite value or NaN per reader");
    }
    survey
}

fn push_point(survey: &mut Survey, id: i64, x: f64, y: f64, reads: &[crate::sim::SimRead]) {
    let (means, _) = mean_rssi_per_reader(reads, survey.readers().len());
    let rssi_dbm = means
        .iter()
        .map(|m| m.map_or(f32::NAN, |v| v as f32))
        .collect();
    survey
        .push(ReferencePoint {
            id,
            x,
            y,
            z: 0.0,
            rssi_dbm,
        })
        .expect("one finite value or NaN per reader");
}

/// One live query of an object: where it truly was, and per tag the window's mean RSSI vector
/// (`None` when no reader heard the tag).
#[derive(Debug, Clone, PartialEq)]
pub struct RssiQuery {
    pub x: f64,
    pub y: f64,
    pub rssi_dbm: Vec<Option<Vec<f32>>>,
}

/// Live reads through a reading window, one query after another on a common clock; each query
/// starts a window later than the last one's end, so windows never mix.
pub struct LiveReads {
    windows: ReadingWindows,
    clock_ms: i64,
}

impl Default for LiveReads {
    fn default() -> Self {
        Self {
            windows: ReadingWindows::new(QUERY_WINDOW_MS),
            clock_ms: 0,
        }
    }
}

impl LiveReads {
    /// One second of reads of the object's tags (each facing as given) standing at (x, y).
    pub fn query(
        &mut self,
        site: &SimSite,
        x: f64,
        y: f64,
        facings: &[f64],
        rng: &mut Pcg64Mcg,
    ) -> RssiQuery {
        let tags: Vec<_> = facings.iter().map(|&deg| site.tag_at(x, y, deg)).collect();
        let reads = site.reads_of_tags(&tags, self.clock_ms, QUERY_WINDOW_MS, rng);
        self.clock_ms += 2 * QUERY_WINDOW_MS;
        for read in &reads {
            self.windows.push(
                &tag_epc(read.tag),
                read.read.reader,
                read.read.rssi_dbm,
                read.read.timestamp_ms,
            );
        }
        let n_readers = site.readers().len();
        let rssi_dbm = (0..tags.len())
            .map(|tag| {
                let heard = reads.iter().any(|r| r.tag == tag);
                heard
                    .then(|| self.windows.mean_rssi(&tag_epc(tag), n_readers))
                    .flatten()
                    .map(|(rssi, _)| rssi)
            })
            .collect();
        RssiQuery { x, y, rssi_dbm }
    }
}

fn tag_epc(tag: usize) -> String {
    format!("E200-SIM-{tag:04}")
}

/// The object's fix: each heard tag located against its own survey, then averaged. `None` when
/// no tag could be located (unheard, or too few shared readers).
pub fn locate_query(surveys: &[&Survey], query: &RssiQuery, params: &LocateParams) -> Option<Fix> {
    let fixes: Vec<Fix> = query
        .rssi_dbm
        .iter()
        .zip(surveys)
        .filter_map(|(rssi, survey)| rfid::locate(survey, rssi.as_ref()?, params).ok())
        .collect();
    rfid::mean_fix(&fixes)
}

/// Horizontal distance between a fix and the query's truth.
pub fn fix_error_m(fix: &Fix, query: &RssiQuery) -> f64 {
    (fix.x - query.x).hypot(fix.y - query.y)
}

/// A case study's surveys and queries, kept to be located again with other parameters.
#[derive(Debug, Clone)]
pub struct CaseData {
    pub study: CaseStudy,
    pub surveys: Vec<Survey>,
    pub queries: Vec<RssiQuery>,
    /// Queries per position, consecutive in `queries`.
    pub windows_per_position: usize,
}

impl CaseData {
    pub fn errors(&self, params: &LocateParams) -> Vec<Option<f64>> {
        let surveys: Vec<&Survey> = self.surveys.iter().collect();
        self.queries
            .iter()
            .map(|q| locate_query(&surveys, q, params).map(|fix| fix_error_m(&fix, q)))
            .collect()
    }
}

/// Surveys and queries of one case study on the room of `seed`.
pub fn case_data(
    study: &CaseStudy,
    seed: u64,
    positions: &[(f64, f64)],
    windows_per_position: usize,
) -> CaseData {
    let site = SimSite::with_layout(study.layout, seed);
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ ((study.case as u64) << 32));
    let surveys = study
        .tags
        .iter()
        .map(|&facing| grid_survey(&site, facing, &mut rng))
        .collect();
    let today = site.on_day(QUERY_DAY);
    let mut live = LiveReads::default();
    let mut queries = Vec::with_capacity(positions.len() * windows_per_position);
    for &(x, y) in positions {
        let facings: Vec<f64> = study
            .tags
            .iter()
            .map(|facing| facing.orientation_deg(&site, x, y))
            .collect();
        for _ in 0..windows_per_position {
            queries.push(live.query(&today, x, y, &facings, &mut rng));
        }
    }
    CaseData {
        study: study.clone(),
        surveys,
        queries,
        windows_per_position,
    }
}

/// A test position's error over its queries.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PositionError {
    pub x: f64,
    pub y: f64,
    /// RMSE over the position's located queries; `None` if none was located.
    pub rmse_m: Option<f64>,
    pub located: usize,
    pub queries: usize,
}

/// One row of Table I.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseResult {
    pub case: usize,
    pub title: String,
    pub layout: String,
    pub tags: usize,
    pub paper: PaperCase,
    /// Over positions, of each position's RMSE: the paper's "error range" and "average".
    pub position_rmse: Option<ErrorStats>,
    /// Over all located queries.
    pub query_errors: Option<ErrorStats>,
    pub unlocated: usize,
    pub positions: Vec<PositionError>,
}

/// Table I's row of a case, located with `params`.
pub fn case_result(data: &CaseData, params: &LocateParams) -> CaseResult {
    let errors = data.errors(params);
    let per = data.windows_per_position.max(1);
    let positions: Vec<PositionError> = data
        .queries
        .chunks(per)
        .zip(errors.chunks(per))
        .map(|(queries, errors)| {
            let located: Vec<f64> = errors.iter().flatten().copied().collect();
            PositionError {
                x: queries[0].x,
                y: queries[0].y,
                rmse_m: (!located.is_empty()).then(|| rmse(&located)),
                located: located.len(),
                queries: queries.len(),
            }
        })
        .collect();
    let position_rmse: Vec<f64> = positions.iter().filter_map(|p| p.rmse_m).collect();
    let located: Vec<f64> = errors.iter().flatten().copied().collect();
    CaseResult {
        case: data.study.case,
        title: data.study.title.to_owned(),
        layout: layout_name(data.study.layout).to_owned(),
        tags: data.study.tags.len(),
        paper: data.study.paper,
        position_rmse: ErrorStats::of(&position_rmse),
        query_errors: ErrorStats::of(&located),
        unlocated: errors.len() - located.len(),
        positions,
    }
}

pub fn layout_name(layout: ReaderLayout) -> &'static str {
    match layout {
        ReaderLayout::Paper => "paper (two antennas on one long side)",
        ReaderLayout::Opposite => "opposite (one antenna on each short side)",
        ReaderLayout::FourSides => "four sides",
    }
}

/// Every case study's data, in parallel (each case has its own rng: the order does not matter).
pub fn all_case_data(
    studies: &[CaseStudy],
    seed: u64,
    positions: &[(f64, f64)],
    windows_per_position: usize,
) -> Vec<CaseData> {
    studies
        .par_iter()
        .map(|study| case_data(study, seed, positions, windows_per_position))
        .collect()
}

/// The matching variants compared side by side: the three weightings, each with the
/// library's default missing-reader penalty (two shared readers required), the penalty with
/// one shared reader, and the paper's -90 dBm fill.
pub fn locate_variants(base: &LocateParams) -> Vec<LocateParams> {
    let missing_modes = [
        MissingReaders::default(),
        MissingReaders::Penalty {
            penalty_db: rfid::DEFAULT_PENALTY_DB,
            min_shared: 1,
        },
        MissingReaders::Fill {
            rssi_dbm: PAPER_DEFAULT_RSSI_DBM,
        },
    ];
    let mut out = Vec::new();
    for missing in missing_modes {
        for weighting in [Weighting::Idw, Weighting::Uniform, Weighting::Paper] {
            out.push(LocateParams {
                weighting,
                missing,
                ..*base
            });
        }
    }
    out
}

pub fn missing_name(missing: &MissingReaders) -> String {
    match *missing {
        MissingReaders::Penalty {
            penalty_db,
            min_shared,
        } => format!("penalty {penalty_db} dB, >= {min_shared} shared"),
        MissingReaders::Fill { rssi_dbm } => format!("fill {rssi_dbm} dBm"),
    }
}

/// One matching variant's accuracy on the same data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantResult {
    pub weighting: Weighting,
    pub missing: String,
    pub k: usize,
    /// tagsight's default matching.
    pub default: bool,
    /// The paper's Algorithm 1 as printed (its weights, -90 dBm fill).
    pub paper_as_printed: bool,
    /// Table I case 1 queries.
    pub case1: Option<ErrorStats>,
    pub case1_unlocated: usize,
    /// Table II's RFID queries (four orientation surveys).
    pub table2: Option<ErrorStats>,
    pub table2_unlocated: usize,
    /// Leave-one-out over Table II's survey.
    pub leave_one_out: Option<ErrorStats>,
}

/// Every variant of `locate_variants(default)` over case 1 and Table II's queries.
pub fn compare_variants(
    default: &LocateParams,
    case1: &CaseData,
    table2_survey: &Survey,
    table2_queries: &[RssiQuery],
) -> Vec<VariantResult> {
    locate_variants(default)
        .par_iter()
        .map(|params| {
            let case1_errors = case1.errors(params);
            let table2_errors: Vec<Option<f64>> = table2_queries
                .iter()
                .map(|q| locate_query(&[table2_survey], q, params).map(|f| fix_error_m(&f, q)))
                .collect();
            let located =
                |errors: &[Option<f64>]| errors.iter().flatten().copied().collect::<Vec<_>>();
            let loo = rfid::leave_one_out(table2_survey, params);
            let loo_errors: Vec<f64> = loo.points.iter().map(|p| p.error_m).collect();
            VariantResult {
                weighting: params.weighting,
                missing: missing_name(&params.missing),
                k: params.k,
                default: params == default,
                paper_as_printed: params.weighting == Weighting::Paper
                    && params.missing
                        == (MissingReaders::Fill {
                            rssi_dbm: PAPER_DEFAULT_RSSI_DBM,
                        }),
                case1: ErrorStats::of(&located(&case1_errors)),
                case1_unlocated: case1_errors.iter().filter(|e| e.is_none()).count(),
                table2: ErrorStats::of(&located(&table2_errors)),
                table2_unlocated: table2_errors.iter().filter(|e| e.is_none()).count(),
                leave_one_out: ErrorStats::of(&loo_errors),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn facing_a_reader_points_the_tag_at_it() {
        // Paper layout: antenna 1 at (1.2, -0.2). From (1.2, 1.0) it is straight down -y: 270
        // (or -90) degrees; from (2.4, -0.2) it is along -x: 180 degrees.
        let site = SimSite::paper(1);
        let facing = TagFacing::Reader {
            reader: 0,
            turn_deg: 0.0,
        };
        assert!((facing.orientation_deg(&site, 1.2, 1.0) + 90.0).abs() < 1e-9);
        assert!((facing.orientation_deg(&site, 2.4, -0.2) - 180.0).abs() < 1e-9);
        let turned = TagFacing::Reader {
            reader: 0,
            turn_deg: 45.0,
        };
        assert!((turned.orientation_deg(&site, 1.2, 1.0) + 45.0).abs() < 1e-9);
    }

    #[test]
    fn live_windows_do_not_mix_queries() {
        // Two queries at far-apart points: the second's vector is that point's, not a blend.
        let site = SimSite::paper(3);
        let mut rng = Pcg64Mcg::seed_from_u64(4);
        let mut live = LiveReads::default();
        let near = live.query(&site, 1.2, 0.2, &[270.0], &mut rng);
        let far = live.query(&site, 4.6, 2.2, &[270.0], &mut rng);
        let (near, far) = (
            near.rssi_dbm[0].clone().unwrap(),
            far.rssi_dbm[0].clone().unwrap(),
        );
        // Antenna 1 is 0.4 m from the first point and about 4 m from the second: there it is
        // far weaker or unheard (NaN); a window mixing the two would keep the near reads.
        assert!(
            far[0].is_nan() || near[0] > far[0] + 10.0,
            "{near:?} vs {far:?}"
        );
    }

    #[test]
    fn table1_positions_are_18_cell_centres() {
        let positions = table1_positions();
        assert_eq!(positions.len(), paper::TABLE1_POSITIONS);
        for (x, y) in positions {
            // Cell centres of a 0.4 m grid sit 0.2 m off a multiple of 0.4.
            assert!(((x - 0.2) / 0.4 - ((x - 0.2) / 0.4).round()).abs() < 1e-9);
            assert!(((y - 0.2) / 0.4 - ((y - 0.2) / 0.4).round()).abs() < 1e-9);
        }
    }
}
