//! A simulated RFID site: the floor, its reader antennas, the room's fixed shadowing and the
//! survey plan, answering "which reads would the readers report for this tag in this window".
//!
//! The room is fixed by the seed: every call sees the same shadowing field, so a survey and
//! later queries agree up to per-read noise and the drift of the chosen day. Per-read
//! randomness (noise, read timing) comes from the caller's rng.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use thiserror::Error;

use super::rssi::{AntennaPose, PropagationModel, ShadowingField, TagPose, norm};

/// The paper's floor: 4.8 m x 2.4 m (section IV.A). x runs along the 4.8 m side.
pub const PAPER_FLOOR_WIDTH_M: f64 = 4.8;
pub const PAPER_FLOOR_LENGTH_M: f64 = 2.4;

/// "Each is mounted on a frame of height 1.0m" (paper, section IV.A).
pub const PAPER_ANTENNA_HEIGHT_M: f64 = 1.0;

/// Reference points on a 0.4 m grid (paper, section III.C.1).
pub const PAPER_GRID_STEP_M: f64 = 0.4;

/// The tag is held still for one second at each reference point (paper, section III.C.1).
pub const SURVEY_DWELL_MS: i64 = 1000;

/// Four surveys, one per tag orientation (paper, section IV.B).
pub const PAPER_ORIENTATIONS_DEG: [f64; 4] = [0.0, 90.0, 180.0, 270.0];

/// Assumed: the tag sits about mid-height on an object standing on the floor (the paper's
/// guitar); the paper does not give it.
pub const TAG_HEIGHT_M: f64 = 0.5;

/// Assumed: the antenna frames stand just outside the floor's edge; the paper does not give
/// their positions.
pub const ANTENNA_SETBACK_M: f64 = 0.2;

/// Reads per second per reader; real readers do roughly 50-130 (READERS.md).
pub const READ_RATE_PER_S: f64 = 100.0;

/// A tag whose mean RSSI is more than this many noise sigmas below the sensitivity never
/// answers, so it takes no share of a reader's read rate.
const VISIBILITY_MARGIN_SIGMAS: f64 = 2.0;

/// Sub-seed purposes, so that each random field has its own stream.
const STREAM_SHADOWING: u64 = 1;
const STREAM_DRIFT: u64 = 2;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum SiteError {
    #[error("floor must have a positive finite size, got {width_m} m x {length_m} m")]
    BadFloor { width_m: f64, length_m: f64 },
    #[error("a site needs at least one reader")]
    NoReaders,
    #[error("reader {name}: position must be finite and boresight a nonzero finite vector")]
    BadAntennaPose { name: String },
    #[error("reader {name}: read rate must be positive and finite, got {read_rate_per_s} reads/s")]
    BadReadRate { name: String, read_rate_per_s: f64 },
    #[error("survey grid step must be positive and finite, got {grid_step_m} m")]
    BadGridStep { grid_step_m: f64 },
    #[error("survey dwell must be positive, got {dwell_ms} ms")]
    BadDwell { dwell_ms: i64 },
    #[error("survey tag height must be finite, got {tag_height_m} m")]
    BadTagHeight { tag_height_m: f64 },
}

/// The surveyed rectangle, from the world origin at one corner (DESIGN section 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floor {
    pub width_m: f64,
    pub length_m: f64,
}

impl Floor {
    pub fn paper() -> Self {
        Self {
            width_m: PAPER_FLOOR_WIDTH_M,
            length_m: PAPER_FLOOR_LENGTH_M,
        }
    }

    pub fn centre_m(&self, height_m: f64) -> [f64; 3] {
        [self.width_m / 2.0, self.length_m / 2.0, height_m]
    }
}

/// One reader antenna; each has its own propagation and read rate.
#[derive(Debug, Clone, PartialEq)]
pub struct SimReader {
    pub name: String,
    pub antenna: AntennaPose,
    pub read_rate_per_s: f64,
}

/// Where antennas stand.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReaderLayout {
    /// Assumed reading of the paper's section IV.B: both antennas on one long side (y = 0), at
    /// a quarter and three quarters of its length, so the corners of the far side are the worst
    /// covered, as the paper reports. Two antennas in a line see no mirror ambiguity inside the
    /// floor (the mirror image of a point lies behind them).
    Paper,
    /// The paper's case 4: two antennas facing each other across the short sides.
    Opposite,
    /// The paper's suggestion: one antenna at the middle of each side.
    FourSides,
}

