//! The simulated room: a site's floor, readers, propagation model and survey plan, checked,
//! and the seeded shadowing and day-drift fields that make its mean RSSI.

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use thiserror::Error;

use super::layout::{Floor, ReaderLayout, SimReader};
use super::plan::SurveyPlan;
use crate::seed::stream_seed;
use crate::sim::rssi::{AntennaPose, PropagationModel, ShadowingField, TagPose, norm};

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

/// A simulated room. Fields are private to `site` (its reads and survey code read the
/// configuration): the random fields are drawn from the parameters at construction, so
/// changing a parameter means building a new site.
#[derive(Debug, Clone)]
pub struct SimSite {
    pub(super) floor: Floor,
    pub(super) readers: Vec<SimReader>,
    pub(super) model: PropagationModel,
    pub(super) survey_plan: SurveyPlan,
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
}

/// An rng for one purpose of one site, independent of the others.
fn stream_rng(seed: u64, purpose: u64, index: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(stream_seed(seed, purpose, index))
}

/// The rng of a test, by seed.
#[cfg(test)]
pub(super) fn rng(seed: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(seed)
}

#[cfg(test)]
mod tests {
    use super::super::survey::mean_rssi_per_reader;
    use super::*;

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
