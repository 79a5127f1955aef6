//! Depth segmentation inside RoS1 (DESIGN §1.4): floor removal, opening, connected components,
//! merging of fragments in the delta-square and a size filter give RoS2; and the object's 3D
//! position from the depth inside a detected window (DESIGN §1.6, §4).
//!
//! [`DepthSegmenter`] owns its scratch buffers and per-camera lookup table, so one instance per
//! worker allocates only while its buffers grow.

use nalgebra::{Point3, Vector3};

use crate::geometry::{
    Camera, DepthView, FloorSquare, PixelRect, Plane, UnprojectionTable,
    depth_view::kinect_v1_depth_sigma_m,
};

/// The physical size of the object being searched for (the API's `width_m`, `height_m`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectSize {
    pub width_m: f64,
    pub height_m: f64,
}

/// Tuning of the segmentation. Thresholds that depend on depth add `sigmas` times the
/// Kinect v1 noise (sigma_z = 1.5e-3 Z^2) to a base margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthParams {
    /// A pixel is floor when its height above the floor plane is below
    /// `floor_margin_m + floor_sigmas * sigma_height(Z)` (the paper's theta_d, grown with depth).
    pub floor_margin_m: f64,
    pub floor_sigmas: f64,
    /// Half-size of the square structuring element of the opening (1 = 3x3).
    pub opening_radius: usize,
    /// Neighbouring pixels join one component when their depths differ by at most
    /// `depth_jump_m + depth_jump_sigmas * sigma_z(Z)`: an object in front of a wall stays apart.
    pub depth_jump_m: f64,
    pub depth_jump_sigmas: f64,
    /// Components smaller than this (after opening) are noise.
    pub min_component_pixels: usize,
    /// RoS2 segments every n-th pixel of every n-th row: it is a padded box around whole
    /// objects, so a coarser grid finds the same box at 1/n^2 of the cost.
    pub sample_step: usize,
    /// Fragments (split by unmeasured black parts) merge when their mean floor positions are
    /// closer than this many object widths.
    pub fragment_merge_widths: f64,
    /// A merged group's floor footprint (diagonal) may not exceed this many object widths: an
    /// upright object turning about its axis stays within its width.
    pub max_footprint_ratio: f64,
    /// Accepted top height, as a fraction of the object's height.
    pub min_height_ratio: f64,
    pub max_height_ratio: f64,
    /// Accepted image-plane width, as a fraction of the object's width (narrow from the side).
    pub min_width_ratio: f64,
    pub max_width_ratio: f64,
    /// RoS2 grows by this fraction of its size on every side, and at least `min_padding_px`,
    /// as context for the detector and for object edges that lost depth.
    pub padding_fraction: f64,
    pub min_padding_px: i32,
    /// Object position: pixels whose horizontal distance from the camera lies within this band
    /// of the nearest dense cluster in the window count as the object.
    pub surface_band_m: f64,
    /// That cluster must hold at least this share of the window's valid pixels.
    pub min_surface_share: f64,
    /// The visible surface's width across the line of sight runs between these quantiles of
    /// its pixels' lateral offsets, and its top is at this quantile from the highest (speckle
    /// and edge pixels stay out).
    pub lateral_extent_quantile: f64,
    /// The object's nearest point is this quantile of the cluster's distances: a curved side
    /// (a guitar's rim) bends away from the camera, so its median lies behind its front-most
    /// point, which is what half the object's depth is measured from; a low quantile rather
    /// than the minimum keeps the depth noise out.
    pub nearest_surface_quantile: f64,
}

impl Default for DepthParams {
    fn default() -> Self {
        Self {
            floor_margin_m: 0.03,
            floor_sigmas: 3.0,
            opening_radius: 1,
            depth_jump_m: 0.05,
            depth_jump_sigmas: 3.0,
            min_component_pixels: 25,
            sample_step: 2,
            fragment_merge_widths: 1.0,
            max_footprint_ratio: 1.3,
            min_height_ratio: 0.75,
            max_height_ratio: 1.35,
            min_width_ratio: 0.1,
            max_width_ratio: 1.6,
            padding_fraction: 0.1,
            min_padding_px: 8,
            surface_band_m: 0.25,
            min_surface_share: 0.2,
            nearest_surface_quantile: 0.1,
            lateral_extent_quantile: 0.02,
        }
    }
}

