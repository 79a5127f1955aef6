//! The RSSI values a reading may carry: received power in dBm is negative for any passive tag,
//! and below -120 dBm no UHF reader decodes a reply. The API refuses readings outside these
//! bounds and the LLRP feed drops them.

/// Lowest plausible RSSI, dBm.
pub const RSSI_MIN_DBM: f64 = -120.0;
/// Highest plausible RSSI, dBm.
pub const RSSI_MAX_DBM: f64 = 0.0;

/// Whether `rssi_dbm` is finite and within [`RSSI_MIN_DBM`], [`RSSI_MAX_DBM`] (NaN is not).
pub fn is_plausible_rssi_dbm(rssi_dbm: f64) -> bool {
    (RSSI_MIN_DBM..=RSSI_MAX_DBM).contains(&rssi_dbm)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_inclusive_and_refuse_non_finite_values() {
        for (rssi_dbm, plausible) in [
            (-120.0, true),
            (0.0, true),
            (-60.5, true),
            (-120.5, false),
            (0.1, false),
            (f64::NAN, false),
            (f64::INFINITY, false),
            (f64::NEG_INFINITY, false),
        ] {
            assert_eq!(is_plausible_rssi_dbm(rssi_dbm), plausible, "{rssi_dbm}");
        }
    }
}
