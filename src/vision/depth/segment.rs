//! RoS2: floor removal, opening, connected components, fragment merging and the size filter.

use nalgebra::Point3;

use super::DepthSegmenter;
use super::components::ComponentStats;
use super::morphology::open_binary;
use super::params::ObjectSize;
use super::union_find::{find, union};
use crate::geometry::{
    Camera, DepthView, FloorSquare, PixelRect, Plane, depth_view::kinect_v1_depth_sigma_m,
};

/// What the segmentation kept: the padded RoS2 and the tight box of the accepted pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ros2 {
    pub rect: PixelRect,
    pub tight: PixelRect,
    /// Accepted groups of merged components (usually 1: the object).
    pub groups: usize,
    pub pixels: usize,
}

const NO_LABEL: u32 = u32::MAX;

impl DepthSegmenter {
    /// RoS2 inside `ros1`, or `None` when depth shows nothing of the object's size in the
    /// square (the caller then searches RoS1). `floor` is the floor in camera coordinates
    /// (normal up), from `Camera::floor_in_camera` or a RANSAC fit; world positions use
    /// `camera.pose`. `depth` must be registered to the camera's image.
    pub fn ros2(
        &mut self,
        depth: &DepthView,
        camera: &Camera,
        floor: &Plane,
        ros1: PixelRect,
        square: &FloorSquare,
        object: &ObjectSize,
    ) -> Option<Ros2> {
        let region = ros1.clip(
            depth.width().min(camera.width),
            depth.height().min(camera.height),
        );
        if region.is_empty() {
            return None;
        }
        let step = self.params.sample_step.max(1);
        let (w, h) = (
            (region.w as usize).div_ceil(step),
            (region.h as usize).div_ceil(step),
        );
        self.mark_foreground(depth, camera, floor, region, step);
        let radius = self.params.opening_radius;
        open_binary(&mut self.mask, &mut self.scratch, w, h, radius);
        let components = self.label_components(w, h);
        self.gather_stats(camera, region, step, components);
        self.accept_groups(camera, square, object, step)
    }

    /// Fills `mask`, `z` and `height` for the region's grid of every `step`-th pixel:
    /// foreground = measured and above the floor.
    fn mark_foreground(
        &mut self,
        depth: &DepthView,
        camera: &Camera,
        floor: &Plane,
        region: PixelRect,
        step: usize,
    ) {
        let (w, h) = (
            (region.w as usize).div_ceil(step),
            (region.h as usize).div_ceil(step),
        );
        let n = w * h;
        let params = self.params;
        let normal = floor.normal.into_inner();
        let offset = floor.offset;
        self.z.clear();
        self.z.resize(n, 0.0);
        self.height.clear();
        self.height.resize(n, 0.0);
        self.jump.clear();
        self.jump.resize(n, 0.0);
        self.mask.clear();
        self.mask.resize(n, 0);
        self.table(camera);
        let table = self.table.as_ref().expect("table built above");
        let raw = depth.raw();
        let depth_width = depth.width() as usize;
        let scale = depth.scale_m();
        for row in 0..h {
            let v = region.y as usize + row * step;
            for col in 0..w {
                let u = region.x as usize + col * step;
                let value = raw[v * depth_width + u];
                if value == 0 {
                    continue;
                }
                let z = f64::from(value) * scale;
                let [x, y] = table.normalized(u as u32, v as u32);
                let (x, y) = (f64::from(x), f64::from(y));
                let along_normal = normal.x * x + normal.y * y + normal.z;
                let height = along_normal * z + offset;
                // A depth error dz moves the point by dz * (x, y, 1): its height by dz * n.(x, y, 1).
                let threshold = params.floor_margin_m
                    + params.floor_sigmas * kinect_v1_depth_sigma_m(z) * along_normal.abs();
                let i = row * w + col;
                if height > threshold {
                    self.mask[i] = 1;
                    self.z[i] = z as f32;
                    self.height[i] = height as f32;
                    self.jump[i] = (params.depth_jump_m
                        + params.depth_jump_sigmas * kinect_v1_depth_sigma_m(z))
                        as f32;
                }
            }
        }
    }