/// What the segmentation kept: the padded RoS2 and the tight box of the accepted pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ros2 {
    pub rect: PixelRect,
    pub tight: PixelRect,
    /// Accepted groups of merged components (usually 1: the object).
    pub groups: usize,
    pub pixels: usize,
}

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

/// Per-component sums gathered in one pass over the labelled region.
#[derive(Debug, Clone, Copy)]
struct ComponentStats {
    pixels: usize,
    sum_world_x: f64,
    sum_world_y: f64,
    sum_z: f64,
    top_height_m: f64,
    /// Floor footprint: world x, y extent.
    min_world_x: f64,
    max_world_x: f64,
    min_world_y: f64,
    max_world_y: f64,
    min_u: i32,
    max_u: i32,
    min_v: i32,
    max_v: i32,
}

impl ComponentStats {
    fn empty() -> Self {
        Self {
            pixels: 0,
            sum_world_x: 0.0,
            sum_world_y: 0.0,
            sum_z: 0.0,
            top_height_m: f64::MIN,
            min_world_x: f64::MAX,
            max_world_x: f64::MIN,
            min_world_y: f64::MAX,
            max_world_y: f64::MIN,
            min_u: i32::MAX,
            max_u: i32::MIN,
            min_v: i32::MAX,
            max_v: i32::MIN,
        }
    }

    fn absorb(&mut self, other: &ComponentStats) {
        self.pixels += other.pixels;
        self.sum_world_x += other.sum_world_x;
        self.sum_world_y += other.sum_world_y;
        self.sum_z += other.sum_z;
        self.top_height_m = self.top_height_m.max(other.top_height_m);
        self.min_world_x = self.min_world_x.min(other.min_world_x);
        self.max_world_x = self.max_world_x.max(other.max_world_x);
        self.min_world_y = self.min_world_y.min(other.min_world_y);
        self.max_world_y = self.max_world_y.max(other.max_world_y);
        self.min_u = self.min_u.min(other.min_u);
        self.max_u = self.max_u.max(other.max_u);
        self.min_v = self.min_v.min(other.min_v);
        self.max_v = self.max_v.max(other.max_v);
    }

    fn mean_world_xy(&self) -> (f64, f64) {
        let n = self.pixels as f64;
        (self.sum_world_x / n, self.sum_world_y / n)
    }

    /// Diagonal of the floor footprint if `other` were merged in.
    fn merged_footprint_m(&self, other: &ComponentStats) -> f64 {
        let dx = self.max_world_x.max(other.max_world_x) - self.min_world_x.min(other.min_world_x);
        let dy = self.max_world_y.max(other.max_world_y) - self.min_world_y.min(other.min_world_y);
        dx.hypot(dy)
    }

    fn mean_z(&self) -> f64 {
        self.sum_z / self.pixels as f64
    }
}

const NO_LABEL: u32 = u32::MAX;

/// Depth segmentation with reusable buffers; see the module docs.
#[derive(Debug, Clone, Default)]
pub struct DepthSegmenter {
    pub params: DepthParams,
    table: Option<UnprojectionTable>,
    /// Per region pixel: depth in metres of a foreground pixel, 0 elsewhere.
    z: Vec<f32>,
    /// Per region pixel: height above the floor.
    height: Vec<f32>,
    /// Per region pixel: the largest depth step to a neighbour of the same component.
    jump: Vec<f32>,
    mask: Vec<u8>,
    scratch: Vec<u8>,
    labels: Vec<u32>,
    parent: Vec<u32>,
    stats: Vec<ComponentStats>,
    samples: Vec<[f32; 4]>,
}

