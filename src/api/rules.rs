//! Bounds and checks applied by more than one handler: a resource's own and the site import.
//! The schema states the same bounds (utoipa takes literals only); schemathesis in CI holds the
//! two together.

use std::collections::BTreeMap;

use super::problem::{ApiError, ApiResult};
use super::settings::{MAX_K, MIN_K};
use super::validate;
use crate::store::{Site, Window};

/// Shortest side of a site: a floor under 10 cm across cannot hold a reader and a tag apart.
pub const MIN_SIDE_M: f64 = 0.1;
/// Longest side of a site, and largest fixed delta: 10 km is beyond any indoor floor, so a
/// larger value is a unit mistake (millimetres for metres).
pub const MAX_SIDE_M: f64 = 10_000.0;
/// Smallest fixed RoS half-width: 1 cm is finer than any fix, vision's included.
pub const MIN_DELTA_M: f64 = 0.01;
/// Shortest reading window: a window must span some time to average anything.
pub const MIN_WINDOW_MS: i64 = 1;
/// Longest reading window: 10 minutes. Readings are averaged over the window, so a longer one
/// would place a tag where it was minutes ago.
pub const MAX_WINDOW_MS: i64 = 600_000;
/// The RSSI standing for "not heard" in `fill` mode unless given: the paper's -90 dBm.
pub const DEFAULT_RSSI_DBM: f64 = -90.0;
/// Neighbours averaged unless given: the paper's k = 4.
pub const DEFAULT_K: i64 = 4;
/// Reading window unless given: the paper holds each reading window for 1 s.
pub const DEFAULT_WINDOW_MS: i64 = 1000;

/// The paper's detector window: 32 x 80 pixels, an upright guitar at a few metres.
pub const DEFAULT_WINDOW: Window = Window {
    width: 32,
    height: 80,
};
/// HOG blocks of 16 px at a stride of 8 px need windows of 16 + 8n pixels.
pub const WINDOW_STEP_PX: u32 = 8;
/// Smallest window side: one HOG block.
pub const MIN_WINDOW_SIDE_PX: u32 = 16;
/// Largest window side: beyond this a window's HOG descriptor makes training and detection
/// slow for no gain in what a 640x480 frame can show.
pub const MAX_WINDOW_SIDE_PX: u32 = 512;
/// Bounds on an object's size in metres: from a 1 cm tag carrier to a 100 m structure.
pub const MIN_OBJECT_SIDE_M: f64 = 0.01;
pub const MAX_OBJECT_SIDE_M: f64 = 100.0;

/// Metres per depth unit unless given: the Kinect SDK reports depth in millimetres.
pub const DEFAULT_DEPTH_SCALE_M: f64 = 0.001;
/// Depth units from a micrometre to a metre: beyond both, no sensor's 16-bit range makes sense.
pub const MIN_DEPTH_SCALE_M: f64 = 1e-6;
pub const MAX_DEPTH_SCALE_M: f64 = 1.0;
/// Smallest image side accepted: one HOG block (16 px), below which nothing can be detected.
pub const MIN_IMAGE_SIDE_PX: u32 = 16;
/// Largest image side accepted; beyond any RGB-D sensor we know of.
pub const MAX_IMAGE_SIDE_PX: u32 = 4096;

/// Largest standard deviation of a reader's RSSI at a point: the whole span of RSSI a reader
/// reports (-120 to 0 dBm) is 120 dB.
pub const MAX_RSSI_STD_DB: f64 = 120.0;

/// Float noise a script's arithmetic adds to a coordinate on the site's edge (2.4000000000000004
/// on a 2.4 m side); within it a coordinate is clamped onto the site rather than refused.
pub const EDGE_TOLERANCE_M: f64 = 0.001;

/// A site's settings, all of them.
/// The tracker's RSSI change threshold bounds, dB: below 0.5 dB every read is motion, above
/// 30 dB nothing short of leaving the room is.
pub const MIN_CHANGE_DB: f64 = 0.5;
pub const MAX_CHANGE_DB: f64 = 30.0;

pub fn check_site(site: &Site) -> ApiResult<()> {
    validate::name("name", &site.name)?;
    validate::in_range("width_m", site.width_m, MIN_SIDE_M, MAX_SIDE_M)?;
    validate::in_range("length_m", site.length_m, MIN_SIDE_M, MAX_SIDE_M)?;
    validate::rssi("default_rssi_dbm", site.default_rssi_dbm)?;
    validate::int_in_range("k", site.k, MIN_K, MAX_K)?;
    validate::int_in_range("window_ms", site.window_ms, MIN_WINDOW_MS, MAX_WINDOW_MS)?;
    if let Some(delta) = site.delta_m {
        validate::in_range("delta_m", delta, MIN_DELTA_M, MAX_SIDE_M)?;
    }
    if let Some(change) = site.change_db {
        validate::in_range("change_db", change, MIN_CHANGE_DB, MAX_CHANGE_DB)?;
    }
    Ok(())
}

