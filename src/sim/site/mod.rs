//! A simulated RFID site: the floor, its reader antennas, the room's fixed shadowing and the
//! survey plan, answering "which reads would the readers report for this tag in this window".
//!
//! The room is fixed by the seed: every call sees the same shadowing field, so a survey and
//! later queries agree up to per-read noise and the drift of the chosen day. Per-read
//! randomness (noise, read timing) comes from the caller's rng.
//!
//! Split by job: `layout` is where the floor lies and the antennas stand, `plan` how a survey is
//! to be taken, `room` the site itself (checked configuration, seeded random fields, mean
//! RSSI), `reads` what the readers report for tags in a window, and `survey` the fingerprints
//! a survey gives.

mod layout;
mod plan;
mod reads;
mod room;
mod survey;

pub use layout::{
    ANTENNA_SETBACK_M, Floor, PAPER_ANTENNA_HEIGHT_M, PAPER_FLOOR_LENGTH_M, PAPER_FLOOR_WIDTH_M,
    READ_RATE_PER_S, ReaderLayout, SimReader,
};
pub use plan::{
    PAPER_GRID_STEP_M, PAPER_ORIENTATIONS_DEG, SURVEY_DWELL_MS, SurveyPlan, TAG_HEIGHT_M,
};
pub use reads::{SimRead, SimTagRead};
pub use room::{SimSite, SiteError};
pub use survey::{SimFingerprint, mean_rssi_per_reader, survey_name};