impl ReaderLayout {
    /// Antennas on frames at the paper's 1.0 m, set back from their side and aimed straight
    /// across the floor, at its middle line at tag height (the usual mounting, square to the
    /// side).
    pub fn readers(self, floor: &Floor, tag_height_m: f64) -> Vec<SimReader> {
        let (w, l) = (floor.width_m, floor.length_m);
        let s = ANTENNA_SETBACK_M;
        // (antenna x, y; aim x, y)
        let on_near_long = |x: f64| ([x, -s], [x, l / 2.0]);
        let on_far_long = |x: f64| ([x, l + s], [x, l / 2.0]);
        let on_near_short = |y: f64| ([-s, y], [w / 2.0, y]);
        let on_far_short = |y: f64| ([w + s, y], [w / 2.0, y]);
        let spots = match self {
            ReaderLayout::Paper => vec![on_near_long(w / 4.0), on_near_long(3.0 * w / 4.0)],
            ReaderLayout::Opposite => vec![on_near_short(l / 2.0), on_far_short(l / 2.0)],
            ReaderLayout::FourSides => vec![
                on_near_short(l / 2.0),
                on_near_long(w / 2.0),
                on_far_short(l / 2.0),
                on_far_long(w / 2.0),
            ],
        };
        spots
            .into_iter()
            .enumerate()
            .map(|(index, ([x, y], [aim_x, aim_y]))| SimReader {
                name: format!("antenna-{}", index + 1),
                antenna: AntennaPose::aimed_at(
                    [x, y, PAPER_ANTENNA_HEIGHT_M],
                    [aim_x, aim_y, tag_height_m],
                ),
                read_rate_per_s: READ_RATE_PER_S,
            })
            .collect()
    }
}

/// How a survey is taken: a grid over the floor including its edges, the tag at a fixed height,
/// held for `dwell_ms` at each point, once per orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyPlan {
    pub grid_step_m: f64,
    pub tag_height_m: f64,
    pub dwell_ms: i64,
    pub orientations_deg: Vec<f64>,
}

impl Default for SurveyPlan {
    fn default() -> Self {
        Self {
            grid_step_m: PAPER_GRID_STEP_M,
            tag_height_m: TAG_HEIGHT_M,
            dwell_ms: SURVEY_DWELL_MS,
            orientations_deg: PAPER_ORIENTATIONS_DEG.to_vec(),
        }
    }
}

/// One read as a reader reports it: whole-dB RSSI and a millisecond timestamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimRead {
    pub reader: usize,
    pub rssi_dbm: f64,
    pub timestamp_ms: i64,
}

/// A read of one of several tags; `tag` indexes the slice given to `reads_of_tags`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimTagRead {
    pub tag: usize,
    pub read: SimRead,
}

/// A reference point as a survey stores it. `z` is the floor (0, the paper's convention: the
/// point is where the object stands); the tag itself was at the plan's tag height.
/// `rssi_dbm[i]` is the mean of reader i's reads, `None` when it heard nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct SimFingerprint {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub survey: String,
    pub rssi_dbm: Vec<Option<f64>>,
    pub samples: Vec<u32>,
}

/// A simulated room. Fields are private: the random fields are drawn from the parameters at
/// construction, so changing a parameter means building a new site.
#[derive(Debug, Clone)]
pub struct SimSite {
    floor: Floor,
    readers: Vec<SimReader>,
    model: PropagationModel,
    survey_plan: SurveyPlan,
    seed: u64,
    day: u32,
    shadowing: Vec<ShadowingField>,
    drift: Vec<ShadowingField>,
}

impl SimSite {
    /// The paper's site: its floor, two antennas (`ReaderLayout::Paper`), the default
    /// propagation and survey plan, on day 0.
    pub fn paper(seed: u64) -> Self {
        Self::with_layout(ReaderLayout::Paper, seed)
    }

    /// The paper's floor, model and survey plan with another antenna layout.
    pub fn with_layout(layout: ReaderLayout, seed: u64) -> Self {
        let floor = Floor::paper();
        let survey_plan = SurveyPlan::default();
        let readers = layout.readers(&floor, survey_plan.tag_height_m);
        Self::build(
            floor,
            readers,
            PropagationModel::default(),
            survey_plan,
            seed,
        )
    }

