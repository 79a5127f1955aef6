//! What can be wrong with LLRP bytes.

use thiserror::Error;

/// An LLRP decoding or framing failure. Framing errors (`UnsupportedVersion`, `BadLength` of a
/// message header, `MessageTooLong`) leave the stream unusable; the others spoil one message.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum LlrpError {
    #[error("truncated {what}: needs {needed} bytes, {available} available")]
    Truncated {
        what: &'static str,
        needed: usize,
        available: usize,
    },
    #[error("{what} declares length {length}, below its minimum of {minimum}")]
    BadLength {
        what: &'static str,
        length: usize,
        minimum: usize,
    },
    #[error("LLRP version {version} is not supported (only version 1, LLRP 1.0.1)")]
    UnsupportedVersion { version: u8 },
    #[error("message of {length} bytes exceeds the limit of {max} bytes")]
    MessageTooLong { length: usize, max: usize },
    #[error(
        "TV parameter type {tv_type} is unknown, so its size and the rest of the {context} are too"
    )]
    UnknownTvParameter { tv_type: u8, context: &'static str },
    #[error("{context} lacks its {parameter}")]
    MissingParameter {
        context: &'static str,
        parameter: &'static str,
    },
    #[error("tag report has no {field} and no earlier report on this connection supplied one")]
    MissingField { field: &'static str },
    #[error("text in {what} is not UTF-8")]
    BadUtf8 { what: &'static str },
    #[error("message type {message_type} is not a client message this codec knows")]
    UnknownClientMessage { message_type: u16 },
    #[error("{what} value {value} is not supported")]
    Unsupported { what: &'static str, value: u32 },
}
