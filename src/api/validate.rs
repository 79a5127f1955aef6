//! Field checks shared by the handlers; each error names the field and says what to fix.

use utoipa::openapi::schema::{
    Array, ArrayBuilder, Object, ObjectBuilder, Schema, SchemaType, Type,
};
use utoipa::openapi::{Ref, RefOr};
use utoipa::{PartialSchema, ToSchema};

use super::problem::ApiError;
use crate::rfid;
use crate::tracking::checks;
pub use crate::tracking::checks::shown;

/// RSSI bounds: finite and in [-120, 0] dBm (defined with the RFID core).
pub use crate::rfid::{RSSI_MAX_DBM, RSSI_MIN_DBM};
/// Longest name we accept.
pub const MAX_NAME_LEN: usize = 128;

/// The white space `str::trim` removes, spelled out for the schema's patterns: regex engines
/// disagree on what `\s` holds.
const WHITE_SPACE: &str =
    r"\t\n\u000B\u000C\r \u0085\u00A0\u1680\u2000-\u200A\u2028\u2029\u202F\u205F\u3000";
/// Control characters (`char::is_control`), which names may not hold.
const CONTROL: &str = r"\u0000-\u001F\u007F-\u009F";

/// A name as the schema states it: at most `MAX_NAME_LEN` characters, none of them a control
/// character, and at least one that is not white space.
pub struct Name;

/// An EPC as the schema states it: 1 to `MAX_EPC_HEX_DIGITS` hex digits, optionally grouped by
/// '-', ':', spaces or tabs, with white space around.
pub struct Epc;

impl PartialSchema for Name {
    fn schema() -> RefOr<Schema> {
        let pattern = format!("^[^{CONTROL}]*[^{CONTROL}{WHITE_SPACE}][^{CONTROL}]*$");
        ObjectBuilder::new()
            .schema_type(Type::String)
            .max_length(Some(MAX_NAME_LEN))
            .pattern(Some(pattern))
            .into()
    }
}

impl PartialSchema for Epc {
    fn schema() -> RefOr<Schema> {
        let pattern = format!(
            "^[{WHITE_SPACE}]*(?:[-: \\t]*[0-9A-Fa-f]){{1,{}}}[-: \\t]*[{WHITE_SPACE}]*$",
            rfid::MAX_EPC_HEX_DIGITS
        );
        ObjectBuilder::new()
            .schema_type(Type::String)
            .pattern(Some(pattern))
            .into()
    }
}

/// One or more EPCs, each once.
pub fn epc_list() -> Array {
    ArrayBuilder::new()
        .items(Ref::from_schema_name("Epc"))
        .min_items(Some(1))
        .unique_items(true)
        .build()
}

/// A non-empty list of `item`s, for request bodies that are arrays.
pub fn non_empty_list(item: &str) -> RefOr<Schema> {
    ArrayBuilder::new()
        .items(Ref::from_schema_name(item))
        .min_items(Some(1))
        .into()
}

/// RSSI per reader name: a number of dBm, or null for not heard.
pub fn rssi_map() -> Object {
    map_of_numbers(RSSI_MIN_DBM, RSSI_MAX_DBM, false)
}

/// The standard deviation of each reader's RSSI in dB (null: unknown); the map may be null.
pub fn rssi_std_map() -> Object {
    map_of_numbers(0.0, super::rules::MAX_RSSI_STD_DB, true)
}

fn map_of_numbers(min: f64, max: f64, nullable: bool) -> Object {
    let value = ObjectBuilder::new()
        .schema_type(SchemaType::from_iter([Type::Number, Type::Null]))
        .minimum(Some(min))
        .maximum(Some(max));
    let kind = if nullable {
        SchemaType::from_iter([Type::Object, Type::Null])
    } else {
        SchemaType::Type(Type::Object)
    };
    ObjectBuilder::new()
        .schema_type(kind)
        .additional_properties(Some(value))
        .build()
}