    /// Any floor, readers, model and plan, checked.
    pub fn with_readers(
        floor: Floor,
        readers: Vec<SimReader>,
        model: PropagationModel,
        survey_plan: SurveyPlan,
        seed: u64,
    ) -> Result<Self, SiteError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(floor.width_m) || !positive(floor.length_m) {
            return Err(SiteError::BadFloor {
                width_m: floor.width_m,
                length_m: floor.length_m,
            });
        }
        if readers.is_empty() {
            return Err(SiteError::NoReaders);
        }
        for reader in &readers {
            let AntennaPose {
                position_m,
                boresight,
            } = reader.antenna;
            let finite = position_m.iter().chain(&boresight).all(|v| v.is_finite());
            if !finite || norm(boresight) == 0.0 {
                return Err(SiteError::BadAntennaPose {
                    name: reader.name.clone(),
                });
            }
            if !positive(reader.read_rate_per_s) {
                return Err(SiteError::BadReadRate {
                    name: reader.name.clone(),
                    read_rate_per_s: reader.read_rate_per_s,
                });
            }
        }
        if !positive(survey_plan.grid_step_m) {
            return Err(SiteError::BadGridStep {
                grid_step_m: survey_plan.grid_step_m,
            });
        }
        if survey_plan.dwell_ms <= 0 {
            return Err(SiteError::BadDwell {
                dwell_ms: survey_plan.dwell_ms,
            });
        }
        if !survey_plan.tag_height_m.is_finite() {
            return Err(SiteError::BadTagHeight {
                tag_height_m: survey_plan.tag_height_m,
            });
        }
        Ok(Self::build(floor, readers, model, survey_plan, seed))
    }

    fn build(
        floor: Floor,
        readers: Vec<SimReader>,
        model: PropagationModel,
        survey_plan: SurveyPlan,
        seed: u64,
    ) -> Self {
        let shadowing = (0..readers.len())
            .map(|index| {
                let mut rng = stream_rng(seed, STREAM_SHADOWING, index as u64);
                ShadowingField::new(
                    model.shadowing_sigma_db,
                    model.shadowing_correlation_m,
                    &mut rng,
                )
            })
            .collect();
        let mut site = Self {
            floor,
            readers,
            model,
            survey_plan,
            seed,
            day: 0,
            shadowing,
            drift: Vec::new(),
        };
        site.drift = site.drift_fields(0);
        site
    }

    fn drift_fields(&self, day: u32) -> Vec<ShadowingField> {
        (0..self.readers.len())
            .map(|index| {
                let mut rng = stream_rng(
                    self.seed,
                    STREAM_DRIFT,
                    (u64::from(day) << 32) | index as u64,
                );
                ShadowingField::new(
                    self.model.drift_sigma_db,
                    self.model.shadowing_correlation_m,
                    &mut rng,
                )
            })
            .collect()
    }

    /// The same room on another day: same shadowing, that day's drift.
    pub fn on_day(&self, day: u32) -> Self {
        Self {
            day,
            drift: self.drift_fields(day),
            ..self.clone()
        }
    }

    pub fn floor(&self) -> &Floor {
        &self.floor
    }

    pub fn readers(&self) -> &[SimReader] {
        &self.readers
    }

    pub fn model(&self) -> &PropagationModel {
        &self.model
    }

    pub fn survey_plan(&self) -> &SurveyPlan {
        &self.survey_plan
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    pub fn day(&self) -> u32 {
        self.day
    }

    /// A tag at floor point (x, y), at the survey's tag height.
    pub fn tag_at(&self, x: f64, y: f64, orientation_deg: f64) -> TagPose {
        TagPose {
            x,
            y,
            z: self.survey_plan.tag_height_m,
            orientation_deg,
        }
    }

    /// Mean RSSI of `reader` for `tag` today, before per-read noise, saturation and
    /// sensitivity.
    ///
    /// # Panics
    /// If `reader` is not an index into `readers()`.
    pub fn mean_rssi_dbm(&self, reader: usize, tag: &TagPose) -> f64 {
        let position = tag.position_m();
        self.model
            .geometric_rssi_dbm(&self.readers[reader].antenna, tag)
            + self.shadowing[reader].at_db(position)
            + self.drift[reader].at_db(position)
    }

    /// What the readers report for one still tag in `[t0_ms, t0_ms + duration_ms)`, by time.
    pub fn reads(
        &self,
        tag: &TagPose,
        t0_ms: i64,
        duration_ms: i64,
        rng: &mut impl Rng,
    ) -> Vec<SimRead> {
        self.reads_of_tags(std::slice::from_ref(tag), t0_ms, duration_ms, rng)
            .into_iter()
            .map(|tag_read| tag_read.read)
            .collect()
    }

    /// What the readers report for several still tags, by time. Each reader reads at its rate,
    /// its slots going round-robin to the tags it can see; a slot whose read falls below the
    /// sensitivity is lost.
    pub fn reads_of_tags(
        &self,
        tags: &[TagPose],
        t0_ms: i64,
        duration_ms: i64,
        rng: &mut impl Rng,
    ) -> Vec<SimTagRead> {
        let visibility_dbm =
            self.model.sensitivity_dbm - VISIBILITY_MARGIN_SIGMAS * self.model.read_noise_sigma_db;
        let mut out = Vec::new();
        for (reader_index, reader) in self.readers.iter().enumerate() {
            let visible: Vec<(usize, f64)> = tags
                .iter()
                .enumerate()
                .map(|(tag_index, tag)| (tag_index, self.mean_rssi_dbm(reader_index, tag)))
                .filter(|(_, mean_dbm)| *mean_dbm >= visibility_dbm)
                .collect();
            if visible.is_empty() {
                continue;
            }
            let period_ms = 1000.0 / reader.read_rate_per_s;
            let phase_ms = rng.gen_range(0.0..period_ms);
            for slot in 0usize.. {
                let offset_ms = phase_ms + slot as f64 * period_ms;
                if offset_ms >= duration_ms as f64 {
                    break;
                }
                let (tag_index, mean_dbm) = visible[slot % visible.len()];
                if let Some(rssi_dbm) = self.model.read_dbm(mean_dbm, rng) {
                    out.push(SimTagRead {
                        tag: tag_index,
                        read: SimRead {
                            reader: reader_index,
                            rssi_dbm,
                            timestamp_ms: t0_ms + offset_ms.floor() as i64,
                        },
                    });
                }
            }
        }
        out.sort_by_key(|tag_read| tag_read.read.timestamp_ms);
        out
    }

    /// The survey's reference points, row by row from the origin, edges included.
    pub fn survey_points(&self) -> Vec<(f64, f64)> {
        let step = self.survey_plan.grid_step_m;
        // The tolerance keeps an edge that is a whole number of steps away despite rounding.
        let columns = (self.floor.width_m / step + 1e-9).floor() as usize + 1;
        let rows = (self.floor.length_m / step + 1e-9).floor() as usize + 1;
        (0..rows)
            .flat_map(|row| {
                (0..columns).map(move |column| {
                    (round_mm(column as f64 * step), round_mm(row as f64 * step))
                })
            })
            .collect()
    }

    /// One survey: at each reference point the tag is held `dwell_ms` with the given
    /// orientation, and each reader's reads are averaged. The points are visited one after
    /// another from t = 0.
    pub fn survey(&self, orientation_deg: f64, rng: &mut impl Rng) -> Vec<SimFingerprint> {
        let dwell_ms = self.survey_plan.dwell_ms;
        let name = survey_name(orientation_deg);
        self.survey_points()
            .into_iter()
            .enumerate()
            .map(|(index, (x, y))| {
                let tag = self.tag_at(x, y, orientation_deg);
                let reads = self.reads(&tag, index as i64 * dwell_ms, dwell_ms, rng);
                let (rssi_dbm, samples) = mean_rssi_per_reader(&reads, self.readers.len());
                SimFingerprint {
                    x,
                    y,
                    z: 0.0,
                    survey: name.clone(),
                    rssi_dbm,
                    samples,
                }
            })
            .collect()
    }

    /// Every survey of the plan, one per orientation, in the plan's order.
    pub fn surveys(&self, rng: &mut impl Rng) -> Vec<SimFingerprint> {
        self.survey_plan
            .orientations_deg
            .iter()
            .flat_map(|&orientation_deg| self.survey(orientation_deg, rng))
            .collect()
    }
}

