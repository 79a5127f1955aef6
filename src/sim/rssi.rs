//! The propagation model: what RSSI a passive UHF tag at a pose returns to one reader antenna.
//!
//! A read is
//! `P_1m - 10 n log10(d / 1 m) + G_antenna + G_tag + S(p) + D_day(p) + noise`,
//! capped at the saturation level, dropped below the receiver sensitivity, and rounded to whole
//! dB as LLRP's PeakRSSI is. The gains are round-trip: a passive tag is powered by the reader's
//! carrier and backscatters it to the same antenna, so both the antenna pattern and the tag
//! pattern are crossed twice (the radar equation) and count twice in dB.
//!
//! Geometry is in world coordinates (docs/ARCHITECTURE.md): metres, z up, the floor is z = 0.

use std::f64::consts::TAU;

use rand::Rng;

/// RSSI on boresight, tag broadside, 1 m from the antenna. The radar equation for 30 dBm
/// conducted power, a 6 dBic patch, a 2 dBi tag and 915 MHz gives about -30 dBm before the tag's
/// backscatter efficiency (about -6 dB), cable loss and detuning on an object; measured setups
/// sit near -40..-50 dBm at 1 m, and EdgeX's fixture reads are -45..-68 dBm.
pub const REFERENCE_RSSI_AT_1M_DBM: f64 = -40.0;

/// Log-distance exponent of the round trip. Free space gives 2 x 2 = 4 (radar equation);
/// in-building line-of-sight one-way exponents are 1.6-1.8 (Rappaport, Wireless Communications,
/// table 4.2), hence 3.2-3.6 for the round trip.
pub const PATH_LOSS_EXPONENT: f64 = 3.4;

/// Half-power beamwidth of a 9 dBic circularly polarised patch of the kind sold with ThingMagic
/// readers (Laird S9028-family datasheets: about 70 degrees).
pub const PATCH_HALF_POWER_BEAMWIDTH_DEG: f64 = 70.0;

/// One-way floor of the patch pattern, for the sides and the back. The patch alone has a
/// front-to-back ratio of about 15-20 dB, but in a room the walls and the floor reflect energy
/// into those directions, so a tag off to the side still gets about -10 dB.
pub const PATCH_PATTERN_FLOOR_DB: f64 = -10.0;

/// One-way floor of the tag's dipole pattern along its axis. An ideal dipole has a null there;
/// on a real object, coupling to the object and multipath fill it to about -10 dB.
pub const DIPOLE_NULL_FLOOR_DB: f64 = -10.0;

/// Round-trip loss when the reader is straight behind the object the tag is stuck on.
/// Assumed: a thin wooden body (the paper's guitar) costs about 3 dB each way; a human body
/// would cost 10 dB or more.
pub const BODY_BACK_LOSS_DB: f64 = 6.0;

/// Standard deviation of the fixed multipath/shadowing field; indoor log-normal shadowing is
/// typically 3-6 dB, and 3-4 dB for a small furnished room.
pub const SHADOWING_SIGMA_DB: f64 = 3.5;

/// Length over which shadowing decorrelates: the field's correlation is exp(-r^2 / (2 L^2)), so
/// 0.61 at r = L. Indoor shadowing decorrelates over roughly 0.5-1 m.
pub const SHADOWING_CORRELATION_M: f64 = 0.75;

/// Day-to-day drift of the field (furniture moved, people, humidity): a second, weaker field per
/// day, so two days differ by about 1.4 dB.
pub const DRIFT_SIGMA_DB: f64 = 1.0;

/// Per-read spread. llrpkit's emulator uses 1.5 dB; frequency hopping over the band adds a
/// little multipath fading between consecutive reads.
pub const READ_NOISE_SIGMA_DB: f64 = 2.0;

/// LLRP PeakRSSI is a signed 8-bit dBm value (LLRP 1.0.1), so reads come in whole dB.
pub const RSSI_STEP_DB: f64 = 1.0;

/// Weaker reads are not reported: nothing below about -80 dBm at the most sensitive reader
/// settings (READERS.md, "What RSSI looks like").
pub const SENSITIVITY_DBM: f64 = -80.0;

/// Strongest reported read: close to the antenna the tag chip's backscatter saturates; passive
/// UHF reads rarely exceed about -25 dBm (READERS.md gives -30..-85 dBm as the usual span).
pub const SATURATION_DBM: f64 = -25.0;