/// A coordinate on a site side of `side_m`: within [0, side], or within `EDGE_TOLERANCE_M`
/// outside it and then clamped onto the edge.
pub fn on_site(field: &str, value: f64, side_m: f64) -> ApiResult<f64> {
    let value = validate::in_range(field, value, -EDGE_TOLERANCE_M, side_m + EDGE_TOLERANCE_M)
        .map_err(|_| {
            ApiError::invalid(format!(
                "{field} must be on the site, between 0 and {side_m} m, got {}",
                validate::shown(value)
            ))
        })?;
    Ok(value.clamp(0.0, side_m))
}

/// A detector window: each side a multiple of the HOG stride within the bounds.
pub fn window(width: u32, height: u32, at: &str) -> ApiResult<Window> {
    for (field, value) in [("width", width), ("height", height)] {
        if !(MIN_WINDOW_SIDE_PX..=MAX_WINDOW_SIDE_PX).contains(&value)
            || value % WINDOW_STEP_PX != 0
        {
            return Err(ApiError::invalid(format!(
                "{at}window.{field} must be a multiple of {WINDOW_STEP_PX} between {MIN_WINDOW_SIDE_PX} and {MAX_WINDOW_SIDE_PX} pixels, got {value}"
            )));
        }
    }
    Ok(Window { width, height })
}

/// An object's width or height in metres.
pub fn object_side(field: &str, value: f64) -> ApiResult<f64> {
    validate::in_range(field, value, MIN_OBJECT_SIDE_M, MAX_OBJECT_SIDE_M)
}

/// A camera image's width or height in pixels.
pub fn image_side(field: &str, value: u32) -> ApiResult<u32> {
    validate::int_in_range(
        field,
        i64::from(value),
        i64::from(MIN_IMAGE_SIDE_PX),
        i64::from(MAX_IMAGE_SIDE_PX),
    )?;
    Ok(value)
}

/// A camera's metres per depth unit.
pub fn depth_scale(field: &str, value: f64) -> ApiResult<f64> {
    validate::in_range(field, value, MIN_DEPTH_SCALE_M, MAX_DEPTH_SCALE_M)
}

/// A fingerprint's per-reader values and sample count, as a create, an import and a site
/// import all take them. `at` names the fingerprint in messages ("" or "[3]."), and
/// `unknown_reader` says what to do about a reader the site lacks (`None` when it has it).
pub fn check_fingerprint_values(
    at: &str,
    rssi: &BTreeMap<String, Option<f64>>,
    rssi_std: Option<&BTreeMap<String, Option<f64>>>,
    samples: Option<i64>,
    unknown_reader: impl Fn(&str) -> Option<String>,
) -> ApiResult<()> {
    let check_map = |field: &str, map: &BTreeMap<String, Option<f64>>, is_rssi: bool| {
        for (reader, value) in map {
            if let Some(hint) = unknown_reader(reader) {
                return Err(ApiError::invalid(format!("{at}{field}: {hint}")));
            }
            let Some(value) = value else { continue };
            let field = format!("{at}{field}.{reader}");
            if is_rssi {
                validate::rssi(&field, *value)?;
            } else {
                validate::in_range(&field, *value, 0.0, MAX_RSSI_STD_DB)?;
            }
        }
        Ok(())
    };
    check_map("rssi", rssi, true)?;
    if let Some(std) = rssi_std {
        check_map("rssi_std", std, false)?;
    }
    if let Some(samples) = samples {
        validate::int_in_range(&format!("{at}samples"), samples, 0, i64::from(u32::MAX))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_noise_on_the_edge_is_clamped() {
        assert_eq!(on_site("x", 2.4000000000000004, 2.4).unwrap(), 2.4);
        assert_eq!(on_site("x", -0.0005, 2.4).unwrap(), 0.0);
        assert_eq!(on_site("x", 1.2, 2.4).unwrap(), 1.2);
    }

    #[test]
    fn beyond_a_millimetre_outside_is_refused() {
        let refused = on_site("[3].x", 2.402, 2.4).unwrap_err().to_string();
        assert!(
            refused.starts_with("[3].x must be on the site"),
            "{refused}"
        );
        assert!(on_site("x", -0.002, 2.4).is_err());
        assert!(on_site("x", f64::NAN, 2.4).is_err());
    }

    #[test]
    fn windows_follow_the_hog_stride() {
        assert_eq!(window(32, 80, "").unwrap(), DEFAULT_WINDOW);
        assert!(window(33, 80, "").is_err());
        assert!(window(8, 80, "").is_err());
        assert!(window(32, 520, "").is_err());
    }
}
