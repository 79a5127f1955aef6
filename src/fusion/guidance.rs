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
}

/// An answer older than this is said with its age: a live track is re-heard every window
/// (about a second), so three seconds of silence is worth saying.
pub const STALE_AFTER_S: f64 = 3.0;

/// A landmark this close is "at"; farther (up to the plan's 1.5 m) it is "near".
pub const AT_LANDMARK_M: f64 = 0.5;

fn normalise_deg(angle: f64) -> f64 {
    let wrapped = angle.rem_euclid(360.0);
    if wrapped > 180.0 {
        wrapped - 360.0
    } else {
        wrapped
    }
}

/// Directions from a person at (`from_x`, `from_y`) facing `heading_deg` to (`x`, `y`).
pub fn guide(x: f64, y: f64, from_x: f64, from_y: f64, heading_deg: f64) -> Guidance {
    let (dx, dy) = (x - from_x, y - from_y);
    let distance_m = dx.hypot(dy);
    let bearing_deg = normalise_deg(dx.atan2(dy).to_degrees() - heading_deg);
    let hour = (bearing_deg / 30.0).round().rem_euclid(12.0) as u8;
    let clock = if hour == 0 { 12 } else { hour };
    Guidance {
        distance_m,
        bearing_deg,
        clock,
    }
}

/// What is known of an object for saying where it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Situation<'a> {
    pub name: &'a str,
    /// The floor plan's zone that holds the fix.
    pub zone: Option<&'a str>,
    /// The nearest landmark within reach of the words "near the", with its distance, m.
    pub near: Option<(&'a str, f64)>,
    /// Directions from the person, when they said where they are.
    pub directions: Option<&'a Guidance>,
    /// The answer's 68% error radius, m.
    pub error_m: f64,
    /// Seconds since the newest evidence behind the answer.
    pub age_s: f64,
}

/// "the sofa", but "my desk" and "Anna's desk" as they are.
fn with_article(name: &str) -> String {
    let lower = name.to_lowercase();
    let has_one = ["the ", "a ", "an ", "my ", "our ", "your "]
        .iter()
        .any(|a| lower.starts_with(a))
        || lower.contains("'s ");
    if has_one {
        name.to_owned()
    } else {
        format!("the {name}")
    }
}

fn plural(n: i64, unit: &str) -> String {
    if n == 1 {
        format!("1 {unit}")
    } else {
        format!("{n} {unit}s")
    }
}

/// A length as a person says it: tens of centimetres below three quarters of a metre ("half a
/// metre" for 50), whole metres above.
pub fn speak_length(m: f64) -> String {
    if m < 0.75 {
        let cm = ((m * 10.0).round() as i64 * 10).max(10);
        if cm == 50 {
            "half a metre".to_owned()
        } else {
            format!("{cm} centimetres")
        }
    } else {
        plural(m.round() as i64, "metre")
    }
}

/// An age in the largest whole unit that fits: seconds, minutes, hours or days.
pub fn speak_age(age_s: f64) -> String {
    let s = age_s.max(0.0).round() as i64;
    match s {
        0..60 => plural(s, "second"),
        60..3_600 => plural((age_s / 60.0).round() as i64, "minute"),
        3_600..86_400 => plural((age_s / 3_600.0).round() as i64, "hour"),
        _ => plural((age_s / 86_400.0).round() as i64, "day"),
    }
}

