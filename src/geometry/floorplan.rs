//! A site's floor plan from GeoJSON in site metres: walls (LineStrings), named zones (Polygons)
//! and named landmarks (Points), and the two questions a location answer asks of it: which zone
//! holds a point, and which landmark is near it.
//!
//! Plain data in, plain data out: the caller hands over parsed JSON and the site's size.

use serde_json::Value;

use super::GeometryError;

/// How far a landmark may be from a fix and still be "near" it: about an arm's length and a
/// step, and more than a fused fix's error, so the word is true most of the time.
pub const NEAR_LANDMARK_M: f64 = 1.5;

/// Most features a plan may have: a home has tens; thousands are a mistake or an attack.
pub const MAX_FEATURES: usize = 2_000;

/// Slack on "inside the site" and "ring closed", for coordinates that went through decimals.
const TOLERANCE_M: f64 = 1e-6;

/// A point on the floor, metres in the site frame.
pub type Point2 = [f64; 2];

#[derive(Debug, Clone, PartialEq)]
pub struct Zone {
    pub name: String,
    /// The outer ring first, then holes; each ring closed (first point repeated last).
    pub rings: Vec<Vec<Point2>>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Landmark {
    pub name: String,
    pub x: f64,
    pub y: f64,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct FloorPlan {
    pub walls: Vec<Vec<Point2>>,
    pub zones: Vec<Zone>,
    pub landmarks: Vec<Landmark>,
}

fn bad(at: impl Into<String>, problem: impl Into<String>) -> GeometryError {
    GeometryError::BadFloorPlan {
        at: at.into(),
        problem: problem.into(),
    }
}

fn position(at: &str, value: &Value) -> Result<Point2, GeometryError> {
    let items = value
        .as_array()
        .ok_or_else(|| bad(at, "a position must be an array [x, y]"))?;
    if !(2..=3).contains(&items.len()) {
        return Err(bad(at, "a position must be [x, y] or [x, y, z]"));
    }
    let mut xy = [0.0; 2];
    for (i, slot) in xy.iter_mut().enumerate() {
        *slot = items[i]
            .as_f64()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(format!("{at}[{i}]"), "must be a finite number of metres"))?;
    }
    Ok(xy)
}

fn positions(at: &str, value: &Value) -> Result<Vec<Point2>, GeometryError> {
    value
        .as_array()
        .ok_or_else(|| bad(at, "must be an array of positions"))?
        .iter()
        .enumerate()
        .map(|(i, p)| position(&format!("{at}[{i}]"), p))
        .collect()
}

fn close_enough(a: Point2, b: Point2) -> bool {
    (a[0] - b[0]).abs() <= TOLERANCE_M && (a[1] - b[1]).abs() <= TOLERANCE_M
}

/// A feature's `properties.name`, trimmed; `None` when absent.
fn feature_name(at: &str, feature: &Value) -> Result<Option<String>, GeometryError> {
    match feature.get("properties").and_then(|p| p.get("name")) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::String(name)) if !name.trim().is_empty() => Ok(Some(name.trim().to_owned())),
        Some(_) => Err(bad(
            format!("{at}.properties.name"),
            "must be a non-empty string",
        )),
    }
}

