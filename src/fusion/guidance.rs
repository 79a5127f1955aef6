//! Directions to an object for a person: distance, bearing, clock face and a spoken phrase.
//!
//! Headings are compass-like in the site frame: 0 degrees faces +y (along the site's length),
//! 90 degrees faces +x, clockwise seen from above (z up).

use serde::Serialize;

/// Closer than this the object is within arm's reach and a direction no longer helps.
pub const WITHIN_REACH_M: f64 = 0.3;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Guidance {
    pub distance_m: f64,
    /// Direction of the object relative to the heading, in (-180, 180], clockwise positive.
    pub bearing_deg: f64,
    /// The bearing as an hour on a clock face, 12 = straight ahead.
    pub clock: u8,
    /// A short sentence for a screen reader.
    pub phrase: String,
}

fn normalise_deg(angle: f64) -> f64 {
    let wrapped = angle.rem_euclid(360.0);
    if wrapped > 180.0 {
        wrapped - 360.0
    } else {
        wrapped
    }
}

/// Directions from a person at (`from_x`, `from_y`) facing `heading_deg` to `name` at (`x`, `y`).
pub fn guide(name: &str, x: f64, y: f64, from_x: f64, from_y: f64, heading_deg: f64) -> Guidance {
    let (dx, dy) = (x - from_x, y - from_y);
    let distance_m = dx.hypot(dy);
    let bearing_deg = normalise_deg(dx.atan2(dy).to_degrees() - heading_deg);
    let hour = (bearing_deg / 30.0).round().rem_euclid(12.0) as u8;
    let clock = if hour == 0 { 12 } else { hour };
    let phrase = if distance_m < WITHIN_REACH_M {
        format!("{name}: within reach")
    } else {
        let unit = if (distance_m * 10.0).round() == 10.0 {
            "metre"
        } else {
            "metres"
        };
        format!("{name}: {distance_m:.1} {unit}, at {clock} o'clock")
    };
    Guidance {
        distance_m,
        bearing_deg,
        clock,
        phrase,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_directions() {
        #[rustfmt::skip]
        let cases = [
            // (x, y, from, heading, distance, bearing, clock, phrase) — hand computed
            (0.0, 2.0, (0.0, 0.0), 0.0, 2.0, 0.0, 12, "guitar: 2.0 metres, at 12 o'clock"),
            (2.0, 0.0, (0.0, 0.0), 0.0, 2.0, 90.0, 3, "guitar: 2.0 metres, at 3 o'clock"),
            (0.0, -1.0, (0.0, 0.0), 0.0, 1.0, 180.0, 6, "guitar: 1.0 metre, at 6 o'clock"),
            (-3.0, 0.0, (0.0, 0.0), 0.0, 3.0, -90.0, 9, "guitar: 3.0 metres, at 9 o'clock"),
            // facing +x, an object straight along +y is on the left
            (0.0, 2.0, (0.0, 0.0), 90.0, 2.0, -90.0, 9, "guitar: 2.0 metres, at 9 o'clock"),
            // 60 degrees right of ahead is 2 o'clock; distance sqrt(3^2 + (sqrt 3)^2) = sqrt 12
            (3.0, 3f64.sqrt(), (0.0, 0.0), 0.0, 12f64.sqrt(), 60.0, 2, "guitar: 3.5 metres, at 2 o'clock"),
            (0.1, 0.1, (0.0, 0.0), 0.0, 0.02f64.sqrt(), 45.0, 2, "guitar: within reach"),
        ];
        for (x, y, (fx, fy), heading, distance, bearing, clock, phrase) in cases {
            let g = guide("guitar", x, y, fx, fy, heading);
            assert!((g.distance_m - distance).abs() < 1e-9, "{g:?}");
            assert!((g.bearing_deg - bearing).abs() < 1e-9, "{g:?}");
            assert_eq!(g.clock, clock, "{g:?}");
            assert_eq!(g.phrase, phrase);
        }
    }
}
