//! Whether a tag moved, from its RSSI: each window's per-reader means against the still period's.
//!
//! A tag lying still keeps each reader's mean RSSI within its noise; a move of a metre changes
//! it by several dB at one reader or more. The test asks for both a shift larger than
//! `change_db` (RMS over the readers heard in both) and one that the noise cannot explain
//! (mean squared z above `min_z`²), so that neither a loud multipath flicker nor a tiny but
//! very significant drift ends stillness.

/// Running mean and variance (Welford), mergeable (Chan, Golub and LeVeque 1979).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    pub n: u32,
    pub mean: f64,
    m2: f64,
}

impl Moments {
    pub fn push(&mut self, value: f64) {
        self.n += 1;
        let delta = value - self.mean;
        self.mean += delta / f64::from(self.n);
        self.m2 += delta * (value - self.mean);
    }

    pub fn merge(&mut self, other: &Moments) {
        if other.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *other;
            return;
        }
        let n = f64::from(self.n + other.n);
        let delta = other.mean - self.mean;
        self.mean += delta * f64::from(other.n) / n;
        self.m2 += other.m2 + delta * delta * f64::from(self.n) * f64::from(other.n) / n;
        self.n += other.n;
    }

    /// Sample variance, or `None` below two values.
    pub fn variance(&self) -> Option<f64> {
        (self.n >= 2).then(|| self.m2 / f64::from(self.n - 1))
    }
}

/// How one window compares with the still period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shift {
    /// RMS over shared channels of the difference of means, dB.
    pub rms_db: f64,
    /// Mean over shared channels of the squared z of that difference.
    pub mean_z2: f64,
    /// Channels heard in both.
    pub shared: usize,
    /// Channels heard in one and not the other, with enough reads to matter.
    pub one_sided: usize,
}

/// The thresholds of the change test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChangeTest {
    pub change_db: f64,
    pub min_z: f64,
    /// Per-read RSSI noise assumed at least this large: readers quantise RSSI to 0.5 dB and a
    /// short window underestimates the spread.
    pub sigma_floor_db: f64,
    /// Reads a channel needs in a window before its absence elsewhere counts as a change.
    pub min_reads: u32,
}

impl ChangeTest {
    pub fn shift(&self, reference: &[Moments], window: &[Moments]) -> Shift {
        let floor = self.sigma_floor_db * self.sigma_floor_db;
        let (mut sum_d2, mut sum_z2, mut shared, mut one_sided) = (0.0, 0.0, 0usize, 0usize);
        for (r, w) in reference.iter().zip(window) {
            match (r.n, w.n) {
                (0, 0) => {}
                (0, n) | (n, 0) => {
                    if n >= self.min_reads {
                        one_sided += 1;
                    }
                }
                _ => {
                    let var = r
                        .variance()
                        .unwrap_or(floor)
                        .max(w.variance().unwrap_or(floor))
                        .max(floor);
                    let d = w.mean - r.mean;
                    let se2 = var / f64::from(w.n) + var / f64::from(r.n);
                    sum_d2 += d * d;
                    sum_z2 += d * d / se2;
                    shared += 1;
                }
            }
        }
        let n = shared.max(1) as f64;
        Shift {
            rms_db: (sum_d2 / n).sqrt(),
            mean_z2: sum_z2 / n,
            shared,
            one_sided,
        }
    }

    /// Whether `shift` says the tag moved. A reader that went silent or appeared is a change
    /// only when no reader is shared at all; otherwise the shared ones decide.
    pub fn moved(&self, shift: &Shift) -> bool {
        if shift.shared == 0 {
            return shift.one_sided > 0;
        }
        shift.rms_db >= self.change_db && shift.mean_z2 >= self.min_z * self.min_z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moments(values: &[f64]) -> Moments {
        let mut m = Moments::default();
        for &v in values {
            m.push(v);
        }
        m
    }

    const TEST: ChangeTest = ChangeTest {
        change_db: 3.0,
        min_z: 3.0,
        sigma_floor_db: 2.0,
        min_reads: 3,
    };

    #[test]
    fn merged_moments_equal_the_moments_of_all_values() {
        let (a, b) = ([-60.0, -61.5, -59.0], [-58.0, -62.0, -60.5, -61.0]);
        let mut merged = moments(&a);
        merged.merge(&moments(&b));
        let all = moments(&[&a[..], &b[..]].concat());
        assert_eq!(merged.n, all.n);
        assert!((merged.mean - all.mean).abs() < 1e-12);
        assert!((merged.variance().unwrap() - all.variance().unwrap()).abs() < 1e-12);
    }

    #[test]
    fn noise_is_still_and_a_shift_of_several_db_is_a_move() {
        let still = [
            moments(&[-60.0, -61.0, -59.5, -60.5, -60.0, -61.0]),
            moments(&[-70.0, -69.0, -70.5, -71.0, -70.0, -69.5]),
        ];
        let same = [
            moments(&[-60.5, -59.5, -60.0]),
            moments(&[-70.0, -70.5, -69.5]),
        ];
        assert!(!TEST.moved(&TEST.shift(&still, &same)));
        let moved = [
            moments(&[-54.0, -55.0, -54.5]),
            moments(&[-76.0, -75.0, -75.5]),
        ];
        let shift = TEST.shift(&still, &moved);
        assert!(TEST.moved(&shift), "{shift:?}");
        assert!((shift.rms_db - 5.6).abs() < 0.2, "{shift:?}");
    }

    #[test]
    fn a_loud_flicker_of_one_read_is_not_significant() {
        let still = [moments(&[-60.0; 8]), moments(&[-70.0; 8])];
        // One read each, 4 dB off: large, but one read with >= 2 dB noise is weak evidence.
        let flicker = [moments(&[-56.0]), moments(&[-74.0])];
        let shift = TEST.shift(&still, &flicker);
        assert!(shift.rms_db >= 3.0);
        assert!(!TEST.moved(&shift), "{shift:?}");
    }

    #[test]
    fn readers_lost_or_gained_decide_only_without_shared_ones() {
        let still = [moments(&[-60.0; 5]), Moments::default()];
        let elsewhere = [Moments::default(), moments(&[-65.0; 5])];
        assert!(TEST.moved(&TEST.shift(&still, &elsewhere)));
        let plus_one = [moments(&[-60.0; 5]), moments(&[-80.0; 5])];
        assert!(!TEST.moved(&TEST.shift(&still, &plus_one)));
    }
}
