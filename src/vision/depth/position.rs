//! The object's 3-D position from the depth inside a detected window.

use nalgebra::{Point3, Vector3};

use super::DepthSegmenter;
use crate::geometry::{Camera, DepthView, PixelRect, Plane, depth_view::kinect_v1_depth_sigma_m};

/// How far an upright object's axis lies behind its nearest point: `face_on_m` when its broad
/// face is towards the camera (half its thickness), `edge_on_m` when its edge is (half its
/// width). A round object has both equal to its radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisDepth {
    pub face_on_m: f64,
    pub edge_on_m: f64,
}

impl AxisDepth {
    /// The same offset whichever way the object turns.
    pub fn round(radius_m: f64) -> Self {
        Self {
            face_on_m: radius_m,
            edge_on_m: radius_m,
        }
    }

    /// Face on, the visible surface is about as wide as the object (`2 edge_on_m`); edge on,
    /// as its thickness (`2 face_on_m`): whichever a measured half-width is nearer to, by
    /// ratio, tells which (a black back shows only its rim, a side a glimpse of its face).
    fn for_visible_half_width(&self, half_width_m: f64) -> f64 {
        if half_width_m >= (self.face_on_m * self.edge_on_m).sqrt() {
            self.face_on_m
        } else {
            self.edge_on_m
        }
    }
}

/// The object's position from depth: `world` is the estimated centre (floor x, y of its axis;
/// z the median height of the visible surface), `surface_camera` the robust visible-surface
/// point in camera coordinates, `visible_half_width_m` half the visible surface's extent across
/// the line of sight, `top_m` the height its top reaches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthFix {
    pub world: Point3<f64>,
    pub surface_camera: Point3<f64>,
    pub visible_half_width_m: f64,
    pub top_m: f64,
    pub error_m: f64,
    /// Image pixels of the visible surface (sampled every `sample_step`).
    pub pixels: usize,
}