impl DepthSegmenter {
    pub fn new(params: DepthParams) -> Self {
        Self {
            params,
            ..Self::default()
        }
    }

    /// The per-pixel unprojection for `camera`, rebuilt only when the camera changes.
    fn table(&mut self, camera: &Camera) -> &UnprojectionTable {
        let stale = !self
            .table
            .as_ref()
            .is_some_and(|t| t.matches(&camera.intrinsics, camera.width, camera.height));
        if stale {
            self.table = Some(UnprojectionTable::new(
                &camera.intrinsics,
                camera.width,
                camera.height,
            ));
        }
        self.table.as_ref().expect("table was just built")
    }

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
                Some(t) => bounding_union(&t, &rect),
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

    /// The object's position from the valid depth inside a detected `window`.
    ///
    /// Floor pixels (when `floor` is given) are dropped; of the rest, the nearest cluster in
    /// horizontal distance from the camera holding at least `min_surface_share` of them is the
    /// object's visible surface (background lies behind it; horizontal distance, unlike Z_cam,
    /// is constant down an upright face seen by a tilted camera). The object's axis lies along
    /// the horizontal bearing of the cluster's median point, `surface_to_centre_m` beyond the
    /// cluster's nearest part ([`DepthParams::nearest_surface_quantile`]): half the object's
    /// depth along the view, `axis` face on or edge on as the surface's width shows (a
    /// detector's view label cannot tell a black back from a side). `error_m` combines the
    /// depth noise at that distance with the spread of a position uniform across the window's
    /// metric width (width / sqrt 12).
    pub fn object_position(
        &mut self,
        depth: &DepthView,
        camera: &Camera,
        floor: Option<&Plane>,
        window: PixelRect,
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
            }
        }
        let n = self.samples.len();
        if area(n) < params.min_component_pixels {
            return None;
        }
        self.samples.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]));
        let needed = ((params.min_surface_share * n as f64).ceil() as usize)
            .max(params.min_component_pixels.div_ceil(step * step));
        let band = params.surface_band_m as f32;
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
        let centre = self.samples[(first + last) / 2][0];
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

fn bounding_union(a: &PixelRect, b: &PixelRect) -> PixelRect {
    let x = a.x.min(b.x);
    let y = a.y.min(b.y);
    PixelRect::new(
        x,
        y,
        a.right().max(b.right()) - x,
        a.bottom().max(b.bottom()) - y,
    )
}

fn find(parent: &mut [u32], mut label: u32) -> u32 {
    while parent[label as usize] != label {
        let grandparent = parent[parent[label as usize] as usize];
        parent[label as usize] = grandparent;
        label = grandparent;
    }
    label
}

fn union(parent: &mut [u32], a: u32, b: u32) -> u32 {
    let (ra, rb) = (find(parent, a), find(parent, b));
    let (keep, drop) = if ra < rb { (ra, rb) } else { (rb, ra) };
    parent[drop as usize] = keep;
    keep
}

/// Binary opening (erosion then dilation) with a `(2r+1)^2` square, in place; the image border
/// does not erode (pixels outside are ignored). Separable, with running counts: O(1) per pixel
/// whatever the radius.
fn open_binary(mask: &mut [u8], scratch: &mut Vec<u8>, w: usize, h: usize, radius: usize) {
    if radius == 0 {
        return;
    }
    scratch.clear();
    scratch.resize(w * h, 0);
    let mut counts = vec![0u16; w];
    // Erosion: a pixel survives when its whole (clipped) window is set.
    filter_rows(mask, scratch, w, h, radius, true);
    filter_cols(scratch, mask, &mut counts, w, h, radius, true);
    // Dilation: a pixel is set when anything in its window is.
    filter_rows(mask, scratch, w, h, radius, false);
    filter_cols(scratch, mask, &mut counts, w, h, radius, false);
}

fn window_result(count: usize, len: usize, erode: bool) -> u8 {
    u8::from(if erode { count == len } else { count > 0 })
}