/// Parses a FeatureCollection: its structure, closed rings and unique names. Whether it fits
/// the site is [`FloorPlan::check_inside`], so a stored plan still loads after a site shrinks.
pub fn parse(value: &Value) -> Result<FloorPlan, GeometryError> {
    if value.get("type").and_then(Value::as_str) != Some("FeatureCollection") {
        return Err(bad("type", "must be \"FeatureCollection\""));
    }
    let features = value
        .get("features")
        .and_then(Value::as_array)
        .ok_or_else(|| bad("features", "must be an array of features"))?;
    if features.len() > MAX_FEATURES {
        return Err(bad(
            "features",
            format!("holds {} features; at most {MAX_FEATURES}", features.len()),
        ));
    }
    let mut plan = FloorPlan::default();
    for (i, feature) in features.iter().enumerate() {
        let at = format!("features[{i}]");
        if feature.get("type").and_then(Value::as_str) != Some("Feature") {
            return Err(bad(format!("{at}.type"), "must be \"Feature\""));
        }
        let geometry = feature
            .get("geometry")
            .filter(|g| g.is_object())
            .ok_or_else(|| bad(format!("{at}.geometry"), "must be a geometry object"))?;
        let coordinates = geometry
            .get("coordinates")
            .ok_or_else(|| bad(format!("{at}.geometry.coordinates"), "is missing"))?;
        let coords_at = format!("{at}.geometry.coordinates");
        let name = feature_name(&at, feature)?;
        match geometry.get("type").and_then(Value::as_str) {
            Some("LineString") => {
                let line = positions(&coords_at, coordinates)?;
                if line.len() < 2 {
                    return Err(bad(coords_at, "a wall needs at least two positions"));
                }
                plan.walls.push(line);
            }
            Some("Polygon") => {
                let name = name.ok_or_else(|| {
                    bad(
                        format!("{at}.properties.name"),
                        "a zone (Polygon) needs a name",
                    )
                })?;
                let rings = coordinates
                    .as_array()
                    .filter(|r| !r.is_empty())
                    .ok_or_else(|| bad(&coords_at, "must be a non-empty array of rings"))?
                    .iter()
                    .enumerate()
                    .map(|(r, ring)| {
                        let ring_at = format!("{coords_at}[{r}]");
                        let ring_points = positions(&ring_at, ring)?;
                        if ring_points.len() < 4 {
                            return Err(bad(ring_at, "a ring needs at least four positions"));
                        }
                        if !close_enough(ring_points[0], ring_points[ring_points.len() - 1]) {
                            return Err(bad(
                                ring_at,
                                "the ring is not closed: its last position must repeat its first",
                            ));
                        }
                        Ok(ring_points)
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                if plan.zones.iter().any(|z| same_name(&z.name, &name)) {
                    return Err(bad(
                        format!("{at}.properties.name"),
                        format!("another zone is already named {name:?}"),
                    ));
                }
                plan.zones.push(Zone { name, rings });
            }
            Some("Point") => {
                let name = name.ok_or_else(|| {
                    bad(
                        format!("{at}.properties.name"),
                        "a landmark (Point) needs a name",
                    )
                })?;
                let [x, y] = position(&coords_at, coordinates)?;
                if plan.landmarks.iter().any(|l| same_name(&l.name, &name)) {
                    return Err(bad(
                        format!("{at}.properties.name"),
                        format!("another landmark is already named {name:?}"),
                    ));
                }
                plan.landmarks.push(Landmark { name, x, y });
            }
            other => {
                return Err(bad(
                    format!("{at}.geometry.type"),
                    format!(
                        "{} is not used: walls are LineString, zones Polygon, landmarks Point",
                        other.map_or("a missing type".to_owned(), |t| format!("{t:?}"))
                    ),
                ));
            }
        }
    }
    Ok(plan)
}

/// Names are compared as a person would say them: case and surrounding space do not count.
fn same_name(a: &str, b: &str) -> bool {
    a.trim().to_lowercase() == b.trim().to_lowercase()
}

/// Whether (x, y) lies inside the closed ring (even-odd rule; points on the edge may go either way).
fn in_ring(ring: &[Point2], x: f64, y: f64) -> bool {
    let mut inside = false;
    for pair in ring.windows(2) {
        let ([x1, y1], [x2, y2]) = (pair[0], pair[1]);
        if (y1 > y) != (y2 > y) {
            let cross_x = x1 + (y - y1) * (x2 - x1) / (y2 - y1);
            if x < cross_x {
                inside = !inside;
            }
        }
    }
    inside
}

/// The area a ring encloses (shoelace), for choosing the innermost of nested zones.
fn ring_area(ring: &[Point2]) -> f64 {
    ring.windows(2)
        .map(|p| p[0][0] * p[1][1] - p[1][0] * p[0][1])
        .sum::<f64>()
        .abs()
        / 2.0
}

impl Zone {
    /// Inside the outer ring and outside every hole.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let Some((outer, holes)) = self.rings.split_first() else {
            return false;
        };
        in_ring(outer, x, y) && !holes.iter().any(|h| in_ring(h, x, y))
    }

    fn area(&self) -> f64 {
        self.rings.first().map_or(0.0, |r| ring_area(r))
    }
}

impl FloorPlan {
    /// Refuses a plan with any position outside the site's floor (0..width, 0..length).
    pub fn check_inside(&self, width_m: f64, length_m: f64) -> Result<(), GeometryError> {
        let outside = |[x, y]: Point2| {
            x < -TOLERANCE_M
                || y < -TOLERANCE_M
                || x > width_m + TOLERANCE_M
                || y > length_m + TOLERANCE_M
        };
        let message = |what: &str, name: &str, [x, y]: Point2| {
            bad(
                what,
                format!(
                    "{name} has the position ({x}, {y}) outside the site's floor, \
                     0..{width_m} by 0..{length_m} metres"
                ),
            )
        };
        for (i, wall) in self.walls.iter().enumerate() {
            if let Some(&p) = wall.iter().find(|&&p| outside(p)) {
                return Err(message("walls", &format!("wall {i}"), p));
            }
        }
        for zone in &self.zones {
            if let Some(&p) = zone.rings.iter().flatten().find(|&&p| outside(p)) {
                return Err(message("zones", &format!("zone {:?}", zone.name), p));
            }
        }
        for landmark in &self.landmarks {
            let p = [landmark.x, landmark.y];
            if outside(p) {
                return Err(message(
                    "landmarks",
                    &format!("landmark {:?}", landmark.name),
                    p,
                ));
            }
        }
        Ok(())
    }

    /// The zone that holds (x, y): the smallest when zones nest (a reading corner in a room).
    pub fn zone_at(&self, x: f64, y: f64) -> Option<&Zone> {
        self.zones
            .iter()
            .filter(|z| z.contains(x, y))
            .min_by(|a, b| a.area().total_cmp(&b.area()))
    }