impl DepthSegmenter {
    /// The object's position from the valid depth inside a detected `window`.
    ///
    /// Floor pixels (when `floor` is given) are dropped; of the rest, the nearest cluster in
    /// horizontal distance from the camera holding at least `min_surface_share` of them is the
    /// object's visible surface (background lies behind it; horizontal distance, unlike Z_cam,
    /// is constant down an upright face seen by a tilted camera). The object's axis lies along
    /// the horizontal bearing of the cluster's median point, the axis offset beyond the
    /// cluster's nearest part ([`nearest_surface_quantile`]): half the object's depth along the
    /// view, `axis` face on or edge on as the surface's width shows (a detector's view label
    /// cannot tell a black back from a side). `error_m` combines the depth noise at that
    /// distance with the spread of a position uniform across the window's metric width
    /// (width / sqrt 12).
    ///
    /// When `core` (the part of the window the object fills whichever way it faces) holds
    /// enough measured pixels, the surface is instead the cluster around the core's median
    /// distance: a thin object seen edge on leaves most of its window to what stands beside it,
    /// and a nearer thing there can hold the share the nearest-cluster rule asks for.
    ///
    /// [`nearest_surface_quantile`]: super::DepthParams::nearest_surface_quantile
    pub fn object_position(
        &mut self,
        depth: &DepthView,
        camera: &Camera,
        floor: Option<&Plane>,
        window: PixelRect,
        core: Option<PixelRect>,
        axis: AxisDepth,
    ) -> Option<DepthFix> {
        let window = window.clip(
            depth.width().min(camera.width),
            depth.height().min(camera.height),
        );
        if window.is_empty() {
            return None;
        }
        let params = self.params;
        self.table(camera);
        let table = self.table.as_ref().expect("table built above");
        let eye = camera.pose.camera_centre_world();
        self.samples.clear();
        self.core_ranges.clear();
        let core = core.map(|c| c.intersect(&window)).filter(|c| !c.is_empty());
        let in_core = |u: i32, v: i32| {
            core.is_some_and(|c| (c.x..c.right()).contains(&u) && (c.y..c.bottom()).contains(&v))
        };
        let step = params.sample_step.max(1);
        let area = |samples: usize| samples * step * step;
        for v in (window.y..window.bottom()).step_by(step) {
            for u in (window.x..window.right()).step_by(step) {
                let Some(z) = depth.depth_m(u as u32, v as u32) else {
                    continue;
                };
                let p = table.camera_point(u as u32, v as u32, z);
                if let Some(floor) = floor {
                    let [x, y] = table.normalized(u as u32, v as u32);
                    let along = floor
                        .normal
                        .dot(&Vector3::new(f64::from(x), f64::from(y), 1.0));
                    let threshold = params.floor_margin_m
                        + params.floor_sigmas * kinect_v1_depth_sigma_m(z) * along.abs();
                    if floor.signed_distance(&p) <= threshold {
                        continue;
                    }
                }
                let world = camera.pose.camera_to_world(&p);
                let range = (world.x - eye.x).hypot(world.y - eye.y);
                self.samples
                    .push([range as f32, world.x as f32, world.y as f32, world.z as f32]);
                if in_core(u, v) {
                    self.core_ranges.push(range as f32);
                }
            }
        }
        let n = self.samples.len();
        if area(n) < params.min_component_pixels {
            return None;
        }
        self.samples.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]));
        let band = params.surface_band_m as f32;
        let centre = if area(self.core_ranges.len()) >= params.min_component_pixels {
            let mid = self.core_ranges.len() / 2;
            let (_, median, _) = self.core_ranges.select_nth_unstable_by(mid, f32::total_cmp);
            *median
        } else {
            let needed = ((params.min_surface_share * n as f64).ceil() as usize)
                .max(params.min_component_pixels.div_ceil(step * step));
            // The nearest start whose band [z, z + band] holds enough pixels.
            let mut end = 0;
            let mut start = None;
            for i in 0..n {
                end = end.max(i);
                while end < n && self.samples[end][0] <= self.samples[i][0] + band {
                    end += 1;
                }
                if end - i >= needed {
                    start = Some((i, end));
                    break;
                }
            }
            let (first, last) = start?;
            // Re-centre the band on the cluster's median distance.
            self.samples[(first + last) / 2][0]
        };
        self.samples.retain(|s| (s[0] - centre).abs() <= band / 2.0);
        let pixels = self.samples.len();
        if area(pixels) < params.min_component_pixels {
            return None;
        }
        // `retain` kept the range order: the nearest part of the surface is a low quantile.
        let nearest_range =
            f64::from(self.samples[(pixels as f64 * params.nearest_surface_quantile) as usize][0]);
        let top =
            ((pixels as f64 * (1.0 - params.lateral_extent_quantile)) as usize).min(pixels - 1);
        let (_, top, _) = self
            .samples
            .select_nth_unstable_by(top, |a, b| a[3].total_cmp(&b[3]));
        let top_m = f64::from(top[3]);
        let surface_world = Point3::new(
            median_of(&mut self.samples, 1),
            median_of(&mut self.samples, 2),
            median_of(&mut self.samples, 3),
        );
        let surface_camera = camera.pose.world_to_camera(&surface_world);
        let bearing = (surface_world.xy() - eye.xy()).try_normalize(1e-9)?;
        let across = nalgebra::Vector2::new(-bearing.y, bearing.x);
        for s in self.samples.iter_mut() {
            s[0] = ((f64::from(s[1]) - eye.x) * across.x + (f64::from(s[2]) - eye.y) * across.y)
                as f32;
        }
        let edge = ((pixels as f64 * params.lateral_extent_quantile) as usize).min(pixels - 1);
        let (_, left, _) = self
            .samples
            .select_nth_unstable_by(edge, |a, b| a[0].total_cmp(&b[0]));
        let left = f64::from(left[0]);
        let (_, right, _) = self
            .samples
            .select_nth_unstable_by(pixels - 1 - edge, |a, b| a[0].total_cmp(&b[0]));
        let visible_half_width_m = (f64::from(right[0]) - left) / 2.0;
        let centre_xy = eye.xy()
            + bearing * (nearest_range + axis.for_visible_half_width(visible_half_width_m));
        let world = Point3::new(centre_xy.x, centre_xy.y, surface_world.z);
        let width_m = f64::from(window.w) * surface_camera.z / camera.intrinsics.fx;
        let error_m = kinect_v1_depth_sigma_m(surface_camera.z).hypot(width_m / 12f64.sqrt());
        Some(DepthFix {
            world,
            surface_camera,
            visible_half_width_m,
            top_m,
            error_m,
            pixels: area(pixels),
        })
    }
}