fn filter_rows(src: &[u8], dst: &mut [u8], w: usize, h: usize, radius: usize, erode: bool) {
    for row in 0..h {
        let line = &src[row * w..(row + 1) * w];
        let out = &mut dst[row * w..(row + 1) * w];
        let mut count: usize = line[..radius.min(w)].iter().map(|&m| usize::from(m)).sum();
        for col in 0..w {
            if col + radius < w {
                count += usize::from(line[col + radius]);
            }
            if col > radius {
                count -= usize::from(line[col - radius - 1]);
            }
            let len = (col + radius + 1).min(w) - col.saturating_sub(radius);
            out[col] = window_result(count, len, erode);
        }
    }
}

fn filter_cols(
    src: &[u8],
    dst: &mut [u8],
    counts: &mut [u16],
    w: usize,
    h: usize,
    radius: usize,
    erode: bool,
) {
    counts.fill(0);
    for row in 0..radius.min(h) {
        for (c, &m) in counts.iter_mut().zip(&src[row * w..(row + 1) * w]) {
            *c += u16::from(m);
        }
    }
    for row in 0..h {
        if row + radius < h {
            let add = &src[(row + radius) * w..(row + radius + 1) * w];
            for (c, &m) in counts.iter_mut().zip(add) {
                *c += u16::from(m);
            }
        }
        if row > radius {
            let remove = &src[(row - radius - 1) * w..(row - radius) * w];
            for (c, &m) in counts.iter_mut().zip(remove) {
                *c -= u16::from(m);
            }
        }
        let len = (row + radius + 1).min(h) - row.saturating_sub(radius);
        for (o, &c) in dst[row * w..(row + 1) * w].iter_mut().zip(counts.iter()) {
            *o = window_result(usize::from(c), len, erode);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose;

    /// An axis-aligned box in world coordinates; `dark_band` (heights) returns no depth, like the
    /// black parts of the paper's guitar.
    struct WorldBox {
        min: Point3<f64>,
        max: Point3<f64>,
        dark_band: Option<(f64, f64)>,
    }

    fn kinect_camera() -> Camera {
        let pose = Pose::looking_at(
            Point3::new(-0.5, 1.2, 1.5),
            Point3::new(2.4, 1.2, 0.0),
            Vector3::z(),
        )
        .unwrap();
        Camera::kinect_v1(pose)
    }

    /// Ray casting of a floor (z = 0), a wall at x = 4 and the boxes: depth in mm along the
    /// optical axis, 0 where nothing is hit or a dark band is hit.
    fn render(camera: &Camera, boxes: &[WorldBox]) -> Vec<u16> {
        let eye = camera.pose.camera_centre_world();
        let mut depth = vec![0u16; (camera.width * camera.height) as usize];
        for v in 0..camera.height {
            for u in 0..camera.width {
                let ray = camera.pixel_ray_world(f64::from(u), f64::from(v));
                let d = ray.direction.into_inner();
                let mut best = f64::INFINITY;
                let mut dark = false;
                if d.z < 0.0 {
                    best = -eye.z / d.z;
                }
                if d.x > 0.0 {
                    best = best.min((4.0 - eye.x) / d.x);
                }
                for b in boxes {
                    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
                    for k in 0..3 {
                        let (a, c) = ((b.min[k] - eye[k]) / d[k], (b.max[k] - eye[k]) / d[k]);
                        t0 = t0.max(a.min(c));
                        t1 = t1.min(a.max(c));
                    }
                    if t0 <= t1 && t0 < best {
                        best = t0;
                        let z = eye.z + d.z * t0;
                        dark = b.dark_band.is_some_and(|(lo, hi)| (lo..hi).contains(&z));
                    }
                }
                if best.is_finite() && !dark {
                    let z_cam = camera.pose.world_to_camera(&ray.at(best)).z;
                    depth[(v * camera.width + u) as usize] = (z_cam * 1000.0).round() as u16;
                }
            }
        }
        depth
    }

    fn projected_box(camera: &Camera, b: &WorldBox) -> PixelRect {
        let mut us = Vec::new();
        let mut vs = Vec::new();
        for &x in &[b.min.x, b.max.x] {
            for &y in &[b.min.y, b.max.y] {
                for &z in &[b.min.z, b.max.z] {
                    let p = camera.project_world(&Point3::new(x, y, z)).unwrap();
                    us.push(p.x);
                    vs.push(p.y);
                }
            }
        }
        let (u0, u1) = (
            us.iter().cloned().fold(f64::MAX, f64::min),
            us.iter().cloned().fold(f64::MIN, f64::max),
        );
        let (v0, v1) = (
            vs.iter().cloned().fold(f64::MAX, f64::min),
            vs.iter().cloned().fold(f64::MIN, f64::max),
        );
        PixelRect::new(
            u0.round() as i32,
            v0.round() as i32,
            (u1 - u0).round() as i32,
            (v1 - v0).round() as i32,
        )
    }

    /// A 0.4 m wide, 0.1 m thick, 1 m tall upright object centred on (2, 1.2), facing the
    /// camera, with an unmeasured band at 0.45..0.55 m that splits it in two.
    fn guitar_box() -> WorldBox {
        WorldBox {
            min: Point3::new(1.95, 1.0, 0.0),
            max: Point3::new(2.05, 1.4, 1.0),
            dark_band: Some((0.45, 0.55)),
        }
    }

    const GUITAR: ObjectSize = ObjectSize {
        width_m: 0.4,
        height_m: 1.0,
    };

    /// [`guitar_box`]'s axis: 0.05 m behind its 0.1 m thick front, 0.2 m behind its side.
    const GUITAR_AXIS: AxisDepth = AxisDepth {
        face_on_m: 0.05,
        edge_on_m: 0.2,
    };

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
                .object_position(&depth, &camera, Some(&floor), window, GUITAR_AXIS)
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
            .object_position(&depth, &camera, Some(&floor), window, GUITAR_AXIS)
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
                .object_position(&depth, &camera, Some(&floor), window, GUITAR_AXIS)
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

    #[test]
    fn opening_removes_specks_and_keeps_blocks() {
        // 6x5 mask: a 3x3 block and an isolated pixel.
        #[rustfmt::skip]
        let mut mask = vec![
            1, 1, 1, 0, 0, 0,
            1, 1, 1, 0, 0, 0,
            1, 1, 1, 0, 0, 0,
            0, 0, 0, 0, 1, 0,
            0, 0, 0, 0, 0, 0,
        ];
        let block = mask.clone();
        open_binary(&mut mask, &mut Vec::new(), 6, 5, 1);
        let mut expected = block;
        expected[3 * 6 + 4] = 0;
        assert_eq!(mask, expected);
    }

    #[test]
    fn running_count_opening_equals_the_definition() {
        // Oracle: erosion/dilation straight from the definition (min/max over the clipped
        // window), on a pseudo-random mask, radii 1 and 2.
        let (w, h) = (23, 17);
        let source: Vec<u8> = (0..w * h)
            .map(|i| u8::from((i * 7919 + i / 5) % 10 < 6))
            .collect();
        let window = |m: &[u8], r: usize, col: usize, row: usize, erode: bool| {
            let rows = row.saturating_sub(r)..(row + r + 1).min(h);
            let cols = col.saturating_sub(r)..(col + r + 1).min(w);
            let mut values = rows.flat_map(|y| cols.clone().map(move |x| m[y * w + x]));
            u8::from(if erode {
                values.all(|v| v != 0)
            } else {
                values.any(|v| v != 0)
            })
        };
        for radius in [1, 2] {
            let eroded: Vec<u8> = (0..w * h)
                .map(|i| window(&source, radius, i % w, i / w, true))
                .collect();
            let expected: Vec<u8> = (0..w * h)
                .map(|i| window(&eroded, radius, i % w, i / w, false))
                .collect();
            let mut mask = source.clone();
            open_binary(&mut mask, &mut Vec::new(), w, h, radius);
            assert_eq!(mask, expected, "radius {radius}");
        }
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
