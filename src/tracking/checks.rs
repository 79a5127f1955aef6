//! The checks a reading passes before it enters the tracker, whichever way it came (REST, an
//! Impinj IoT webhook, MQTT), so that every way in refuses the same input in the same words. Each message names the field;
//! the layer that calls wraps it in its own error.

use super::{MAX_CLOCK_AHEAD_MS, is_future_dated};
use crate::rfid::{self, RSSI_MAX_DBM, RSSI_MIN_DBM};

/// Magnitudes from which a number in a message is written in exponent form, so that 1e308 is not
/// spelled out in 309 digits.
const PLAIN_MAX: f64 = 1e9;
const PLAIN_MIN: f64 = 1e-6;

/// A number as a message shows it: plain when readable, in exponent form when huge or tiny.
pub fn shown(value: f64) -> String {
    let magnitude = value.abs();
    if magnitude != 0.0 && value.is_finite() && !(PLAIN_MIN..PLAIN_MAX).contains(&magnitude) {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

/// The EPC in its canonical spelling (upper-case hex, no separators).
pub fn epc(field: &str, value: &str) -> Result<String, String> {
    rfid::normalize_epc(value).map_err(|error| format!("{field}: {error}, got {value:?}"))
}

pub fn rssi(field: &str, value: f64) -> Result<f64, String> {
    if rfid::is_plausible_rssi_dbm(value) {
        Ok(value)
    } else {
        Err(format!(
            "{field} must be an RSSI in dBm between {RSSI_MIN_DBM} and {RSSI_MAX_DBM}, got {}",
            shown(value)
        ))
    }
}

/// A reading's or frame's time, refused when it is further ahead of the server's clock than
/// drift explains: a fix dated in the future would outrank every present one.
pub fn not_future(field: &str, timestamp_ms: i64, now_ms: i64) -> Result<i64, String> {
    if is_future_dated(timestamp_ms, now_ms) {
        let ahead_s = (timestamp_ms - now_ms) as f64 / 1000.0;
        Err(format!(
            "{field} is {ahead_s:.0} s ahead of the server's clock; at most {} s is allowed (is the sender's clock set?)",
            MAX_CLOCK_AHEAD_MS / 1000
        ))
    } else {
        Ok(timestamp_ms)
    }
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
        assert_eq!(
            rssi("x", -1e300).unwrap_err(),
            "x must be an RSSI in dBm between -120 and 0, got -1e300"
        );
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
            refused.starts_with("readings[3].timestamp is 5 s ahead"),
            "{refused}"
        );
        assert!(not_future("t", i64::MAX, now).is_err());
    }

    #[test]
    fn epcs_are_named_with_what_was_sent() {
        assert_eq!(epc("epc", "30-08 ab").unwrap(), "3008AB");
        let refused = epc("[2].epcHex", "xyz").unwrap_err();
        assert!(refused.starts_with("[2].epcHex: "), "{refused}");
        assert!(refused.ends_with("got \"xyz\""), "{refused}");
    }
}
