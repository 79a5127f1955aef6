//! What a site's readers report for still tags in a time window: each reader's read slots, the
//! tags it can see, and per-read noise, saturation and sensitivity.

use rand::Rng;

use super::room::SimSite;
use crate::sim::rssi::TagPose;

/// A tag whose mean RSSI is more than this many noise sigmas below the sensitivity never
/// answers, so it takes no share of a reader's read rate.
const VISIBILITY_MARGIN_SIGMAS: f64 = 2.0;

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

impl SimSite {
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
}

#[cfg(test)]
mod tests {
    use super::super::layout::{Floor, SimReader};
    use super::super::plan::SurveyPlan;
    use super::super::room::rng;
    use super::super::survey::mean_rssi_per_reader;
    use super::*;
    use crate::sim::rssi::{
        AntennaPose, PatchPattern, PropagationModel, SENSITIVITY_DBM, TagPattern,
    };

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
}