/// Median of one coordinate of the samples (reorders them).
fn median_of(samples: &mut [[f32; 4]], coordinate: usize) -> f64 {
    let mid = samples.len() / 2;
    let (_, value, _) =
        samples.select_nth_unstable_by(mid, |a, b| a[coordinate].total_cmp(&b[coordinate]));
    f64::from(value[coordinate])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::depth::DepthParams;
    use crate::vision::depth::test_scene::*;

    #[test]
    fn axis_offset_follows_the_visible_width() {
        let camera = kinect_camera();
        let floor = camera.floor_in_camera();
        // The guitar box face on (0.4 m across the view) and edge on (0.1 m across), its axis
        // at (2.0, 1.2) both times.
        let face_on = guitar_box();
        let edge_on = WorldBox {
            min: Point3::new(1.8, 1.15, 0.0),
            max: Point3::new(2.2, 1.25, 1.0),
            dark_band: None,
        };
        // A chair's legs and edge, under its black seat: 0.45 m tall.
        let low = WorldBox {
            min: Point3::new(1.95, 1.0, 0.0),
            max: Point3::new(2.05, 1.4, 0.45),
            dark_band: None,
        };
        for (object, half_width_m, top_m) in
            [(face_on, 0.2, 1.0), (edge_on, 0.05, 1.0), (low, 0.2, 0.45)]
        {
            let data = render(&camera, std::slice::from_ref(&object));
            let depth = DepthView::new(camera.width, camera.height, &data, 0.001).unwrap();
            let window = projected_box(&camera, &object);
            let fix = DepthSegmenter::new(DepthParams::default())
                .object_position(&depth, &camera, Some(&floor), window, None, GUITAR_AXIS)
                .unwrap();
            let error = (fix.world.x - 2.0).hypot(fix.world.y - 1.2);
            assert!(error < 0.02, "{half_width_m}: {:?}", fix.world);
            assert!(
                (fix.visible_half_width_m - half_width_m).abs() < 0.02,
                "{}",
                fix.visible_half_width_m
            );
            assert!((fix.top_m - top_m).abs() < 0.03, "{}", fix.top_m);
        }
    }

    /// An edge-on object fills only the middle of its window; a nearer post beside it, inside
    /// the window, holds the share the nearest-cluster rule asks for and takes the fix unless
    /// the window's core says where the object is.
    #[test]
    fn the_core_anchors_the_surface_beside_a_nearer_thing() {
        let camera = kinect_camera();
        let floor = camera.floor_in_camera();
        let edge_on = WorldBox {
            min: Point3::new(1.8, 1.15, 0.0),
            max: Point3::new(2.2, 1.25, 1.0),
            dark_band: None,
        };
        let tight = projected_box(&camera, &edge_on);
        // A post 0.6 m nearer the camera, just beside the object in the image.
        let post = WorldBox {
            min: Point3::new(1.3, 1.28, 0.0),
            max: Point3::new(1.4, 1.4, 1.0),
            dark_band: None,
        };
        let post_px = projected_box(&camera, &post);
        let data = render(&camera, &[edge_on, post]);
        let depth = DepthView::new(camera.width, camera.height, &data, 0.001).unwrap();
        // The detector's window: four tenths as wide as tall, centred on the object.
        let w = tight.h * 2 / 5;
        let window = PixelRect::new(tight.x + tight.w / 2 - w / 2, tight.y, w, tight.h);
        let post_px = post_px.intersect(&window);
        assert!(
            post_px.area() > window.area() / 5,
            "the post is in the window: {post_px:?}"
        );
        let core = PixelRect::new(
            tight.x + tight.w / 2 - w / 10,
            tight.y + tight.h / 5,
            w / 5,
            tight.h * 13 / 20,
        );
        let mut segmenter = DepthSegmenter::new(DepthParams::default());
        let error = |fix: DepthFix| (fix.world.x - 2.0).hypot(fix.world.y - 1.2);
        let nearest = segmenter
            .object_position(&depth, &camera, Some(&floor), window, None, GUITAR_AXIS)
            .unwrap();
        assert!(
            error(nearest) > 0.4,
            "the post took it: {:?}",
            nearest.world
        );
        let anchored = segmenter
            .object_position(
                &depth,
                &camera,
                Some(&floor),
                window,
                Some(core),
                GUITAR_AXIS,
            )
            .unwrap();
        assert!(error(anchored) < 0.05, "{:?}", anchored.world);
    }

    #[test]
    fn position_from_the_detected_window() {
        let camera = kinect_camera();
        let object = guitar_box();
        // A wall right behind the object fills the window's margins with farther depth.
        let backdrop = WorldBox {
            min: Point3::new(2.6, 0.0, 0.0),
            max: Point3::new(2.7, 2.4, 2.0),
            dark_band: None,
        };
        let data = render(&camera, &[guitar_box(), backdrop]);
        let depth = DepthView::new(camera.width, camera.height, &data, 0.001).unwrap();
        let tight = projected_box(&camera, &object);
        // A detector window with 25% margins on each side.
        let window = PixelRect::new(
            tight.x - tight.w / 4,
            tight.y - tight.h / 8,
            tight.w * 3 / 2,
            tight.h * 5 / 4,
        );
        let mut segmenter = DepthSegmenter::new(DepthParams::default());
        let floor = camera.floor_in_camera();
        // The front face is 0.05 m in front of the axis (half the thickness).
        let fix = segmenter
            .object_position(&depth, &camera, Some(&floor), window, None, GUITAR_AXIS)
            .unwrap();
        let error = (fix.world.x - 2.0).hypot(fix.world.y - 1.2);
        assert!(error < 0.02, "{:?}", fix.world);
        // Median height of the visible face (0 to 1 m less the band): above 0.5 m, since the
        // upper half is nearer the downward-looking camera and covers more pixels.
        assert!(fix.world.z > 0.5 && fix.world.z < 0.75, "{}", fix.world.z);
        // sigma_z(2.5 m) ~ 9 mm and the window ~0.3 m wide: error ~ 0.09 m.
        assert!(fix.error_m > 0.02 && fix.error_m < 0.2, "{}", fix.error_m);
        // No depth at all in the window: no fix.
        let empty = vec![0u16; data.len()];
        let depth = DepthView::new(camera.width, camera.height, &empty, 0.001).unwrap();
        assert!(
            segmenter
                .object_position(&depth, &camera, Some(&floor), window, None, GUITAR_AXIS)
                .is_none()
        );
    }

    /// [`render`]'s floor and wall with an upright cylinder of `radius` standing at (x, y).
    fn render_cylinder(camera: &Camera, x: f64, y: f64, radius: f64, height: f64) -> Vec<u16> {
        let mut depth = render(camera, &[]);
        let eye = camera.pose.camera_centre_world();
        for v in 0..camera.height {
            for u in 0..camera.width {
                let ray = camera.pixel_ray_world(f64::from(u), f64::from(v));
                let d = ray.direction.into_inner();
                // |eye.xy + t d.xy - (x, y)| = radius, nearer root.
                let (ox, oy) = (eye.x - x, eye.y - y);
                let a = d.x * d.x + d.y * d.y;
                let b = 2.0 * (ox * d.x + oy * d.y);
                let c = ox * ox + oy * oy - radius * radius;
                let disc = b * b - 4.0 * a * c;
                if disc < 0.0 {
                    continue;
                }
                let t = (-b - disc.sqrt()) / (2.0 * a);
                let hit = ray.at(t);
                if t > 0.0 && (0.0..height).contains(&hit.z) {
                    let z_cam = camera.pose.world_to_camera(&hit).z;
                    depth[(v * camera.width + u) as usize] = (z_cam * 1000.0).round() as u16;
                }
            }
        }
        depth
    }

    #[test]
    fn position_of_a_curved_object_is_measured_from_its_nearest_point() {
        let camera = kinect_camera();
        let (x, y, radius) = (2.0, 1.3, 0.2);
        let data = render_cylinder(&camera, x, y, radius, 1.0);
        let depth = DepthView::new(camera.width, camera.height, &data, 0.001).unwrap();
        let foot = camera.project_world(&Point3::new(x, y, 0.0)).unwrap();
        let top = camera.project_world(&Point3::new(x, y, 1.1)).unwrap();
        let half_width_px = (radius * camera.intrinsics.fx / 2.5).round() as i32;
        let window = PixelRect::new(
            foot.x.round() as i32 - half_width_px,
            top.y.round() as i32,
            2 * half_width_px,
            (foot.y - top.y).round() as i32,
        );
        let floor = camera.floor_in_camera();
        let error_with = |quantile: f64| {
            let mut segmenter = DepthSegmenter::new(DepthParams {
                nearest_surface_quantile: quantile,
                ..DepthParams::default()
            });
            let fix = segmenter
                .object_position(
                    &depth,
                    &camera,
                    Some(&floor),
                    window,
                    None,
                    AxisDepth::round(radius),
                )
                .unwrap();
            (fix.world.x - x).hypot(fix.world.y - y)
        };
        // The round face bends away from the camera: its median pixel lies centimetres behind
        // its front-most line (r (1 - pi/4) ~ 4 cm over the whole visible arc, about 2.4 cm
        // over this window's central part), while a low quantile is within millimetres of it.
        assert!(error_with(0.5) > 0.015, "{}", error_with(0.5));
        assert!(error_with(0.1) < 0.005, "{}", error_with(0.1));
    }
}
