//! Real reader protocols: LLRP clients and Impinj IoT events.

pub mod impinj;
pub mod llrp;
pub mod network;