/// The survey name for an orientation, e.g. "orientation-90".
pub fn survey_name(orientation_deg: f64) -> String {
    format!("orientation-{orientation_deg}")
}

/// Per reader: the mean RSSI of its reads (`None` if it has none) and the number of reads.
/// Reads naming a reader at or beyond `reader_count` are ignored.
pub fn mean_rssi_per_reader(
    reads: &[SimRead],
    reader_count: usize,
) -> (Vec<Option<f64>>, Vec<u32>) {
    let mut sums = vec![0.0; reader_count];
    let mut counts = vec![0u32; reader_count];
    for read in reads.iter().filter(|read| read.reader < reader_count) {
        sums[read.reader] += read.rssi_dbm;
        counts[read.reader] += 1;
    }
    let means = sums
        .iter()
        .zip(&counts)
        .map(|(sum, &count)| (count > 0).then(|| sum / f64::from(count)))
        .collect();
    (means, counts)
}

fn round_mm(value_m: f64) -> f64 {
    (value_m * 1000.0).round() / 1000.0
}

/// An rng for one purpose of one site, independent of the others (splitmix64 finaliser).
fn stream_rng(seed: u64, purpose: u64, index: u64) -> Pcg64Mcg {
    let mixed = splitmix64(splitmix64(seed ^ splitmix64(purpose)) ^ index);
    Pcg64Mcg::seed_from_u64(mixed)
}

