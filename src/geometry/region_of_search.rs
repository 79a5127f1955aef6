//! RoS1: the image region where an object located by RFID at floor point (Xc, Yc) with error
//! delta can appear (docs/ARCHITECTURE.md).
//!
//! Corners behind the camera are handled by clipping the square (or box) against the near
//! plane Z_cam = [`NEAR_PLANE_M`] before projecting: the clipped shape's vertices are the
//! corners in front plus the points where edges cross the near plane. A shape entirely
//! behind the camera, or one that falls outside the view frustum, gives an empty rectangle.
//! Points well outside the field of view are projected with the lens polynomial extrapolated,
//! as `cv2.projectPoints` does; the result is clipped to the image anyway.

use nalgebra::{Point2, Point3, Vector3};
use serde::{Deserialize, Serialize};

use super::camera::{Camera, NEAR_PLANE_M};
use super::rect::PixelRect;

/// Which RoS1 construction to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ros1Rule {
    /// The paper's rule: the projected delta-square's width, extended upwards twice that width.
    PaperSquare,
    /// The bounding box of the projected object volume over the delta-square (docs/ARCHITECTURE.md).
    #[default]
    ObjectVolume,
}

/// The square of half-width `delta_m` around the RFID estimate, on the floor (world z = 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FloorSquare {
    pub xc: f64,
    pub yc: f64,
    pub delta_m: f64,
}

impl FloorSquare {
    pub fn new(xc: f64, yc: f64, delta_m: f64) -> Self {
        Self { xc, yc, delta_m }
    }

    /// Whether the floor point `(x, y)` lies in the square (edges included).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        (x - self.xc).abs() <= self.delta_m && (y - self.yc).abs() <= self.delta_m
    }

    /// The 4 corners in the paper's order: (-,-), (+,-), (-,+), (+,+), at height `z`.
    fn corners(&self, z: f64) -> [Point3<f64>; 4] {
        let (x0, x1) = (self.xc - self.delta_m, self.xc + self.delta_m);
        let (y0, y1) = (self.yc - self.delta_m, self.yc + self.delta_m);
        [
            Point3::new(x0, y0, z),
            Point3::new(x1, y0, z),
            Point3::new(x0, y1, z),
            Point3::new(x1, y1, z),
        ]
    }
}

/// Edges of the square as indices into [`FloorSquare::corners`] (a cycle 0-1-3-2).
const SQUARE_EDGES: [(usize, usize); 4] = [(0, 1), (1, 3), (3, 2), (2, 0)];

/// Faces of the square, as a cycle of corner indices.
const SQUARE_FACES: [[usize; 4]; 1] = [[0, 1, 3, 2]];

