//! Simulation: the RFID site (propagation, reads, surveys) that stands in for the paper's room.

pub mod rssi;
pub mod site;

pub use rssi::{AntennaPose, PropagationModel, TagPose};
pub use site::{
    Floor, ReaderLayout, SimFingerprint, SimRead, SimReader, SimSite, SimTagRead, SiteError,
    SurveyPlan,
};