    /// Two-pass 8-connected labelling with union-find; neighbours join only across small depth
    /// steps. Returns the number of provisional labels; `labels` holds each pixel's root.
    fn label_components(&mut self, w: usize, h: usize) -> usize {
        self.labels.clear();
        self.labels.resize(w * h, NO_LABEL);
        self.parent.clear();
        for row in 0..h {
            for col in 0..w {
                let i = row * w + col;
                if self.mask[i] == 0 {
                    continue;
                }
                // The z buffer holds 0 for pixels that the floor test dropped; the opening only
                // removes pixels, so every masked pixel has a depth.
                let (z, jump) = (self.z[i], self.jump[i]);
                let mut label = NO_LABEL;
                // Left, up-left, up, up-right: the neighbours already labelled.
                let neighbours = [
                    (col > 0).then(|| i - 1),
                    (row > 0 && col > 0).then(|| i - w - 1),
                    (row > 0).then(|| i - w),
                    (row > 0 && col + 1 < w).then(|| i - w + 1),
                ];
                for j in neighbours.into_iter().flatten() {
                    if self.mask[j] == 0 || (z - self.z[j]).abs() > jump.max(self.jump[j]) {
                        continue;
                    }
                    let neighbour = self.labels[j];
                    if neighbour == label {
                        continue;
                    }
                    let other = find(&mut self.parent, neighbour);
                    label = if label == NO_LABEL {
                        other
                    } else {
                        union(&mut self.parent, label, other)
                    };
                }
                if label == NO_LABEL {
                    label = self.parent.len() as u32;
                    self.parent.push(label);
                }
                self.labels[i] = label;
            }
        }
        for i in 0..w * h {
            if self.labels[i] != NO_LABEL {
                self.labels[i] = find(&mut self.parent, self.labels[i]);
            }
        }
        self.parent.len()
    }

    fn gather_stats(&mut self, camera: &Camera, region: PixelRect, step: usize, components: usize) {
        self.stats.clear();
        self.stats.resize(components, ComponentStats::empty());
        let table = self.table.as_ref().expect("table built in mark_foreground");
        let rotation_t = camera.pose.rotation.transpose();
        let translation = camera.pose.translation;
        let w = (region.w as usize).div_ceil(step);
        for (row, labels) in self.labels.chunks_exact(w).enumerate() {
            let v = region.y + (row * step) as i32;
            for (col, &label) in labels.iter().enumerate() {
                if label == NO_LABEL {
                    continue;
                }
                let i = row * w + col;
                let u = region.x + (col * step) as i32;
                let z = f64::from(self.z[i]);
                let camera_point = table.camera_point(u as u32, v as u32, z);
                let world = rotation_t * (camera_point.coords - translation);
                let s = &mut self.stats[label as usize];
                s.pixels += 1;
                s.sum_world_x += world.x;
                s.sum_world_y += world.y;
                s.sum_z += z;
                s.top_height_m = s.top_height_m.max(f64::from(self.height[i]));
                s.min_world_x = s.min_world_x.min(world.x);
                s.max_world_x = s.max_world_x.max(world.x);
                s.min_world_y = s.min_world_y.min(world.y);
                s.max_world_y = s.max_world_y.max(world.y);
                s.min_u = s.min_u.min(u);
                s.max_u = s.max_u.max(u);
                s.min_v = s.min_v.min(v);
                s.max_v = s.max_v.max(v);
            }
        }
    }