/// Closer than this the far-field formula is meaningless (the near field of a 915 MHz patch).
const MIN_DISTANCE_M: f64 = 0.1;

/// Plane waves summed into a shadowing field: enough for a near-Gaussian marginal.
const SHADOWING_WAVES: usize = 64;

/// A tag in the world. `orientation_deg` is the yaw of the tag's face: the horizontal direction
/// it faces, counter-clockwise from +x. Its dipole lies horizontal across the face, so a tag
/// facing an antenna is read broadside, and one turned 90 degrees points its dipole at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TagPose {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub orientation_deg: f64,
}

impl TagPose {
    pub fn position_m(&self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }

    /// Unit vector the tag faces (horizontal).
    pub fn facing(&self) -> [f64; 3] {
        let yaw = self.orientation_deg.to_radians();
        [yaw.cos(), yaw.sin(), 0.0]
    }

    /// Unit vector along the dipole: the facing turned 90 degrees clockwise (the dipole pattern
    /// is symmetric, so the sense does not matter).
    pub fn dipole_axis(&self) -> [f64; 3] {
        let yaw = self.orientation_deg.to_radians();
        [yaw.sin(), -yaw.cos(), 0.0]
    }
}

/// Where a reader antenna is and where it looks. `boresight` need not be normalised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AntennaPose {
    pub position_m: [f64; 3],
    pub boresight: [f64; 3],
}

impl AntennaPose {
    /// An antenna at `position_m` aimed at `target_m`.
    pub fn aimed_at(position_m: [f64; 3], target_m: [f64; 3]) -> Self {
        Self {
            position_m,
            boresight: sub(target_m, position_m),
        }
    }
}

/// Patch antenna: one-way power gain cos^n of the off-boresight angle, with a floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchPattern {
    pub cos_exponent: f64,
    pub pattern_floor_db: f64,
}

impl PatchPattern {
    /// The cos^n pattern whose gain halves at `beamwidth_deg / 2` off boresight.
    pub fn from_half_power_beamwidth(beamwidth_deg: f64, pattern_floor_db: f64) -> Self {
        let half_angle = (beamwidth_deg / 2.0).to_radians();
        Self {
            cos_exponent: 0.5_f64.ln() / half_angle.cos().ln(),
            pattern_floor_db,
        }
    }

    /// Round-trip gain relative to boresight, for an angle off boresight in radians.
    pub fn round_trip_gain_db(&self, off_boresight_rad: f64) -> f64 {
        let cos = off_boresight_rad.cos();
        let one_way_db = if cos > 0.0 {
            (10.0 * self.cos_exponent * cos.log10()).max(self.pattern_floor_db)
        } else {
            self.pattern_floor_db
        };
        2.0 * one_way_db
    }
}

impl Default for PatchPattern {
    fn default() -> Self {
        Self::from_half_power_beamwidth(PATCH_HALF_POWER_BEAMWIDTH_DEG, PATCH_PATTERN_FLOOR_DB)
    }
}

/// Tag on an object: a dipole (field ~ sin of the angle between its axis and the direction to
/// the antenna, floored) plus a loss growing as the reader moves behind the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TagPattern {
    pub null_floor_db: f64,
    pub body_back_loss_db: f64,
}

impl TagPattern {
    /// Round-trip gain relative to broadside and unobstructed; `to_antenna` is a unit vector.
    pub fn round_trip_gain_db(&self, tag: &TagPose, to_antenna: [f64; 3]) -> f64 {
        let sin = norm(cross(tag.dipole_axis(), to_antenna));
        let dipole_one_way_db = if sin > 0.0 {
            (20.0 * sin.log10()).max(self.null_floor_db)
        } else {
            self.null_floor_db
        };
        let horizontal = [to_antenna[0], to_antenna[1], 0.0];
        let horizontal_len = norm(horizontal);
        // Straight above or below the tag nothing is in the way.
        let facing_cos = if horizontal_len > 0.0 {
            dot(tag.facing(), horizontal) / horizontal_len
        } else {
            1.0
        };
        2.0 * dipole_one_way_db - self.body_back_loss_db * (1.0 - facing_cos) / 2.0
    }
}

