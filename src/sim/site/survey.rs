//! Taking a site's surveys as its `SurveyPlan` says: the fingerprints, each reader's reads
//! averaged at every reference point.

use rand::Rng;

use super::reads::SimRead;
use super::room::SimSite;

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

impl SimSite {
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

#[cfg(test)]
mod tests {
    use super::super::room::rng;
    use super::*;
    use crate::sim::rssi::SENSITIVITY_DBM;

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
}
