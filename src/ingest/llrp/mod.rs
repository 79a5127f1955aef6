//! LLRP 1.0.1 (EPCglobal Low Level Reader Protocol) over byte slices: message framing, the
//! reader's reports, events and responses, the client's set-up messages, and the per-connection
//! rule that an absent field keeps its last value. See READERS.md for the flow and the facts.
//!
//! Everything but `session` is synchronous over byte slices; `session` is the tokio client on
//! top.

pub mod client_message;
pub mod error;
pub mod framing;
pub mod header;
pub mod inspect;
mod param;
pub mod reader_message;
pub mod report_state;
pub mod session;
pub mod types;

pub use client_message::{ClientMessage, ContentSelector, RoSpec, StartTrigger};
pub use error::LlrpError;
pub use framing::{DEFAULT_MAX_MESSAGE_LEN, Frame, FrameSplitter};
pub use header::{HEADER_LEN, MessageHeader};
pub use reader_message::{
    AntennaProperties, Epc, EventTimestamp, GeneralDeviceCapabilities, LlrpStatus, ReaderEvent,
    ReaderEventNotification, ReaderMessage, TagReport,
};
pub use report_state::{ReportState, TagRead};