/// The sentence a screen reader speaks: where (zone, landmark), which way (distance and clock
/// hour), how sure (the error, rounded) and, when stale, how old, in whole speakable numbers:
/// "guitar: in the living room, near the sofa, 2 metres at 2 o'clock, within about half a
/// metre, seen 5 seconds ago".
pub fn phrase(s: &Situation) -> String {
    let mut parts = Vec::new();
    if let Some(zone) = s.zone {
        parts.push(format!("in {}", with_article(zone)));
    }
    if let Some((landmark, d)) = s.near {
        let word = if d <= AT_LANDMARK_M { "at" } else { "near" };
        parts.push(format!("{word} {}", with_article(landmark)));
    }
    if let Some(g) = s.directions {
        if g.distance_m < WITHIN_REACH_M {
            parts.push("within reach".to_owned());
        } else {
            parts.push(format!(
                "{} at {} o'clock",
                speak_length(g.distance_m),
                g.clock
            ));
        }
    }
    if s.error_m.is_finite() {
        parts.push(format!("within about {}", speak_length(s.error_m)));
    }
    if s.age_s >= STALE_AFTER_S {
        parts.push(format!("seen {} ago", speak_age(s.age_s)));
    }
    format!("{}: {}", s.name, parts.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_directions() {
        #[rustfmt::skip]
        let cases = [
            // (x, y, from, heading, distance, bearing, clock) — hand computed
            (0.0, 2.0, (0.0, 0.0), 0.0, 2.0, 0.0, 12),
            (2.0, 0.0, (0.0, 0.0), 0.0, 2.0, 90.0, 3),
            (0.0, -1.0, (0.0, 0.0), 0.0, 1.0, 180.0, 6),
            (-3.0, 0.0, (0.0, 0.0), 0.0, 3.0, -90.0, 9),
            // facing +x, an object straight along +y is on the left
            (0.0, 2.0, (0.0, 0.0), 90.0, 2.0, -90.0, 9),
            // 60 degrees right of ahead is 2 o'clock; distance sqrt(3^2 + (sqrt 3)^2) = sqrt 12
            (3.0, 3f64.sqrt(), (0.0, 0.0), 0.0, 12f64.sqrt(), 60.0, 2),
            (0.1, 0.1, (0.0, 0.0), 0.0, 0.02f64.sqrt(), 45.0, 2),
        ];
        for (x, y, (fx, fy), heading, distance, bearing, clock) in cases {
            let g = guide(x, y, fx, fy, heading);
            assert!((g.distance_m - distance).abs() < 1e-9, "{g:?}");
            assert!((g.bearing_deg - bearing).abs() < 1e-9, "{g:?}");
            assert_eq!(g.clock, clock, "{g:?}");
        }
    }

    #[test]
    fn speakable_numbers() {
        #[rustfmt::skip]
        let lengths = [(0.02, "10 centimetres"), (0.26, "30 centimetres"), (0.46, "half a metre"),
            (0.74, "70 centimetres"), (0.8, "1 metre"), (1.49, "1 metre"), (2.1, "2 metres"), (3.5, "4 metres")];
        for (m, said) in lengths {
            assert_eq!(speak_length(m), said, "{m}");
        }
        #[rustfmt::skip]
        let ages = [(0.4, "0 seconds"), (1.2, "1 second"), (59.4, "59 seconds"), (61.0, "1 minute"),
            (150.0, "3 minutes"), (7_200.0, "2 hours"), (200_000.0, "2 days")];
        for (s, said) in ages {
            assert_eq!(speak_age(s), said, "{s}");
        }
    }

    #[test]
    fn the_whole_phrase() {
        // the example
        let g = Guidance {
            distance_m: 2.1,
            bearing_deg: 60.0,
            clock: 2,
        };
        let full = Situation {
            name: "guitar",
            zone: Some("living room"),
            near: Some(("sofa", 0.3)),
            directions: Some(&g),
            error_m: 0.46,
            age_s: 5.2,
        };
        assert_eq!(
            phrase(&full),
            "guitar: in the living room, at the sofa, 2 metres at 2 o'clock, within about half a metre, seen 5 seconds ago"
        );
        let fresh = Situation {
            near: Some(("Anna's desk", 1.2)),
            age_s: 0.5,
            ..full
        };
        assert_eq!(
            phrase(&fresh),
            "guitar: in the living room, near Anna's desk, 2 metres at 2 o'clock, within about half a metre"
        );
        let close = Guidance {
            distance_m: 0.2,
            ..g
        };
        let bare = Situation {
            zone: None,
            near: None,
            directions: Some(&close),
            error_m: 1.04,
            age_s: 0.0,
            ..full
        };
        assert_eq!(phrase(&bare), "guitar: within reach, within about 1 metre");
        let nowhere = Situation {
            directions: None,
            ..bare
        };
        assert_eq!(phrase(&nowhere), "guitar: within about 1 metre");
    }
}
