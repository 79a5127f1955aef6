//! Per-component sums of the labelled pixels, and merging them.

/// Per-component sums gathered in one pass over the labelled region.
#[derive(Debug, Clone, Copy)]
pub(super) struct ComponentStats {
    pub(super) pixels: usize,
    pub(super) sum_world_x: f64,
    pub(super) sum_world_y: f64,
    pub(super) sum_z: f64,
    pub(super) top_height_m: f64,
    /// Floor footprint: world x, y extent.
    pub(super) min_world_x: f64,
    pub(super) max_world_x: f64,
    pub(super) min_world_y: f64,
    pub(super) max_world_y: f64,
    pub(super) min_u: i32,
    pub(super) max_u: i32,
    pub(super) min_v: i32,
    pub(super) max_v: i32,
}

impl ComponentStats {
    pub(super) fn empty() -> Self {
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

    pub(super) fn absorb(&mut self, other: &ComponentStats) {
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

    pub(super) fn mean_world_xy(&self) -> (f64, f64) {
        let n = self.pixels as f64;
        (self.sum_world_x / n, self.sum_world_y / n)
    }

    /// Diagonal of the floor footprint if `other` were merged in.
    pub(super) fn merged_footprint_m(&self, other: &ComponentStats) -> f64 {
        let dx = self.max_world_x.max(other.max_world_x) - self.min_world_x.min(other.min_world_x);
        let dy = self.max_world_y.max(other.max_world_y) - self.min_world_y.min(other.min_world_y);
        dx.hypot(dy)
    }

    pub(super) fn mean_z(&self) -> f64 {
        self.sum_z / self.pixels as f64
    }
}