    fn accept_groups(
        &mut self,
        camera: &Camera,
        square: &FloorSquare,
        object: &ObjectSize,
        step: usize,
    ) -> Option<Ros2> {
        let params = self.params;
        // Each grid pixel stands for step x step image pixels.
        let area = |samples: usize| samples * step * step;
        let reach = step as i32 - 1;
        // The paper keeps the regions whose world X, Y fall in the delta-square.
        let mut candidates: Vec<ComponentStats> = self
            .stats
            .iter()
            .filter(|s| area(s.pixels) >= params.min_component_pixels)
            .filter(|s| {
                let (x, y) = s.mean_world_xy();
                square.contains(x, y)
            })
            .copied()
            .collect();
        // Greedy merging, largest first, of fragments that are close on the floor and together
        // still fit in the object's footprint.
        let merge_distance = params.fragment_merge_widths * object.width_m;
        let max_footprint = params.max_footprint_ratio * object.width_m;
        let mut groups: Vec<ComponentStats> = Vec::new();
        candidates.sort_by_key(|c| std::cmp::Reverse(c.pixels));
        for c in candidates {
            let (cx, cy) = c.mean_world_xy();
            let near = groups.iter_mut().find(|g| {
                let (gx, gy) = g.mean_world_xy();
                (gx - cx).hypot(gy - cy) <= merge_distance
                    && g.merged_footprint_m(&c) <= max_footprint
            });
            match near {
                Some(group) => group.absorb(&c),
                None => groups.push(c),
            }
        }
        let fx = camera.intrinsics.fx;
        let mut tight: Option<PixelRect> = None;
        let mut accepted = 0;
        let mut pixels = 0;
        for g in &groups {
            let width_m = f64::from(g.max_u - g.min_u + 1 + reach) * g.mean_z() / fx;
            let height_ok = (params.min_height_ratio * object.height_m
                ..=params.max_height_ratio * object.height_m)
                .contains(&g.top_height_m);
            let width_ok = (params.min_width_ratio * object.width_m
                ..=params.max_width_ratio * object.width_m)
                .contains(&width_m);
            if !(height_ok && width_ok) {
                continue;
            }
            let mut rect = PixelRect::new(
                g.min_u,
                g.min_v,
                g.max_u - g.min_u + 1 + reach,
                g.max_v - g.min_v + 1 + reach,
            );
            // The floor test cut the object's foot: reach down to where it meets the floor.
            let (gx, gy) = g.mean_world_xy();
            if let Some(foot) = camera.project_world(&Point3::new(gx, gy, 0.0)) {
                let foot_v = (foot.y + 0.5).floor() as i32;
                if foot_v >= rect.bottom() {
                    rect.h = foot_v - rect.y + 1;
                }
            }
            tight = Some(match tight {
                None => rect,
                Some(t) => t.bounding_union(&rect),
            });
            accepted += 1;
            pixels += area(g.pixels);
        }
        let tight = tight?.clip(camera.width, camera.height);
        let pad = |size: i32| {
            ((f64::from(size) * params.padding_fraction).round() as i32).max(params.min_padding_px)
        };
        let (pad_x, pad_y) = (pad(tight.w), pad(tight.h));
        let rect = PixelRect::new(
            tight.x - pad_x,
            tight.y - pad_y,
            tight.w + 2 * pad_x,
            tight.h + 2 * pad_y,
        )
        .clip(camera.width, camera.height);
        Some(Ros2 {
            rect,
            tight,
            groups: accepted,
            pixels,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::depth::DepthParams;
    use crate::vision::depth::test_scene::*;

    #[test]
    fn isolates_a_split_object_and_ignores_clutter_outside_the_square() {
        let camera = kinect_camera();
        let object = guitar_box();
        let clutter = WorldBox {
            min: Point3::new(1.8, 2.5, 0.0),
            max: Point3::new(2.3, 3.0, 0.5),
            dark_band: None,
        };
        let data = render(&camera, &[guitar_box(), clutter]);
        let depth = DepthView::new(camera.width, camera.height, &data, 0.001).unwrap();
        let square = FloorSquare::new(2.1, 1.3, 0.5);
        let ros1 = camera.ros1_volume(&square, GUITAR.height_m);
        let mut segmenter = DepthSegmenter::new(DepthParams::default());
        let ros2 = segmenter
            .ros2(
                &depth,
                &camera,
                &camera.floor_in_camera(),
                ros1,
                &square,
                &GUITAR,
            )
            .expect("the object is found");
        let expected = projected_box(&camera, &object);
        // Expected: the projection of the box's 8 corners (hand-checkable geometry); the two
        // fragments around the dark band are merged into one group.
        assert_eq!(ros2.groups, 1);
        assert!(
            ros2.tight.iou(&expected) > 0.9,
            "{:?} vs {expected:?}",
            ros2.tight
        );
        assert!(ros2.rect.area() > ros2.tight.area());
        assert!(ros1.intersect(&ros2.tight) == ros2.tight);
    }

    #[test]
    fn rejects_wrong_sizes_and_empty_squares() {
        let camera = kinect_camera();
        let square = FloorSquare::new(2.0, 1.2, 0.5);
        let ros1 = camera.ros1_volume(&square, GUITAR.height_m);
        let floor = camera.floor_in_camera();
        let mut segmenter = DepthSegmenter::new(DepthParams::default());
        // Only the floor: nothing stands in the square.
        let data = render(&camera, &[]);
        let depth = DepthView::new(camera.width, camera.height, &data, 0.001).unwrap();
        assert!(
            segmenter
                .ros2(&depth, &camera, &floor, ros1, &square, &GUITAR)
                .is_none()
        );
        // A 0.3 m box: too short for a 1 m object (below half its height).
        let low = WorldBox {
            min: Point3::new(1.8, 1.0, 0.0),
            max: Point3::new(2.2, 1.4, 0.3),
            dark_band: None,
        };
        let data = render(&camera, &[low]);
        let depth = DepthView::new(camera.width, camera.height, &data, 0.001).unwrap();
        assert!(
            segmenter
                .ros2(&depth, &camera, &floor, ros1, &square, &GUITAR)
                .is_none()
        );
        // A 1.2 m wide cabinet of the right height: too wide.
        let wide = WorldBox {
            min: Point3::new(1.9, 0.6, 0.0),
            max: Point3::new(2.1, 1.8, 1.0),
            dark_band: None,
        };
        let data = render(&camera, &[wide]);
        let depth = DepthView::new(camera.width, camera.height, &data, 0.001).unwrap();
        assert!(
            segmenter
                .ros2(&depth, &camera, &floor, ros1, &square, &GUITAR)
                .is_none()
        );
    }

    #[test]
    fn components_split_at_depth_steps() {
        // Two touching 4x4 patches, at 2.0 m and 3.0 m: one component each.
        let mut segmenter = DepthSegmenter::default();
        let (w, h) = (8, 4);
        segmenter.mask = vec![1; w * h];
        segmenter.z = (0..w * h)
            .map(|i| if i % w < 4 { 2.0 } else { 3.0 })
            .collect();
        // Steps up to 0.1 m join: the 1 m step splits.
        segmenter.jump = vec![0.1; w * h];
        segmenter.label_components(w, h);
        let left = segmenter.labels[0];
        let right = segmenter.labels[7];
        assert_ne!(left, right);
        assert!(
            segmenter
                .labels
                .iter()
                .enumerate()
                .all(|(i, &l)| l == if i % w < 4 { left } else { right })
        );
    }
}