impl Default for TagPattern {
    fn default() -> Self {
        Self {
            null_floor_db: DIPOLE_NULL_FLOOR_DB,
            body_back_loss_db: BODY_BACK_LOSS_DB,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct PlaneWave {
    wavevector_per_m: [f64; 3],
    phase_rad: f64,
}

/// A fixed, smooth random field in dB: a sum of random plane waves (random Fourier features of a
/// Gaussian kernel). The same field answers every query, so a survey and later reads see the
/// same room.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadowingField {
    amplitude_db: f64,
    waves: Vec<PlaneWave>,
}

impl ShadowingField {
    /// Zero mean, standard deviation `sigma_db`, correlation exp(-r^2 / (2 L^2)) with
    /// L = `correlation_m`.
    pub fn new(sigma_db: f64, correlation_m: f64, rng: &mut impl Rng) -> Self {
        let waves = (0..SHADOWING_WAVES)
            .map(|_| PlaneWave {
                wavevector_per_m: [
                    standard_normal(rng) / correlation_m,
                    standard_normal(rng) / correlation_m,
                    standard_normal(rng) / correlation_m,
                ],
                phase_rad: rng.gen_range(0.0..TAU),
            })
            .collect();
        Self {
            amplitude_db: sigma_db * (2.0 / SHADOWING_WAVES as f64).sqrt(),
            waves,
        }
    }

    /// A field that is zero everywhere.
    pub fn flat() -> Self {
        Self {
            amplitude_db: 0.0,
            waves: Vec::new(),
        }
    }

    pub fn at_db(&self, position_m: [f64; 3]) -> f64 {
        let sum: f64 = self
            .waves
            .iter()
            .map(|wave| (dot(wave.wavevector_per_m, position_m) + wave.phase_rad).cos())
            .sum();
        self.amplitude_db * sum
    }
}

/// The parameters of one reader's propagation; `Default` is the paper-like room documented on
/// the constants above.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PropagationModel {
    pub reference_rssi_dbm: f64,
    pub path_loss_exponent: f64,
    pub antenna: PatchPattern,
    pub tag: TagPattern,
    pub shadowing_sigma_db: f64,
    pub shadowing_correlation_m: f64,
    pub drift_sigma_db: f64,
    pub read_noise_sigma_db: f64,
    pub rssi_step_db: f64,
    pub sensitivity_dbm: f64,
    pub saturation_dbm: f64,
}

impl Default for PropagationModel {
    fn default() -> Self {
        Self {
            reference_rssi_dbm: REFERENCE_RSSI_AT_1M_DBM,
            path_loss_exponent: PATH_LOSS_EXPONENT,
            antenna: PatchPattern::default(),
            tag: TagPattern::default(),
            shadowing_sigma_db: SHADOWING_SIGMA_DB,
            shadowing_correlation_m: SHADOWING_CORRELATION_M,
            drift_sigma_db: DRIFT_SIGMA_DB,
            read_noise_sigma_db: READ_NOISE_SIGMA_DB,
            rssi_step_db: RSSI_STEP_DB,
            sensitivity_dbm: SENSITIVITY_DBM,
            saturation_dbm: SATURATION_DBM,
        }
    }
}

impl PropagationModel {
    /// Mean RSSI from geometry alone (no shadowing, no noise), before saturation.
    pub fn geometric_rssi_dbm(&self, antenna: &AntennaPose, tag: &TagPose) -> f64 {
        let to_antenna = sub(antenna.position_m, tag.position_m());
        let boresight_len = norm(antenna.boresight);
        let true_distance_m = norm(to_antenna);
        // A tag exactly at the antenna is taken to be in front of it.
        let to_antenna_unit = if true_distance_m > 0.0 {
            scale(to_antenna, 1.0 / true_distance_m)
        } else if boresight_len > 0.0 {
            scale(antenna.boresight, -1.0 / boresight_len)
        } else {
            [0.0, 0.0, 1.0]
        };
        let distance_m = true_distance_m.max(MIN_DISTANCE_M);
        let off_boresight_cos = if boresight_len > 0.0 {
            -dot(to_antenna_unit, antenna.boresight) / boresight_len
        } else {
            1.0
        };
        let off_boresight_rad = off_boresight_cos.clamp(-1.0, 1.0).acos();
        self.reference_rssi_dbm - 10.0 * self.path_loss_exponent * distance_m.log10()
            + self.antenna.round_trip_gain_db(off_boresight_rad)
            + self.tag.round_trip_gain_db(tag, to_antenna_unit)
    }

