//! Field checks shared by the handlers; each error names the field and says what to fix.

use super::problem::ApiError;
use crate::rfid;
use crate::tracking;

/// RSSI bounds: finite and in [-120, 0] dBm (defined with the RFID core).
pub use crate::rfid::{RSSI_MAX_DBM, RSSI_MIN_DBM};
/// Longest name we accept.
pub const MAX_NAME_LEN: usize = 128;

pub fn name(field: &str, value: &str) -> Result<String, ApiError> {
    let trimmed = value.trim();
    if trimmed.is_empty() {
        return Err(ApiError::invalid(format!("{field} must not be empty")));
    }
    if trimmed.chars().count() > MAX_NAME_LEN {
        return Err(ApiError::invalid(format!(
            "{field} is longer than {MAX_NAME_LEN} characters"
        )));
    }
    Ok(trimmed.to_owned())
}

/// An EPC in its canonical spelling (upper-case hex, separators stripped), so that every
/// spelling of one tag matches.
pub fn epc(field: &str, value: &str) -> Result<String, ApiError> {
    rfid::normalize_epc(value)
        .map_err(|error| ApiError::invalid(format!("{field}: {error}, got {value:?}")))
}

/// A reading's or frame's time, refused when it is further ahead of the server's clock than
/// drift explains: a fix dated in the future would outrank every present one.
pub fn not_future(field: &str, timestamp_ms: i64, now_ms: i64) -> Result<i64, ApiError> {
    if tracking::is_future_dated(timestamp_ms, now_ms) {
        let ahead_s = (timestamp_ms - now_ms) as f64 / 1000.0;
        Err(ApiError::invalid(format!(
            "{field} is {ahead_s:.0} s ahead of the server's clock; at most {} s is allowed (is the sender's clock set?)",
            tracking::MAX_CLOCK_AHEAD_MS / 1000
        )))
    } else {
        Ok(timestamp_ms)
    }
}

pub fn finite(field: &str, value: f64) -> Result<f64, ApiError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ApiError::invalid(format!(
            "{field} must be a finite number"
        )))
    }
}

pub fn in_range(field: &str, value: f64, min: f64, max: f64) -> Result<f64, ApiError> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(ApiError::invalid(format!(
            "{field} must be between {min} and {max}, got {value}"
        )))
    }
}

pub fn int_in_range(field: &str, value: i64, min: i64, max: i64) -> Result<i64, ApiError> {
    if (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(ApiError::invalid(format!(
            "{field} must be an integer between {min} and {max}, got {value}"
        )))
    }
}

pub fn rssi(field: &str, value: f64) -> Result<f64, ApiError> {
    if value.is_finite() && (RSSI_MIN_DBM..=RSSI_MAX_DBM).contains(&value) {
        Ok(value)
    } else {
        Err(ApiError::invalid(format!(
            "{field} must be an RSSI in dBm between {RSSI_MIN_DBM} and {RSSI_MAX_DBM}, got {value}"
        )))
    }
}

/// The widest Doppler shift readers report, Hz: Impinj's 16-bit field in 1/16 Hz steps.
pub const MAX_DOPPLER_HZ: f64 = 2048.0;

pub fn doppler(field: &str, value: f64) -> Result<f64, ApiError> {
    in_range(field, value, -MAX_DOPPLER_HZ, MAX_DOPPLER_HZ)
}

/// A backscatter phase, radians in [0, 2π].
pub fn phase(field: &str, value: f64) -> Result<f64, ApiError> {
    in_range(field, value, 0.0, std::f64::consts::TAU)
}

pub fn one_of<'a>(field: &str, value: &'a str, allowed: &[&str]) -> Result<&'a str, ApiError> {
    if allowed.contains(&value) {
        Ok(value)
    } else {
        Err(ApiError::invalid(format!(
            "{field} must be one of {}, got {value:?}",
            allowed.join(", ")
        )))
    }
}

/// Distinguishes an absent field (`None`) from an explicit `null` (`Some(None)`) in a PATCH.
pub fn double_option<'de, T, D>(deserializer: D) -> Result<Option<Option<T>>, D::Error>
where
    T: serde::Deserialize<'de>,
    D: serde::Deserializer<'de>,
{
    serde::Deserialize::deserialize(deserializer).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rssi_bounds() {
        assert!(rssi("r", -120.0).is_ok());
        assert!(rssi("r", 0.0).is_ok());
        assert!(rssi("r", -120.5).is_err());
        assert!(rssi("r", 0.1).is_err());
        assert!(rssi("r", f64::NAN).is_err());
    }

    #[test]
    fn timestamps_beyond_clock_drift_are_refused() {
        let now = 1_700_000_000_000;
        assert_eq!(not_future("t", now + 5_000, now).unwrap(), now + 5_000);
        assert_eq!(
            not_future("t", now - 86_400_000, now).unwrap(),
            now - 86_400_000
        );
        let refused = not_future("readings[3].timestamp", now + 5_001, now).unwrap_err();
        assert!(
            refused
                .to_string()
                .starts_with("readings[3].timestamp is 5 s ahead")
        );
        assert!(not_future("t", i64::MAX, now).is_err());
    }

    #[test]
    fn names_are_trimmed_and_bounded() {
        assert_eq!(name("n", "  hall ").unwrap(), "hall");
        assert!(name("n", "   ").is_err());
        assert!(name("n", &"x".repeat(MAX_NAME_LEN + 1)).is_err());
    }

    #[test]
    fn epcs_are_normalised_hex() {
        assert_eq!(epc("e", "e2801190a5021f80").unwrap(), "E2801190A5021F80");
        assert_eq!(epc("e", "E280 1190").unwrap(), "E2801190");
        assert!(epc("e", "").is_err());
        let refused = epc("tags[0]", "tag-one").unwrap_err().to_string();
        assert!(refused.contains("tags[0]"), "{refused}");
    }
}
