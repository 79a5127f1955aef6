//! Simulation that stands in for the paper's room: the RFID site (propagation, reads, surveys)
//! and the RGB-D scene renderer.

pub mod raycast;
pub mod rssi;
pub mod samples;
pub mod scene;
pub mod site;
pub mod texture;

pub use rssi::{AntennaPose, PropagationModel, TagPose};
pub use site::{
    Floor, ReaderLayout, SimFingerprint, SimRead, SimReader, SimSite, SimTagRead, SiteError,
    SurveyPlan,
};