    /// One read around `mean_dbm`: noise, saturation, sensitivity, quantisation. `None` = the
    /// reader did not hear the tag in this slot.
    pub fn read_dbm(&self, mean_dbm: f64, rng: &mut impl Rng) -> Option<f64> {
        let noisy_dbm =
            (mean_dbm + self.read_noise_sigma_db * standard_normal(rng)).min(self.saturation_dbm);
        (noisy_dbm >= self.sensitivity_dbm).then(|| quantise_db(noisy_dbm, self.rssi_step_db))
    }
}

/// Rounds to the nearest multiple of `step_db`; a step of 0 leaves the value as is.
pub fn quantise_db(value_db: f64, step_db: f64) -> f64 {
    if step_db > 0.0 {
        (value_db / step_db).round() * step_db
    } else {
        value_db
    }
}

/// Box-Muller; rand 0.8 has no normal distribution without rand_distr.
pub(crate) fn standard_normal(rng: &mut impl Rng) -> f64 {
    // 1 - u is in (0, 1], so the logarithm is finite.
    let radius = (-2.0 * (1.0 - rng.r#gen::<f64>()).ln()).sqrt();
    radius * (TAU * rng.r#gen::<f64>()).cos()
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(a: [f64; 3], factor: f64) -> [f64; 3] {
    [a[0] * factor, a[1] * factor, a[2] * factor]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    use super::*;

    fn assert_close(actual: f64, expected: f64, tolerance: f64, what: &str) {
        assert!(
            (actual - expected).abs() <= tolerance,
            "{what}: got {actual}, expected {expected} +- {tolerance}"
        );
    }

    #[test]
    fn patch_exponent_gives_half_power_at_half_beamwidth() {
        // Hand computation: ln 0.5 / ln cos 35 deg = 3.4747.
        let pattern = PatchPattern::default();
        assert_close(pattern.cos_exponent, 3.4747, 1e-4, "cos exponent");
        // Half power one way is -3.0103 dB, twice that round trip.
        assert_close(
            pattern.round_trip_gain_db(35f64.to_radians()),
            -6.0206,
            1e-4,
            "at 35 deg",
        );
    }

    #[test]
    fn patch_round_trip_gain_table() {
        let pattern = PatchPattern::default();
        let cases = [
            // (off boresight deg, expected dB, source)
            (0.0, 0.0, "boresight is the reference"),
            // 2 * 10 * 3.4747 * log10(cos 45) = -10.460
            (45.0, -10.460, "hand computation"),
            // cos^n falls below the floor: 2 * -10
            (85.0, -20.0, "pattern floor"),
            (180.0, -20.0, "behind the antenna"),
        ];
        for (angle_deg, expected_db, source) in cases {
            assert_close(
                pattern.round_trip_gain_db(f64::to_radians(angle_deg)),
                expected_db,
                1e-3,
                source,
            );
        }
    }

    #[test]
    fn dipole_gain_follows_sin_of_axis_angle() {
        let pattern = TagPattern {
            null_floor_db: DIPOLE_NULL_FLOOR_DB,
            body_back_loss_db: 0.0,
        };
        // The antenna is along -x from the tag. Facing 180 - beta puts the dipole at 90 - beta
        // to the antenna direction: round-trip gain 40 log10(cos beta).
        let to_antenna = [-1.0, 0.0, 0.0];
        let cases = [
            (180.0, 0.0, "facing the antenna: broadside"),
            (150.0, -2.4988, "40 log10 cos 30"),
            (120.0, -12.0412, "40 log10 cos 60"),
            (90.0, -20.0, "dipole points at the antenna: 2 x floor"),
            (0.0, 0.0, "facing away, no body loss: broadside again"),
        ];
        for (orientation_deg, expected_db, source) in cases {
            let tag = TagPose {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                orientation_deg,
            };
            assert_close(
                pattern.round_trip_gain_db(&tag, to_antenna),
                expected_db,
                1e-3,
                source,
            );
        }
    }

    #[test]
    fn body_loss_grows_behind_the_object() {
        let pattern = TagPattern {
            null_floor_db: DIPOLE_NULL_FLOOR_DB,
            body_back_loss_db: 6.0,
        };
        let to_antenna = [-1.0, 0.0, 0.0];
        let front = TagPose {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            orientation_deg: 180.0,
        };
        let back = TagPose {
            orientation_deg: 0.0,
            ..front
        };
        assert_close(
            pattern.round_trip_gain_db(&front, to_antenna),
            0.0,
            1e-9,
            "in front",
        );
        assert_close(
            pattern.round_trip_gain_db(&back, to_antenna),
            -6.0,
            1e-9,
            "behind",
        );
    }

    #[test]
    fn geometric_rssi_follows_log_distance() {
        let model = PropagationModel::default();
        let antenna = AntennaPose {
            position_m: [0.0, 0.0, 1.0],
            boresight: [1.0, 0.0, 0.0],
        };
        // On boresight, facing the antenna: P_1m - 34 log10(d).
        let cases = [
            (1.0, -40.0, "reference distance"),
            (2.0, -50.2351, "-40 - 34 log10 2"),
            (4.0, -60.4702, "-40 - 34 log10 4"),
            (0.01, -6.0, "clamped to 0.1 m: -40 + 34"),
        ];
        for (distance_m, expected_dbm, source) in cases {
            let tag = TagPose {
                x: distance_m,
                y: 0.0,
                z: 1.0,
                orientation_deg: 180.0,
            };
            assert_close(
                model.geometric_rssi_dbm(&antenna, &tag),
                expected_dbm,
                1e-3,
                source,
            );
        }
    }

    #[test]
    fn quantise_rounds_to_the_step() {
        let cases = [
            (-47.4, 1.0, -47.0),
            (-47.6, 1.0, -48.0),
            (-47.5, 1.0, -48.0), // f64::round rounds half away from zero
            (-47.26, 0.01, -47.26),
            (-47.3, 0.0, -47.3),
        ];
        for (value, step, expected) in cases {
            assert_close(quantise_db(value, step), expected, 1e-9, "quantise");
        }
    }

    #[test]
    fn reads_are_whole_db_and_cut_at_sensitivity() {
        let model = PropagationModel::default();
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        for _ in 0..1000 {
            let read = model
                .read_dbm(-60.0, &mut rng)
                .expect("20 dB above sensitivity");
            assert_eq!(read, read.round(), "whole dB");
        }
        // 10 sigma below the sensitivity: never heard.
        assert!((0..1000).all(|_| model.read_dbm(-100.0, &mut rng).is_none()));
        // At the sensitivity about half the reads are heard.
        let heard = (0..4000)
            .filter(|_| model.read_dbm(SENSITIVITY_DBM, &mut rng).is_some())
            .count();
        assert!((1800..2200).contains(&heard), "heard {heard} of 4000");
        // Never stronger than saturation.
        assert!((0..1000).all(|_| model.read_dbm(-10.0, &mut rng) == Some(SATURATION_DBM)));
    }

    #[test]
    fn read_noise_has_the_configured_spread() {
        let model = PropagationModel {
            rssi_step_db: 0.0,
            ..PropagationModel::default()
        };
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        let reads: Vec<f64> = (0..20_000)
            .filter_map(|_| model.read_dbm(-55.0, &mut rng))
            .collect();
        let mean = reads.iter().sum::<f64>() / reads.len() as f64;
        let var = reads.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / reads.len() as f64;
        assert_close(mean, -55.0, 0.05, "mean");
        assert_close(var.sqrt(), READ_NOISE_SIGMA_DB, 0.05, "sigma");
    }

    #[test]
    fn shadowing_field_is_fixed_smooth_and_has_its_sigma() {
        let field = ShadowingField::new(3.5, 0.75, &mut Pcg64Mcg::seed_from_u64(3));
        let again = ShadowingField::new(3.5, 0.75, &mut Pcg64Mcg::seed_from_u64(3));
        let p = [1.3, 0.7, 0.5];
        assert_eq!(field.at_db(p), field.at_db(p));
        assert_eq!(field.at_db(p), again.at_db(p));

        // Over many independent rooms: variance sigma^2 and correlation exp(-r^2 / 2L^2).
        let (mut sum_sq, mut near, mut far) = (0.0, 0.0, 0.0);
        let rooms = 400;
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        for _ in 0..rooms {
            let field = ShadowingField::new(3.5, 0.75, &mut rng);
            let a = field.at_db(p);
            sum_sq += a * a;
            near += a * field.at_db([1.4, 0.7, 0.5]);
            far += a * field.at_db([4.3, 0.7, 0.5]);
        }
        let var = sum_sq / rooms as f64;
        assert_close(var.sqrt(), 3.5, 0.35, "sigma over rooms");
        // exp(-0.1^2 / (2 * 0.75^2)) = 0.991; exp(-3^2 / (2 * 0.75^2)) = 3e-4.
        assert!(
            near / rooms as f64 / var > 0.9,
            "near correlation {}",
            near / sum_sq
        );
        assert!(
            (far / sum_sq).abs() < 0.2,
            "far correlation {}",
            far / sum_sq
        );
    }
}
