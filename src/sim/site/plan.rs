//! How a survey is to be taken: the grid step, the tag's height, the dwell at each point and
//! the tag orientations, with the paper's values as defaults.

/// Reference points on a 0.4 m grid (paper, section III.C.1).
pub const PAPER_GRID_STEP_M: f64 = 0.4;

/// The tag is held still for one second at each reference point (paper, section III.C.1).
pub const SURVEY_DWELL_MS: i64 = 1000;

/// Four surveys, one per tag orientation (paper, section IV.B).
pub const PAPER_ORIENTATIONS_DEG: [f64; 4] = [0.0, 90.0, 180.0, 270.0];

/// Assumed: the tag sits about mid-height on an object standing on the floor (the paper's
/// guitar); the paper does not give it.
pub const TAG_HEIGHT_M: f64 = 0.5;

/// How a survey is taken: a grid over the floor including its edges, the tag at a fixed height,
/// held for `dwell_ms` at each point, once per orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyPlan {
    pub grid_step_m: f64,
    pub tag_height_m: f64,
    pub dwell_ms: i64,
    pub orientations_deg: Vec<f64>,
}

impl Default for SurveyPlan {
    fn default() -> Self {
        Self {
            grid_step_m: PAPER_GRID_STEP_M,
            tag_height_m: TAG_HEIGHT_M,
            dwell_ms: SURVEY_DWELL_MS,
            orientations_deg: PAPER_ORIENTATIONS_DEG.to_vec(),
        }
    }
}
