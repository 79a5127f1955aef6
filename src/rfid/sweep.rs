//! Many matching settings answered from one scan per missing-reader mode.
//!
//! Under one mode the k nearest are the first k of the `k_max` nearest, because candidates are
//! totally ordered (distance, then index). So every k and weighting of a mode shares one scan of
//! the survey or of the field's cells, and tuning's dozens of settings cost a few scans.

use super::nearest::Candidate;
use super::{Evaluation, LocateError, LocateParams, MissingReaders, PointError, Weighting};

/// Settings grouped by missing-reader mode, each group with the largest k it needs.
#[derive(Debug, Clone)]
pub(super) struct Sweep {
    settings: Vec<LocateParams>,
    /// `(mode, k_max)`, in order of first appearance.
    modes: Vec<(MissingReaders, usize)>,
}

impl Sweep {
    /// Invalid settings are kept, and answer their own error.
    pub(super) fn new(settings: &[LocateParams]) -> Self {
        let mut modes: Vec<(MissingReaders, usize)> = Vec::new();
        for params in settings.iter().filter(|p| p.validate().is_ok()) {
            match modes.iter_mut().find(|(mode, _)| *mode == params.missing) {
                Some((_, k_max)) => *k_max = (*k_max).max(params.k),
                None => modes.push((params.missing, params.k)),
            }
        }
        Self {
            settings: settings.to_vec(),
            modes,
        }
    }

    pub(super) fn len(&self) -> usize {
        self.settings.len()
    }

    /// Calls `rank(mode, k_max)` once per mode (its nearest first, as `KNearest` sorts them) and
    /// `fix(nearest k, weighting)` once per setting, in the order of the settings.
    pub(super) fn run<T>(
        &self,
        mut rank: impl FnMut(MissingReaders, usize) -> Result<Vec<Candidate>, LocateError>,
        mut fix: impl FnMut(&[Candidate], Weighting) -> T,
    ) -> Vec<Result<T, LocateError>> {
        let ranked: Vec<Result<Vec<Candidate>, LocateError>> = self
            .modes
            .iter()
            .map(|&(mode, k_max)| rank(mode, k_max))
            .collect();
        self.settings
            .iter()
            .map(|params| {
                params.validate()?;
                let group = self
                    .modes
                    .iter()
                    .position(|(mode, _)| *mode == params.missing)
                    .expect("every valid setting's mode is grouped");
                let nearest = ranked[group].as_ref().map_err(Clone::clone)?;
                Ok(fix(
                    &nearest[..params.k.min(nearest.len())],
                    params.weighting,
                ))
            })
            .collect()
    }
}

/// Turns per-point results, one per setting, into one evaluation per setting.
pub(super) fn evaluations(
    per_point: Vec<Vec<Option<PointError>>>,
    settings: usize,
) -> Vec<Evaluation> {
    by_setting(per_point, settings)
        .into_iter()
        .map(Evaluation::from_results)
        .collect()
}

/// Turns rows of one result per setting into one column of results per setting.
pub(super) fn by_setting<T>(per_point: Vec<Vec<T>>, settings: usize) -> Vec<Vec<T>> {
    let mut columns: Vec<Vec<T>> = (0..settings)
        .map(|_| Vec::with_capacity(per_point.len()))
        .collect();
    for row in per_point {
        debug_assert_eq!(row.len(), settings);
        for (column, result) in columns.iter_mut().zip(row) {
            column.push(result);
        }
    }
    columns
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(k: usize, weighting: Weighting, missing: MissingReaders) -> LocateParams {
        LocateParams {
            k,
            weighting,
            missing,
        }
    }

    #[test]
    fn one_rank_per_mode_at_its_largest_k_and_a_fix_per_setting() {
        let penalty = MissingReaders::default();
        let fill = MissingReaders::Fill { rssi_dbm: -90.0 };
        let settings = [
            params(2, Weighting::Idw, penalty),
            params(5, Weighting::Uniform, fill),
            params(0, Weighting::Idw, penalty),
            params(4, Weighting::Uniform, penalty),
            params(1, Weighting::Idw, fill),
        ];
        let sweep = Sweep::new(&settings);
        let mut ranks = Vec::new();
        let answers = sweep.run(
            |mode, k_max| {
                ranks.push((mode, k_max));
                // Three candidates only: a k beyond them takes all three.
                Ok((0..k_max.min(3))
                    .map(|index| Candidate {
                        distance: index as f64,
                        index,
                    })
                    .collect())
            },
            |nearest, weighting| (nearest.len(), weighting),
        );
        assert_eq!(ranks, vec![(penalty, 4), (fill, 5)]);
        assert_eq!(sweep.len(), 5);
        assert_eq!(answers[0], Ok((2, Weighting::Idw)));
        assert_eq!(answers[1], Ok((3, Weighting::Uniform)));
        assert_eq!(answers[2], Err(LocateError::InvalidK));
        assert_eq!(answers[3], Ok((3, Weighting::Uniform)));
        assert_eq!(answers[4], Ok((1, Weighting::Idw)));
    }

    #[test]
    fn a_mode_that_cannot_rank_fails_only_its_own_settings() {
        let fill = MissingReaders::Fill { rssi_dbm: -90.0 };
        let settings = [
            params(1, Weighting::Idw, MissingReaders::default()),
            params(1, Weighting::Idw, fill),
        ];
        let answers = Sweep::new(&settings).run(
            |mode, _| match mode {
                MissingReaders::Fill { .. } => Err(LocateError::NoReadersHeard),
                MissingReaders::Penalty { .. } => Ok(vec![Candidate {
                    distance: 0.0,
                    index: 7,
                }]),
            },
            |nearest, _| nearest[0].index,
        );
        assert_eq!(answers, vec![Ok(7), Err(LocateError::NoReadersHeard)]);
    }
}
