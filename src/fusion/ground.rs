//! The ground-plane constraint on the detector's search (after Hoiem, Efros and Hebert,
//! "Putting Objects in Perspective", CVPR 2006): an upright object of known height standing on
//! the known floor appears, with its foot on image row v, as tall as the camera makes it at the
//! floor point under v. Each pyramid level, whose windows have one height, then needs searching
//! only in the rows where that height is plausible, and only where the foot can be in the
//! RFID square. Impossible windows cost nothing and cannot be false positives.

use nalgebra::{Point2, Point3};

use crate::geometry::{Camera, FloorSquare, PixelRect};

/// Where the object's foot can be: on floor inside `square`, on image rows `rows` (inclusive).
/// `None` leaves either free.
#[derive(Debug, Clone, Copy, Default)]
pub struct Footing<'a> {
    pub square: Option<&'a FloorSquare>,
    pub rows: Option<(i32, i32)>,
}

/// Per image row of a region: the window heights in pixels that an object standing there can
/// have, and whether its foot can be there.
#[derive(Debug, Clone)]
pub struct GroundConstraint {
    region: PixelRect,
    /// Row `region.y + i`: `(min, max)` window height over the region's columns for a foot on
    /// that row, or `None` when the row sees no floor or cannot hold the foot.
    rows: Vec<Option<(f64, f64)>>,
    tolerance: f64,
    stride_px: f64,
}

impl GroundConstraint {
    /// `window_height_m`: the object's height plus the context its detector's windows carry
    /// above it. `footing`: where the foot may be. A window is
    /// plausible when its height is within `tolerance` (a fraction) of the expected one;
    /// `stride_px` (the window stride at scale 1) pads each level's rows so that its window
    /// grid still reaches them.
    pub fn new(
        camera: &Camera,
        region: PixelRect,
        window_height_m: f64,
        footing: Footing<'_>,
        tolerance: f64,
        stride_px: f64,
    ) -> Self {
        let (left, right) = (f64::from(region.x), f64::from(region.right() - 1));
        let centre = (left + right) / 2.0;
        let rows = (region.y..region.bottom())
            .map(|row| {
                if footing
                    .rows
                    .is_some_and(|(first, last)| !(first..=last).contains(&row))
                {
                    return None;
                }
                let v = f64::from(row);
                let on_floor = [left, centre, right].map(|u| camera.floor_point(u, v));
                if let Some(square) = footing.square {
                    let (Some(a), Some(b)) = (on_floor[0], on_floor[2]) else {
                        return None;
                    };
                    if !segment_meets_square(a, b, square) {
                        return None;
                    }
                }
                let mut heights =
                    on_floor
                        .iter()
                        .zip([left, centre, right])
                        .filter_map(|(foot, u)| {
                            let foot = (*foot)?;
                            let top = camera.project_world(&Point3::new(
                                foot.x,
                                foot.y,
                                window_height_m,
                            ))?;
                            let height = v - top.y;
                            (height > 0.0 && (top.x - u).abs() < f64::from(camera.width))
                                .then_some(height)
                        });
                let first = heights.next()?;
                Some(heights.fold((first, first), |(lo, hi), h| (lo.min(h), hi.max(h))))
            })
            .collect();
        Self {
            region,
            rows,
            tolerance,
            stride_px,
        }
    }

    /// The part of the region where windows of a level at `scale` (each `window_px` tall at
    /// scale 1) can hold the object, or `None` when no row can.
    pub fn level_region(&self, scale: f64, window_px: f64) -> Option<PixelRect> {
        let height = window_px * scale;
        let plausible = |(lo, hi): (f64, f64)| {
            height >= lo * (1.0 - self.tolerance) && height <= hi * (1.0 + self.tolerance)
        };
        let mut feet = self
            .rows
            .iter()
            .enumerate()
            .filter(|(_, r)| r.is_some_and(plausible))
            .map(|(i, _)| self.region.y + i as i32);
        let first = feet.next()?;
        let last = feet.next_back().unwrap_or(first);
        // Windows whose bottom edge (one past their last row) lies in [first, last + 1].
        let pad = (self.stride_px * scale).ceil() as i32;
        let top = first - height.ceil() as i32 - pad;
        let bottom = last + 1 + pad;
        let part = PixelRect::new(self.region.x, top, self.region.w, bottom - top);
        let part = part.intersect(&self.region);
        (!part.is_empty()).then_some(part)
    }
}

