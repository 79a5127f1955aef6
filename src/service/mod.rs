//! The use cases of the HTTP shell, between the handlers and the core: plain async functions
//! over [`AppState`](crate::state::AppState) that return [`ServiceError`], never HTTP types.
//!
//! A handler extracts and validates its request, calls one function here and maps the result;
//! what a use case does to the store, the tracker, the workers and the event bus lives here.

pub mod captures;
pub mod detectors;
pub mod devices;
mod error;
pub mod floorplans;
pub mod frames;
mod image_end;
pub mod impinj;
pub mod lookup;
pub mod readings;
pub mod sites;
pub mod teaching;
pub mod tokens;
pub mod transfer;
pub mod tuning;

pub use error::{ServiceError, ServiceResult, TrainingError};