fn splitmix64(value: u64) -> u64 {
    let mut z = value.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::rssi::{PatchPattern, SENSITIVITY_DBM, TagPattern};

    fn rng(seed: u64) -> Pcg64Mcg {
        Pcg64Mcg::seed_from_u64(seed)
    }

    /// One antenna at the origin looking along +x at tag height, in a big quiet room.
    fn single_reader_site(model: PropagationModel, read_rate_per_s: f64) -> SimSite {
        let readers = vec![SimReader {
            name: "a".into(),
            antenna: AntennaPose {
                position_m: [0.0, 0.0, 0.5],
                boresight: [1.0, 0.0, 0.0],
            },
            read_rate_per_s,
        }];
        SimSite::with_readers(
            Floor {
                width_m: 10.0,
                length_m: 10.0,
            },
            readers,
            model,
            SurveyPlan::default(),
            1,
        )
        .expect("valid site")
    }

    fn quiet_model() -> PropagationModel {
        PropagationModel {
            shadowing_sigma_db: 0.0,
            drift_sigma_db: 0.0,
            read_noise_sigma_db: 0.0,
            ..PropagationModel::default()
        }
    }

    #[test]
    fn paper_grid_has_13_by_7_points_on_0_4_m() {
        // 4.8 / 0.4 + 1 = 13 columns, 2.4 / 0.4 + 1 = 7 rows (hand computation).
        let points = SimSite::paper(1).survey_points();
        assert_eq!(points.len(), 91);
        assert_eq!(points[0], (0.0, 0.0));
        assert_eq!(points[1], (0.4, 0.0));
        assert_eq!(points[12], (4.8, 0.0));
        assert_eq!(points[90], (4.8, 2.4));
    }

    #[test]
    fn layouts_place_antennas_on_frames_aimed_at_the_floor() {
        let cases = [
            (ReaderLayout::Paper, 2),
            (ReaderLayout::Opposite, 2),
            (ReaderLayout::FourSides, 4),
        ];
        for (layout, count) in cases {
            let site = SimSite::with_layout(layout, 1);
            assert_eq!(site.readers().len(), count, "{layout:?}");
            for reader in site.readers() {
                assert_eq!(reader.antenna.position_m[2], PAPER_ANTENNA_HEIGHT_M);
                // Square to its side: the boresight is along x or along y, tilted down to the
                // tag height at the middle line.
                let [bx, by, bz] = reader.antenna.boresight;
                assert!(
                    bx == 0.0 || by == 0.0,
                    "{layout:?} {}: {:?}",
                    reader.name,
                    reader.antenna
                );
                assert!(bz < 0.0);
            }
        }
        // Paper: at a quarter and three quarters of the y = 0 side.
        let paper = SimSite::paper(1);
        let expected = [
            [1.2, -ANTENNA_SETBACK_M, 1.0],
            [3.6, -ANTENNA_SETBACK_M, 1.0],
        ];
        for (reader, expected) in paper.readers().iter().zip(expected) {
            let error = norm(super::super::rssi::sub(reader.antenna.position_m, expected));
            assert!(
                error < 1e-12,
                "{} at {:?}",
                reader.name,
                reader.antenna.position_m
            );
        }
        let opposite = SimSite::with_layout(ReaderLayout::Opposite, 1);
        assert_eq!(
            opposite.readers()[0].antenna.position_m[0],
            -ANTENNA_SETBACK_M
        );
        assert_eq!(
            opposite.readers()[1].antenna.position_m[0],
            PAPER_FLOOR_WIDTH_M + ANTENNA_SETBACK_M
        );
    }

    #[test]
    fn same_seed_same_reads_and_surveys() {
        let tag = TagPose {
            x: 1.0,
            y: 1.2,
            z: 0.5,
            orientation_deg: 45.0,
        };
        let a = SimSite::paper(42);
        let b = SimSite::paper(42);
        assert_eq!(
            a.reads(&tag, 0, 1000, &mut rng(9)),
            b.reads(&tag, 0, 1000, &mut rng(9))
        );
        assert_eq!(a.survey(90.0, &mut rng(3)), b.survey(90.0, &mut rng(3)));
        // Another seed is another room.
        let c = SimSite::paper(43);
        assert_ne!(a.mean_rssi_dbm(0, &tag), c.mean_rssi_dbm(0, &tag));
    }

    #[test]
    fn the_room_is_the_same_between_calls_and_drifts_a_little_between_days() {
        let site = SimSite::paper(5);
        let tag = site.tag_at(2.0, 1.0, 0.0);
        let first = site.mean_rssi_dbm(1, &tag);
        let _ = site.survey(0.0, &mut rng(1));
        assert_eq!(site.mean_rssi_dbm(1, &tag), first);
        assert_eq!(site.on_day(0).mean_rssi_dbm(1, &tag), first);

        // Day-to-day differences over the grid: a couple of dB at most, about
        // sqrt(2) * DRIFT_SIGMA_DB rms.
        let next_day = site.on_day(1);
        let diffs: Vec<f64> = site
            .survey_points()
            .iter()
            .flat_map(|&(x, y)| {
                let tag = site.tag_at(x, y, 0.0);
                (0..2).map(move |r| (r, tag))
            })
            .map(|(r, tag)| next_day.mean_rssi_dbm(r, &tag) - site.mean_rssi_dbm(r, &tag))
            .collect();
        let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
        assert!(rms > 0.3 && rms < 3.0, "day drift rms {rms} dB");
    }

    #[test]
    fn shadowing_is_correlated_over_short_distances() {
        // Over 50 rooms: mean squared change of the mean RSSI (geometry removed) over 0.1 m is
        // far smaller than over 3 m. Gaussian kernel, L = 0.75 m: 2 sigma^2 (1 - rho) gives
        // 0.22 dB^2 at 0.1 m and 24.5 dB^2 at 3 m for sigma = 3.5 dB.
        let (mut near, mut far) = (0.0, 0.0);
        for seed in 0..50 {
            let site = SimSite::paper(seed);
            let shadow = |x: f64| {
                let tag = site.tag_at(x, 1.2, 0.0);
                site.mean_rssi_dbm(0, &tag)
                    - site
                        .model()
                        .geometric_rssi_dbm(&site.readers()[0].antenna, &tag)
            };
            near += (shadow(1.0) - shadow(1.1)).powi(2);
            far += (shadow(1.0) - shadow(4.0)).powi(2);
        }
        near /= 50.0;
        far /= 50.0;
        assert!(near < 1.5, "near {near} dB^2");
        assert!(far > 10.0, "far {far} dB^2");
    }

    #[test]
    fn rssi_decreases_with_distance_on_average() {
        // Tags on the boresight of the paper's antenna 1, facing it, averaged over 40 rooms.
        // Geometry alone drops 34 log10(t2 / t1) dB between steps: 10.2, 6.0, 4.2, 3.3 dB.
        let along_boresight = |site: &SimSite, t_m: f64| {
            let antenna = site.readers()[0].antenna;
            let unit = norm(antenna.boresight);
            let p = std::array::from_fn::<f64, 3, _>(|i| {
                antenna.position_m[i] + t_m * antenna.boresight[i] / unit
            });
            TagPose {
                x: p[0],
                y: p[1],
                z: p[2],
                orientation_deg: 270.0,
            }
        };
        let distances_m = [0.5, 1.0, 1.5, 2.0, 2.5];
        let mut means = vec![0.0; distances_m.len()];
        for seed in 0..40 {
            let site = SimSite::paper(seed);
            for (mean, t_m) in means.iter_mut().zip(distances_m) {
                *mean += site.mean_rssi_dbm(0, &along_boresight(&site, t_m)) / 40.0;
            }
        }
        assert!(means.windows(2).all(|w| w[0] > w[1] + 1.0), "{means:?}");

        // Reads too: expected -40 - 34 log10 0.5 = -29.8 dBm against -53.5 dBm at 2.5 m.
        let site = SimSite::paper(3);
        let mean_read = |t_m: f64| {
            let reads = site.reads(&along_boresight(&site, t_m), 0, 5000, &mut rng(2));
            let (means, _) = mean_rssi_per_reader(&reads, 2);
            means[0].expect("antenna 1 hears a tag on its boresight")
        };
        assert!(mean_read(0.5) > mean_read(2.5) + 10.0);
    }

    #[test]
    fn reads_are_quantised_to_whole_db() {
        let site = SimSite::paper(8);
        let reads = site.reads(&site.tag_at(2.0, 1.0, 0.0), 0, 2000, &mut rng(6));
        assert!(!reads.is_empty());
        assert!(reads.iter().all(|r| r.rssi_dbm == r.rssi_dbm.round()));
    }

    #[test]
    fn sensitivity_cuts_reads() {
        // Noise off: a tag whose mean is just above the sensitivity is always heard, just below
        // never. With antenna gains 0 on boresight, RSSI = -40 - 34 log10 d; -80 dBm at
        // d = 10^(40/34) = 15.01 m.
        let site = single_reader_site(quiet_model(), 100.0);
        let at = |x: f64| {
            site.reads(
                &TagPose {
                    x,
                    y: 0.0,
                    z: 0.5,
                    orientation_deg: 180.0,
                },
                0,
                1000,
                &mut rng(1),
            )
        };
        assert_eq!(at(14.5).len(), 100);
        assert!(at(15.5).is_empty());
        assert!(at(14.5).iter().all(|r| r.rssi_dbm >= SENSITIVITY_DBM));

        // With the sensitivity raised to -50 dBm, a tag at -40 - 34 log10 3 = -56.2 dBm is lost.
        let deaf = single_reader_site(
            PropagationModel {
                sensitivity_dbm: -50.0,
                ..quiet_model()
            },
            100.0,
        );
        let tag = TagPose {
            x: 3.0,
            y: 0.0,
            z: 0.5,
            orientation_deg: 180.0,
        };
        assert!(deaf.reads(&tag, 0, 1000, &mut rng(1)).is_empty());
        assert_eq!(site.reads(&tag, 0, 1000, &mut rng(1)).len(), 100);
    }

    #[test]
    fn orientation_changes_rssi_as_the_dipole_pattern_says() {
        // Quiet room, no body loss: facing 180 - beta, the dipole is at 90 - beta to the
        // direction of the antenna (along -x), round-trip gain 40 log10 cos beta.
        let model = PropagationModel {
            tag: TagPattern {
                body_back_loss_db: 0.0,
                ..TagPattern::default()
            },
            antenna: PatchPattern::default(),
            ..quiet_model()
        };
        let site = single_reader_site(model, 100.0);
        let rssi = |orientation_deg: f64| {
            let reads = site.reads(
                &TagPose {
                    x: 2.0,
                    y: 0.0,
                    z: 0.5,
                    orientation_deg,
                },
                0,
                1000,
                &mut rng(1),
            );
            let (means, _) = mean_rssi_per_reader(&reads, 1);
            means[0]
        };
        // Broadside at 2 m: -40 - 34 log10 2 = -50.24 -> -50 dBm.
        assert_eq!(rssi(180.0), Some(-50.0));
        // beta = 60: -50.24 - 12.04 = -62.28 -> -62 dBm.
        assert_eq!(rssi(120.0), Some(-62.0));
        // Dipole end-on: 2 x -10 dB floor: -70.24 -> -70 dBm.
        assert_eq!(rssi(90.0), Some(-70.0));
    }

    #[test]
    fn read_rate_is_respected_and_shared_by_visible_tags() {
        let site = single_reader_site(quiet_model(), 80.0);
        let near = TagPose {
            x: 1.0,
            y: 0.0,
            z: 0.5,
            orientation_deg: 180.0,
        };
        let near_too = TagPose {
            x: 1.5,
            y: 0.0,
            z: 0.5,
            orientation_deg: 180.0,
        };
        let unseen = TagPose {
            x: 30.0,
            y: 0.0,
            z: 0.5,
            orientation_deg: 180.0,
        };

        // 80 reads/s over 10 s.
        assert_eq!(site.reads(&near, 0, 10_000, &mut rng(1)).len(), 800);
        // Two visible tags share the 800 slots.
        let both = site.reads_of_tags(&[near, near_too], 0, 10_000, &mut rng(1));
        assert_eq!(both.len(), 800);
        assert_eq!(both.iter().filter(|r| r.tag == 0).count(), 400);
        // A tag no reader can see takes no share.
        let with_unseen = site.reads_of_tags(&[near, unseen], 0, 10_000, &mut rng(1));
        assert_eq!(with_unseen.len(), 800);
        assert!(with_unseen.iter().all(|r| r.tag == 0));

        // Timestamps lie in the window and come in order.
        let reads = site.reads(&near, 5_000, 1_000, &mut rng(2));
        assert!(
            reads
                .iter()
                .all(|r| (5_000..6_000).contains(&r.timestamp_ms))
        );
        assert!(
            reads
                .windows(2)
                .all(|w| w[0].timestamp_ms <= w[1].timestamp_ms)
        );
        // Reads of the paper's two readers are merged in time order.
        let paper = SimSite::paper(1);
        let merged = paper.reads(&paper.tag_at(2.4, 1.2, 225.0), 0, 1000, &mut rng(3));
        assert!(
            merged
                .windows(2)
                .all(|w| w[0].timestamp_ms <= w[1].timestamp_ms)
        );
        assert!(merged.iter().any(|r| r.reader == 0) && merged.iter().any(|r| r.reader == 1));
        assert!(merged.len() <= 200);
    }

    #[test]
    fn survey_averages_one_second_per_point_and_marks_unheard_readers() {
        let site = SimSite::paper(11);
        let survey = site.survey(90.0, &mut rng(5));
        assert_eq!(survey.len(), 91);
        for fingerprint in &survey {
            assert_eq!(fingerprint.survey, "orientation-90");
            assert_eq!(fingerprint.z, 0.0);
            for (rssi, &samples) in fingerprint.rssi_dbm.iter().zip(&fingerprint.samples) {
                // One second at 100 reads/s.
                assert!(samples <= 100);
                assert_eq!(rssi.is_none(), samples == 0);
                if let Some(rssi) = rssi {
                    assert!((SENSITIVITY_DBM..=-25.0).contains(rssi), "{rssi}");
                }
            }
        }
        // At the centre, facing between the two antennas (225 deg), both hear it well.
        let between = site.survey(225.0, &mut rng(5));
        let centre = between
            .iter()
            .find(|f| (f.x, f.y) == (2.4, 1.2))
            .expect("centre point");
        assert!(centre.samples.iter().all(|&n| n > 50), "{centre:?}");

        let all = site.surveys(&mut rng(5));
        assert_eq!(all.len(), 4 * 91);
        let names: std::collections::BTreeSet<_> = all.iter().map(|f| f.survey.as_str()).collect();
        assert_eq!(
            names.into_iter().collect::<Vec<_>>(),
            [
                "orientation-0",
                "orientation-180",
                "orientation-270",
                "orientation-90"
            ]
        );
    }

    #[test]
    fn mean_rssi_per_reader_table() {
        let read = |reader, rssi_dbm| SimRead {
            reader,
            rssi_dbm,
            timestamp_ms: 0,
        };
        let reads = [
            read(0, -50.0),
            read(0, -53.0),
            read(2, -70.0),
            read(5, -10.0),
        ];
        let (means, counts) = mean_rssi_per_reader(&reads, 3);
        // (-50 - 53) / 2 = -51.5; reader 1 none; reader 5 out of range is ignored.
        assert_eq!(means, vec![Some(-51.5), None, Some(-70.0)]);
        assert_eq!(counts, vec![2, 0, 1]);
    }

    #[test]
    fn bad_configurations_are_refused() {
        let reader = |boresight: [f64; 3], rate: f64| SimReader {
            name: "a".into(),
            antenna: AntennaPose {
                position_m: [0.0; 3],
                boresight,
            },
            read_rate_per_s: rate,
        };
        let floor = Floor::paper();
        let model = PropagationModel::default();
        let plan = SurveyPlan::default();
        let build =
            |floor, readers, plan| SimSite::with_readers(floor, readers, model, plan, 1).err();
        assert_eq!(
            build(
                Floor {
                    width_m: 0.0,
                    length_m: 2.0
                },
                vec![reader([1.0, 0.0, 0.0], 1.0)],
                plan.clone()
            ),
            Some(SiteError::BadFloor {
                width_m: 0.0,
                length_m: 2.0
            })
        );
        assert_eq!(
            build(floor, vec![], plan.clone()),
            Some(SiteError::NoReaders)
        );
        assert_eq!(
            build(floor, vec![reader([0.0; 3], 1.0)], plan.clone()),
            Some(SiteError::BadAntennaPose { name: "a".into() })
        );
        assert_eq!(
            build(floor, vec![reader([1.0, 0.0, 0.0], 0.0)], plan.clone()),
            Some(SiteError::BadReadRate {
                name: "a".into(),
                read_rate_per_s: 0.0
            })
        );
        assert_eq!(
            build(
                floor,
                vec![reader([1.0, 0.0, 0.0], 1.0)],
                SurveyPlan {
                    grid_step_m: -0.4,
                    ..plan.clone()
                }
            ),
            Some(SiteError::BadGridStep { grid_step_m: -0.4 })
        );
        assert_eq!(
            build(
                floor,
                vec![reader([1.0, 0.0, 0.0], 1.0)],
                SurveyPlan {
                    dwell_ms: 0,
                    ..plan
                }
            ),
            Some(SiteError::BadDwell { dwell_ms: 0 })
        );
    }
}
