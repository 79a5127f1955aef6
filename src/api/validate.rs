//! Field checks shared by the handlers; each error names the field and says what to fix.

use super::problem::ApiError;

/// RSSI bounds: finite and in [-120, 0] dBm (defined with the RFID core).
pub use crate::rfid::{RSSI_MAX_DBM, RSSI_MIN_DBM};
/// Longest name or EPC we accept; EPC-96 is 24 hex digits, the longest Gen2 EPC 124.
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

/// An EPC as readers print it: printable, no spaces.
pub fn epc(field: &str, value: &str) -> Result<String, ApiError> {
    if value.is_empty()
        || value.len() > MAX_NAME_LEN
        || !value.chars().all(|c| c.is_ascii_graphic())
    {
        return Err(ApiError::invalid(format!(
            "{field} must be 1 to {MAX_NAME_LEN} printable ASCII characters without spaces, got {value:?}"
        )));
    }
    Ok(value.to_owned())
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

pub fn positive(field: &str, value: f64) -> Result<f64, ApiError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ApiError::invalid(format!(
            "{field} must be a positive number, got {value}"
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
    fn names_are_trimmed_and_bounded() {
        assert_eq!(name("n", "  hall ").unwrap(), "hall");
        assert!(name("n", "   ").is_err());
        assert!(name("n", &"x".repeat(MAX_NAME_LEN + 1)).is_err());
    }

    #[test]
    fn epcs_are_printable() {
        assert!(epc("e", "E2801190A5021F80055817CA").is_ok());
        assert!(epc("e", "E280 1190").is_err());
        assert!(epc("e", "").is_err());
    }
}