impl ToSchema for Name {}
impl ToSchema for Epc {}

/// A name: trimmed, not empty, at most `MAX_NAME_LEN` characters as given, no control
/// characters.
pub fn name(field: &str, value: &str) -> Result<String, ApiError> {
    if value.chars().count() > MAX_NAME_LEN {
        return Err(ApiError::invalid(format!(
            "{field} is longer than {MAX_NAME_LEN} characters"
        )));
    }
    if value.chars().any(char::is_control) {
        return Err(ApiError::invalid(format!(
            "{field} must not hold control characters"
        )));
    }
    let trimmed = value.trim();
    if trimmed.is_empty() {
        return Err(ApiError::invalid(format!("{field} must not be empty")));
    }
    Ok(trimmed.to_owned())
}

/// Longest MQTT topic a device may name; MQTT allows 65535 bytes, no reader needs a tenth.
pub const MAX_MQTT_TOPIC_LEN: usize = 256;

/// A topic a reader publishes to: MQTT's rules for a topic name (no wildcards, no NUL, not
/// empty), and no control characters or surrounding spaces, which are typing mistakes.
pub fn mqtt_topic(field: &str, value: &str) -> Result<String, ApiError> {
    if value.is_empty() || value.len() > MAX_MQTT_TOPIC_LEN {
        return Err(ApiError::invalid(format!(
            "{field} must be 1 to {MAX_MQTT_TOPIC_LEN} bytes long"
        )));
    }
    if value.contains(['+', '#']) {
        return Err(ApiError::invalid(format!(
            "{field} names the one topic the reader publishes to: it cannot hold the wildcards + or #"
        )));
    }
    if value.chars().any(char::is_control) || value.trim() != value {
        return Err(ApiError::invalid(format!(
            "{field} must not hold control characters or start or end with a space"
        )));
    }
    Ok(value.to_owned())
}

/// An EPC in its canonical spelling (upper-case hex, separators stripped), so that every
/// spelling of one tag matches.
pub fn epc(field: &str, value: &str) -> Result<String, ApiError> {
    checks::epc(field, value).map_err(ApiError::invalid)
}

/// A reading's or frame's time, refused when it is further ahead of the server's clock than
/// drift explains ([`checks::not_future`]).
pub fn not_future(field: &str, timestamp_ms: i64, now_ms: i64) -> Result<i64, ApiError> {
    checks::not_future(field, timestamp_ms, now_ms).map_err(ApiError::invalid)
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
            "{field} must be between {} and {}, got {}",
            shown(min),
            shown(max),
            shown(value)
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
    checks::rssi(field, value).map_err(ApiError::invalid)
}

/// The widest Doppler shift readers report, Hz: Impinj's 16-bit field in 1/16 Hz steps.
pub const MAX_DOPPLER_HZ: f64 = 2048.0;

pub fn doppler(field: &str, value: f64) -> Result<f64, ApiError> {
    in_range(field, value, -MAX_DOPPLER_HZ, MAX_DOPPLER_HZ)
}

/// The largest backscatter phase taken, radians: 2π rounded up, so every reader's [0, 2π)
/// fits and the schema can state the bound as a short literal.
pub const MAX_PHASE_RAD: f64 = 6.3;

