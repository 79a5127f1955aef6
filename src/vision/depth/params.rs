//! What is searched for and how the segmentation is tuned.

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