/// Whether the floor segment a-b meets the square (Liang-Barsky clipping).
fn segment_meets_square(a: Point3<f64>, b: Point3<f64>, square: &FloorSquare) -> bool {
    let (p, q) = (Point2::new(a.x, a.y), Point2::new(b.x, b.y));
    let d = q - p;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let bounds = [
        (-d.x, p.x - (square.xc - square.delta_m)),
        (d.x, (square.xc + square.delta_m) - p.x),
        (-d.y, p.y - (square.yc - square.delta_m)),
        (d.y, (square.yc + square.delta_m) - p.y),
    ];
    for (denominator, numerator) in bounds {
        if denominator == 0.0 {
            if numerator < 0.0 {
                return false;
            }
            continue;
        }
        let t = numerator / denominator;
        if denominator < 0.0 {
            t0 = t0.max(t);
        } else {
            t1 = t1.min(t);
        }
        if t0 > t1 {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose;
    use nalgebra::Vector3;

    /// The simulator's Kinect: 1.5 m up behind the site's short edge, looking down the site.
    fn camera() -> Camera {
        let pose = Pose::looking_at(
            Point3::new(-0.6, 1.2, 1.5),
            Point3::new(2.4, 1.2, 0.0),
            Vector3::z(),
        )
        .unwrap();
        Camera::kinect_v1(pose)
    }

    /// Image height in pixels of a `height_m` pole standing at (x, y), and its foot row.
    fn pole(camera: &Camera, x: f64, y: f64, height_m: f64) -> (f64, f64) {
        let foot = camera.project_world(&Point3::new(x, y, 0.0)).unwrap();
        let top = camera.project_world(&Point3::new(x, y, height_m)).unwrap();
        (foot.y - top.y, foot.y)
    }

    #[test]
    fn each_scale_is_searched_where_an_object_of_its_size_stands() {
        let camera = camera();
        let whole = PixelRect::new(0, 0, 640, 480);
        let constraint = GroundConstraint::new(&camera, whole, 1.12, Footing::default(), 0.1, 8.0);
        for (x, y) in [(1.0, 1.2), (2.5, 0.6), (4.0, 2.0)] {
            let (height, foot_v) = pole(&camera, x, y, 1.12);
            let scale = height / 80.0;
            let part = constraint.level_region(scale, 80.0).unwrap();
            // The window standing on the foot fits in the level's part...
            assert!(
                f64::from(part.y) <= foot_v - height && f64::from(part.bottom()) >= foot_v,
                "({x}, {y}): {part:?}, foot {foot_v}, height {height}"
            );
            // ...and nothing much higher does: farther up, windows of this size are too big.
            assert!(
                f64::from(part.y) > foot_v - 1.6 * height,
                "({x}, {y}): {part:?}, foot {foot_v}, height {height}"
            );
        }
        // Windows 560 px tall would be an object nearer than the image's bottom row shows.
        assert_eq!(constraint.level_region(7.0, 80.0), None);
    }

    #[test]
    fn the_foot_must_be_in_the_square() {
        let camera = camera();
        let whole = PixelRect::new(0, 0, 640, 480);
        let square = FloorSquare::new(3.0, 1.2, 0.5);
        let footing = Footing {
            square: Some(&square),
            rows: None,
        };
        let constraint = GroundConstraint::new(&camera, whole, 1.12, footing, 0.25, 8.0);
        let (height, foot_v) = pole(&camera, 3.0, 1.2, 1.12);
        let part = constraint.level_region(height / 80.0, 80.0).unwrap();
        assert!(f64::from(part.y) <= foot_v - height && f64::from(part.bottom()) >= foot_v);
        // An object standing at 1.5 m from the camera's feet is outside the square (2.5..3.5).
        let (near_height, _) = pole(&camera, 1.0, 1.2, 1.12);
        assert_eq!(constraint.level_region(near_height / 80.0, 80.0), None);
    }

    #[test]
    fn the_foot_must_be_on_its_rows() {
        let camera = camera();
        let whole = PixelRect::new(0, 0, 640, 480);
        let (height, foot_v) = pole(&camera, 3.0, 1.2, 1.12);
        let v = foot_v.round() as i32;
        let footing = Footing {
            square: None,
            rows: Some((v - 5, v + 5)),
        };
        let constraint = GroundConstraint::new(&camera, whole, 1.12, footing, 0.2, 8.0);
        let part = constraint.level_region(height / 80.0, 80.0).unwrap();
        assert!(f64::from(part.y) <= foot_v - height && f64::from(part.bottom()) >= foot_v);
        // Only the window standing on those rows: about its own height, not the image's.
        assert!(f64::from(part.h) < 1.5 * height, "{part:?} {height}");
        // An object 1 m nearer would stand far below those rows.
        let (near_height, _) = pole(&camera, 2.0, 1.2, 1.12);
        assert_eq!(constraint.level_region(near_height / 80.0, 80.0), None);
    }

    #[test]
    fn floor_segments_against_the_square() {
        let square = FloorSquare::new(0.0, 0.0, 1.0);
        let p = |x: f64, y: f64| Point3::new(x, y, 0.0);
        #[rustfmt::skip]
        let cases = [
            (p(-2.0, 0.0), p(2.0, 0.0), true, "crosses it"),
            (p(-0.5, 0.5), p(0.5, 0.5), true, "inside"),
            (p(-2.0, 1.5), p(2.0, 1.5), false, "passes above"),
            (p(1.5, -2.0), p(-2.0, 1.5), true, "cuts a corner"),
            (p(1.5, -2.0), p(3.0, 1.5), false, "beside it"),
            (p(0.0, 1.0), p(0.0, 1.0), true, "a point on its edge"),
        ];
        for (a, b, expected, why) in cases {
            assert_eq!(segment_meets_square(a, b, &square), expected, "{why}");
        }
    }
}