pub fn phase(field: &str, value: f64) -> Result<f64, ApiError> {
    in_range(field, value, 0.0, MAX_PHASE_RAD)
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

/// An integer as JSON Schema counts them: `37` and `37.0` alike (serde takes only the first).
fn integer<'de, T, D>(number: serde_json::Number) -> Result<T, D::Error>
where
    T: TryFrom<i64>,
    D: serde::Deserializer<'de>,
{
    use serde::de::Error;
    /// 2^63: every whole `f64` below it in magnitude is an `i64`.
    const I64_LIMIT: f64 = 9_223_372_036_854_775_808.0;
    let whole = number.as_i64().or_else(|| {
        number
            .as_f64()
            .filter(|v| v.fract() == 0.0 && v.abs() < I64_LIMIT)
            .map(|v| v as i64)
    });
    let whole = whole.ok_or_else(|| D::Error::custom(format!("{number} is not an integer")))?;
    T::try_from(whole).map_err(|_| D::Error::custom(format!("{whole} is out of range")))
}

/// `deserialize_with` for an integer field that JSON may spell `37.0`.
pub fn whole<'de, T, D>(deserializer: D) -> Result<T, D::Error>
where
    T: TryFrom<i64>,
    D: serde::Deserializer<'de>,
{
    let number: serde_json::Number = serde::Deserialize::deserialize(deserializer)?;
    integer::<T, D>(number)
}

/// `deserialize_with` for an optional integer field (with `#[serde(default)]`).
pub fn whole_opt<'de, T, D>(deserializer: D) -> Result<Option<T>, D::Error>
where
    T: TryFrom<i64>,
    D: serde::Deserializer<'de>,
{
    let number: Option<serde_json::Number> = serde::Deserialize::deserialize(deserializer)?;
    number.map(integer::<T, D>).transpose()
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

    #[derive(Debug, serde::Deserialize)]
    struct Counts {
        #[serde(deserialize_with = "whole")]
        n: u32,
        #[serde(default, deserialize_with = "whole_opt")]
        k: Option<i64>,
    }

    #[test]
    fn integers_may_be_spelled_as_whole_floats() {
        let parsed: Counts = serde_json::from_str(r#"{"n": 37.0, "k": 4}"#).unwrap();
        assert_eq!((parsed.n, parsed.k), (37, Some(4)));
        let parsed: Counts = serde_json::from_str(r#"{"n": 1, "k": null}"#).unwrap();
        assert_eq!(parsed.k, None);
        let parsed: Counts = serde_json::from_str(r#"{"n": 1}"#).unwrap();
        assert_eq!(parsed.k, None);
        assert!(serde_json::from_str::<Counts>(r#"{"n": 37.5}"#).is_err());
        assert!(serde_json::from_str::<Counts>(r#"{"n": -1}"#).is_err());
        assert!(serde_json::from_str::<Counts>(r#"{"n": 1e300}"#).is_err());
        assert!(serde_json::from_str::<Counts>(r#"{"n": "1"}"#).is_err());
    }

    #[test]
    fn huge_numbers_are_shown_in_exponent_form() {
        let refused = in_range("from_x", 1e308, -1e4, 1e4)
            .unwrap_err()
            .to_string();
        assert_eq!(
            refused,
            "from_x must be between -10000 and 10000, got 1e308"
        );
        assert_eq!(shown(2.5), "2.5");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(1e-9), "1e-9");
        assert_eq!(shown(f64::INFINITY), "inf");
    }

    /// The schema's patterns say what the checks do.
    #[test]
    fn patterns_match_the_checks() {
        let pattern = |schema: RefOr<Schema>| match schema {
            RefOr::T(Schema::Object(object)) => object.pattern.unwrap(),
            _ => unreachable!("an object schema"),
        };
        let name_pattern = pattern(Name::schema());
        assert!(name_pattern.contains(r"\u3000"), "{name_pattern}");
        let epc_pattern = pattern(Epc::schema());
        assert!(epc_pattern.contains("{1,128}"), "{epc_pattern}");
        assert!(epc_pattern.contains(r"[-: \t]"), "{epc_pattern}");
    }

    #[test]
    fn names_are_trimmed_and_bounded() {
        assert_eq!(name("n", "  hall ").unwrap(), "hall");
        assert!(name("n", "   ").is_err());
        assert!(name("n", "a\u{1c}b").is_err());
        assert!(name("n", &format!(" {}", "x".repeat(MAX_NAME_LEN))).is_err());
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