    /// The nearest landmark within [`NEAR_LANDMARK_M`] of (x, y), with its distance.
    pub fn near(&self, x: f64, y: f64) -> Option<(&Landmark, f64)> {
        self.landmarks
            .iter()
            .map(|l| (l, (l.x - x).hypot(l.y - y)))
            .filter(|&(_, d)| d <= NEAR_LANDMARK_M)
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The landmark with this name, as a person would type it.
    pub fn landmark(&self, name: &str) -> Option<&Landmark> {
        self.landmarks.iter().find(|l| same_name(&l.name, name))
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;

    fn home() -> Value {
        json!({"type": "FeatureCollection", "features": [
            {"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": [[0, 2], [3, 2]]}},
            {"type": "Feature", "properties": {"name": "living room"}, "geometry": {"type": "Polygon",
                "coordinates": [[[0, 0], [4, 0], [4, 2], [0, 2], [0, 0]], [[3, 0], [4, 0], [4, 1], [3, 1], [3, 0]]]}},
            {"type": "Feature", "properties": {"name": "reading corner"}, "geometry": {"type": "Polygon",
                "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]]}},
            {"type": "Feature", "properties": {"name": "sofa"}, "geometry": {"type": "Point", "coordinates": [2, 1]}},
            {"type": "Feature", "properties": {"name": "door"}, "geometry": {"type": "Point", "coordinates": [4, 2, 0]}},
        ]})
    }

    #[test]
    fn zones_nest_and_holes_are_outside() {
        let plan = parse(&home()).unwrap();
        assert_eq!(plan.walls, vec![vec![[0.0, 2.0], [3.0, 2.0]]]);
        let zone = |x, y| plan.zone_at(x, y).map(|z| z.name.as_str());
        assert_eq!(zone(2.0, 1.5), Some("living room"));
        assert_eq!(
            zone(0.5, 0.5),
            Some("reading corner"),
            "the smaller of nested zones"
        );
        assert_eq!(zone(3.5, 0.5), None, "inside the hole");
        assert_eq!(zone(4.5, 1.0), None);
        // a concave zone: an L, its notch outside
        let l = Zone {
            name: "hall".into(),
            rings: vec![vec![
                [0.0, 0.0],
                [2.0, 0.0],
                [2.0, 1.0],
                [1.0, 1.0],
                [1.0, 2.0],
                [0.0, 2.0],
                [0.0, 0.0],
            ]],
        };
        assert!(l.contains(0.5, 1.5) && l.contains(1.5, 0.5));
        assert!(!l.contains(1.5, 1.5));
    }

    #[test]
    fn the_nearest_landmark_within_a_metre_and_a_half() {
        let plan = parse(&home()).unwrap();
        let (landmark, d) = plan.near(2.0, 1.4).unwrap();
        assert_eq!(landmark.name, "sofa");
        assert!((d - 0.4).abs() < 1e-12);
        assert_eq!(plan.near(3.6, 1.9).unwrap().0.name, "door");
        // sofa at (2, 1): (0.4, 1) is 1.6 m away, door farther
        assert!(plan.near(0.4, 1.0).is_none());
        assert_eq!(plan.landmark(" Sofa ").unwrap().name, "sofa");
    }

    #[test]
    fn refusals_name_the_feature_and_the_fault() {
        let mut open_ring = home();
        open_ring["features"][2]["geometry"]["coordinates"][0][4] = json!([0, 0.5]);
        let mut duplicate = home();
        duplicate["features"][4]["properties"]["name"] = json!("SOFA");
        let mut unnamed = home();
        unnamed["features"][1]["properties"] = json!({});
        let mut multi = home();
        multi["features"][0]["geometry"]["type"] = json!("MultiPoint");
        let mut nan = home();
        nan["features"][3]["geometry"]["coordinates"] = json!([1, "x"]);
        #[rustfmt::skip]
        let cases = [
            (open_ring, "features[2].geometry.coordinates[0]", "not closed"),
            (duplicate, "features[4].properties.name", "already named"),
            (unnamed, "features[1].properties.name", "needs a name"),
            (multi, "features[0].geometry.type", "MultiPoint"),
            (nan, "features[3].geometry.coordinates[1]", "finite"),
            (json!({"type": "Feature"}), "type", "FeatureCollection"),
        ];
        for (value, at, problem) in cases {
            let message = parse(&value).unwrap_err().to_string();
            assert!(
                message.contains(at) && message.contains(problem),
                "{message}"
            );
        }
    }

    #[test]
    fn a_plan_must_lie_on_the_site_floor() {
        let plan = parse(&home()).unwrap();
        assert!(plan.check_inside(4.0, 2.0).is_ok());
        let message = plan.check_inside(3.5, 2.0).unwrap_err().to_string();
        assert!(
            message.contains("living room") && message.contains("(4, 0)"),
            "{message}"
        );
        let message = plan.check_inside(4.0, 1.5).unwrap_err().to_string();
        assert!(message.contains("wall 0"), "{message}");
    }
}