/// Box corners: the square's 4 at the bottom (0..4), then the same 4 at the top (4..8).
const BOX_EDGES: [(usize, usize); 12] = [
    (0, 1),
    (1, 3),
    (3, 2),
    (2, 0),
    (4, 5),
    (5, 7),
    (7, 6),
    (6, 4),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

const BOX_FACES: [[usize; 4]; 6] = [
    [0, 1, 3, 2],
    [4, 5, 7, 6],
    [0, 1, 5, 4],
    [2, 3, 7, 6],
    [0, 2, 6, 4],
    [1, 3, 7, 5],
];

impl Camera {
    /// RoS1 by `rule`; `height_m` (the object's height) is used by the volume rule only.
    pub fn ros1(&self, rule: Ros1Rule, square: &FloorSquare, height_m: f64) -> PixelRect {
        match rule {
            Ros1Rule::PaperSquare => self.ros1_square(square),
            Ros1Rule::ObjectVolume => self.ros1_volume(square, height_m),
        }
    }

    /// The paper's RoS1 (docs/ARCHITECTURE.md): from the projected square's xmin, xmax and ymax,
    /// `[xmin, ymax - 2 (xmax - xmin)] .. [xmax, ymax]`, clipped to the image.
    pub fn ros1_square(&self, square: &FloorSquare) -> PixelRect {
        let corners = self.corners_in_camera(&square.corners(0.0));
        if !self.any_face_in_view(&corners, &SQUARE_FACES) {
            return PixelRect::default();
        }
        let Some((x_min, x_max, _, y_max)) = self.projected_extent(&corners, &SQUARE_EDGES) else {
            return PixelRect::default();
        };
        let top = y_max - 2.0 * (x_max - x_min);
        self.covering_rect(x_min, top, x_max, y_max)
    }

    /// RoS1 from the object's volume (docs/ARCHITECTURE.md): the bounding box of the projected box
    /// `[Xc ± delta] x [Yc ± delta] x [0, height_m]`, clipped to the image.
    pub fn ros1_volume(&self, square: &FloorSquare, height_m: f64) -> PixelRect {
        let [b0, b1, b2, b3] = square.corners(0.0);
        let [t0, t1, t2, t3] = square.corners(height_m);
        let corners = self.corners_in_camera(&[b0, b1, b2, b3, t0, t1, t2, t3]);
        if !self.any_face_in_view(&corners, &BOX_FACES) {
            return PixelRect::default();
        }
        let Some((x_min, x_max, y_min, y_max)) = self.projected_extent(&corners, &BOX_EDGES) else {
            return PixelRect::default();
        };
        self.covering_rect(x_min, y_min, x_max, y_max)
    }

    /// Whether any part of the delta-square on the floor lies in the camera's view frustum.
    pub fn floor_square_in_view(&self, square: &FloorSquare) -> bool {
        let corners = self.corners_in_camera(&square.corners(0.0));
        self.any_face_in_view(&corners, &SQUARE_FACES)
    }

    fn corners_in_camera<const N: usize>(&self, world: &[Point3<f64>; N]) -> [Point3<f64>; N] {
        world.map(|p| self.pose.world_to_camera(&p))
    }

    /// xmin, xmax, ymin, ymax of the projected shape after clipping it at the near plane:
    /// the projections of the corners in front and of the edges' near-plane crossings.
    fn projected_extent(
        &self,
        corners: &[Point3<f64>],
        edges: &[(usize, usize)],
    ) -> Option<(f64, f64, f64, f64)> {
        let mut extent: Option<(f64, f64, f64, f64)> = None;
        let mut include = |p: Point2<f64>| {
            extent = Some(match extent {
                None => (p.x, p.x, p.y, p.y),
                Some((x0, x1, y0, y1)) => (x0.min(p.x), x1.max(p.x), y0.min(p.y), y1.max(p.y)),
            });
        };
        for corner in corners {
            if let Some(p) = self.project_camera(corner) {
                include(p);
            }
        }
        for &(i, j) in edges {
            let (a, b) = (corners[i], corners[j]);
            if (a.z >= NEAR_PLANE_M) != (b.z >= NEAR_PLANE_M) {
                let s = (NEAR_PLANE_M - a.z) / (b.z - a.z);
                let mut crossing = a + (b - a) * s;
                crossing.z = NEAR_PLANE_M;
                if let Some(p) = self.project_camera(&crossing) {
                    include(p);
                }
            }
        }
        extent
    }

    /// Whether any of the faces, clipped by the view frustum, keeps some area.
    fn any_face_in_view(&self, corners: &[Point3<f64>], faces: &[[usize; 4]]) -> bool {
        let planes = self.frustum_planes();
        faces.iter().any(|face| {
            let mut polygon: Vec<Point3<f64>> = face.iter().map(|&i| corners[i]).collect();
            for (normal, offset) in &planes {
                polygon = clip_polygon(&polygon, normal, *offset);
                if polygon.len() < 3 {
                    return false;
                }
            }
            true
        })
    }

    /// The view frustum as half-spaces `n . X + d >= 0` in camera coordinates: the near plane
    /// and the four planes through the optical centre and the undistorted image border.
    fn frustum_planes(&self) -> [(Vector3<f64>, f64); 5] {
        let (w, h) = (f64::from(self.width) - 0.5, f64::from(self.height) - 0.5);
        // Outer extent of the undistorted border, sampled at corners and edge midpoints.
        let border = [
            (-0.5, -0.5),
            (w / 2.0, -0.5),
            (w, -0.5),
            (w, h / 2.0),
            (w, h),
            (w / 2.0, h),
            (-0.5, h),
            (-0.5, h / 2.0),
        ];
        let (mut left, mut right, mut top, mut bottom) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (u, v) in border {
            let n = self.intrinsics.pixel_to_normalized(Point2::new(u, v));
            left = left.min(n.x);
            right = right.max(n.x);
            top = top.min(n.y);
            bottom = bottom.max(n.y);
        }
        [
            (Vector3::z(), -NEAR_PLANE_M),
            (Vector3::new(1.0, 0.0, -left), 0.0),
            (Vector3::new(-1.0, 0.0, right), 0.0),
            (Vector3::new(0.0, 1.0, -top), 0.0),
            (Vector3::new(0.0, -1.0, bottom), 0.0),
        ]
    }

    /// The pixels whose square cells meet the continuous rectangle `[x0, x1] x [y0, y1]`
    /// (pixel `i` spans `[i - 0.5, i + 0.5)`), clipped to the image.
    fn covering_rect(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> PixelRect {
        let x0 = x0.max(-0.5);
        let y0 = y0.max(-0.5);
        let x1 = x1.min(f64::from(self.width) - 0.5);
        let y1 = y1.min(f64::from(self.height) - 0.5);
        if !(x0 <= x1 && y0 <= y1) {
            return PixelRect::default();
        }
        let first_x = (x0 + 0.5).floor() as i32;
        let first_y = (y0 + 0.5).floor() as i32;
        let last_x = ((x1 - 0.5).ceil() as i32).max(first_x);
        let last_y = ((y1 - 0.5).ceil() as i32).max(first_y);
        PixelRect::new(first_x, first_y, last_x - first_x + 1, last_y - first_y + 1)
            .clip(self.width, self.height)
    }
}

/// Sutherland–Hodgman: the part of a convex polygon where `normal . X + offset >= 0`.
fn clip_polygon(polygon: &[Point3<f64>], normal: &Vector3<f64>, offset: f64) -> Vec<Point3<f64>> {
    let side = |p: &Point3<f64>| normal.dot(&p.coords) + offset;
    let mut out = Vec::with_capacity(polygon.len() + 1);
    for (k, current) in polygon.iter().enumerate() {
        let next = &polygon[(k + 1) % polygon.len()];
        let (sc, sn) = (side(current), side(next));
        if sc >= 0.0 {
            out.push(*current);
        }
        if (sc >= 0.0) != (sn >= 0.0) {
            let s = sc / (sc - sn);
            out.push(current + (next - current) * s);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_cameras::{horizontal, overhead};

    #[test]
    fn paper_rule_by_hand() {
        let camera = overhead();
        let cases = [
            // Corners (+-0.4, +-0.4) project to u, v = 320 +- 100, 240 +- 100: xmin 220,
            // xmax 420, ymax 340, top 340 - 2 * 200 = -60 -> clipped to row 0. Pixels 220..=420
            // and 0..=340.
            (
                FloorSquare::new(0.0, 0.0, 0.4),
                PixelRect::new(220, 0, 201, 341),
            ),
            // Centre (0.2, -0.1), delta 0.1: u 320 + 250 * [0.1, 0.3] = 345..395, v = 240 +
            // 250 * [0, 0.2] = 240..290; top = 290 - 100 = 190.
            (
                FloorSquare::new(0.2, -0.1, 0.1),
                PixelRect::new(345, 190, 51, 101),
            ),
            // Far out of view sideways: empty.
            (FloorSquare::new(20.0, 0.0, 0.4), PixelRect::default()),
        ];
        for (square, expected) in cases {
            assert_eq!(camera.ros1_square(&square), expected, "{square:?}");
        }
    }

    #[test]
    fn volume_rule_by_hand() {
        let camera = overhead();
        // The top face at height 1 m is 1 m from the camera: u = 320 +- 500 * 0.4 = 120..520,
        // v = 40..440; the floor face lies inside that.
        assert_eq!(
            camera.ros1_volume(&FloorSquare::new(0.0, 0.0, 0.4), 1.0),
            PixelRect::new(120, 40, 401, 401)
        );
        // Height 0 reduces to the projected square: 220..420 x 140..340.
        assert_eq!(
            camera.ros1_volume(&FloorSquare::new(0.0, 0.0, 0.4), 0.0),
            PixelRect::new(220, 140, 201, 201)
        );
        assert_eq!(
            camera.ros1(Ros1Rule::PaperSquare, &FloorSquare::new(0.0, 0.0, 0.4), 1.0),
            camera.ros1_square(&FloorSquare::new(0.0, 0.0, 0.4))
        );
    }

    #[test]
    fn squares_behind_or_straddling_the_camera() {
        let camera = horizontal();
        // Entirely behind the camera.
        let behind = FloorSquare::new(0.0, -3.0, 1.0);
        assert!(!camera.floor_square_in_view(&behind));
        assert!(camera.ros1_square(&behind).is_empty());
        assert!(camera.ros1_volume(&behind, 1.0).is_empty());
        // Straddling the camera's foot: the part in front is below the bottom image row
        // (the floor is first seen 1.5 / (239.5 / 500) = 3.13 m ahead), so out of view.
        let under = FloorSquare::new(0.0, 0.0, 1.0);
        assert!(!camera.floor_square_in_view(&under));
        assert!(camera.ros1_square(&under).is_empty());
        // A 1.4 m tall box there does reach into view: its top front corners (+-1, 1, 1.4) are
        // 1 m ahead and 0.1 m below the eye, v = 240 + 500 * 0.1 = 290; below them the box
        // runs out of the image, and the corners behind clip at the near plane.
        let tall = camera.ros1_volume(&under, 1.4);
        assert_eq!(tall, PixelRect::new(0, 290, 640, 190));
        // A square far ahead straddling the optical axis sideways is in view: 4 m ahead, delta
        // 1: v = 240 + 500 * 1.5 / [3, 5] = 390..490 (clipped to 479).
        let ahead = FloorSquare::new(0.0, 4.0, 1.0);
        assert!(camera.floor_square_in_view(&ahead));
        let rect = camera.ros1_volume(&ahead, 0.0);
        assert_eq!((rect.y, rect.bottom()), (390, 480));
    }
}
