//! LLRP 1.0.1 type numbers (LLRP Toolkit `llrp-1x1-def.xml`; READERS.md) and the Impinj
//! extension numbers used here (llrpkit 0.3.0's Impinj definitions).

// Messages, client to reader.
pub const GET_READER_CAPABILITIES: u16 = 1;
pub const GET_READER_CONFIG: u16 = 2;
pub const SET_READER_CONFIG: u16 = 3;
pub const CLOSE_CONNECTION: u16 = 14;
pub const ADD_ROSPEC: u16 = 20;
pub const DELETE_ROSPEC: u16 = 21;
pub const START_ROSPEC: u16 = 22;
pub const STOP_ROSPEC: u16 = 23;
pub const ENABLE_ROSPEC: u16 = 24;
pub const DISABLE_ROSPEC: u16 = 25;
pub const GET_ROSPECS: u16 = 26;
pub const GET_ACCESSSPECS: u16 = 44;
pub const KEEPALIVE_ACK: u16 = 72;
pub const ENABLE_EVENTS_AND_REPORTS: u16 = 64;

// Messages, reader to client.
pub const CLOSE_CONNECTION_RESPONSE: u16 = 4;
pub const GET_READER_CAPABILITIES_RESPONSE: u16 = 11;
pub const GET_READER_CONFIG_RESPONSE: u16 = 12;
pub const SET_READER_CONFIG_RESPONSE: u16 = 13;
pub const ADD_ROSPEC_RESPONSE: u16 = 30;
pub const DELETE_ROSPEC_RESPONSE: u16 = 31;
pub const START_ROSPEC_RESPONSE: u16 = 32;
pub const STOP_ROSPEC_RESPONSE: u16 = 33;
pub const ENABLE_ROSPEC_RESPONSE: u16 = 34;
pub const DISABLE_ROSPEC_RESPONSE: u16 = 35;
pub const GET_ROSPECS_RESPONSE: u16 = 36;
pub const GET_ACCESSSPECS_RESPONSE: u16 = 54;
pub const RO_ACCESS_REPORT: u16 = 61;
pub const KEEPALIVE: u16 = 62;
pub const READER_EVENT_NOTIFICATION: u16 = 63;
pub const ERROR_MESSAGE: u16 = 100;

/// Vendor messages: u32 vendor, u8 subtype, then data.
pub const CUSTOM_MESSAGE: u16 = 1023;

// TLV parameters.
pub const PARAM_UTC_TIMESTAMP: u16 = 128;
pub const PARAM_UPTIME: u16 = 129;
pub const PARAM_GENERAL_DEVICE_CAPABILITIES: u16 = 137;
pub const PARAM_RO_SPEC: u16 = 177;
pub const PARAM_RO_BOUNDARY_SPEC: u16 = 178;
pub const PARAM_RO_SPEC_START_TRIGGER: u16 = 179;
pub const PARAM_RO_SPEC_STOP_TRIGGER: u16 = 182;
pub const PARAM_AI_SPEC: u16 = 183;
pub const PARAM_AI_SPEC_STOP_TRIGGER: u16 = 184;
pub const PARAM_INVENTORY_PARAMETER_SPEC: u16 = 186;
pub const PARAM_IDENTIFICATION: u16 = 218;
pub const PARAM_KEEPALIVE_SPEC: u16 = 220;
pub const PARAM_ANTENNA_PROPERTIES: u16 = 221;
pub const PARAM_RO_REPORT_SPEC: u16 = 237;
pub const PARAM_TAG_REPORT_CONTENT_SELECTOR: u16 = 238;
pub const PARAM_TAG_REPORT_DATA: u16 = 240;
pub const PARAM_EPC_DATA: u16 = 241;
pub const PARAM_READER_EVENT_NOTIFICATION_DATA: u16 = 246;
pub const PARAM_RO_SPEC_EVENT: u16 = 249;
pub const PARAM_READER_EXCEPTION_EVENT: u16 = 252;
pub const PARAM_ANTENNA_EVENT: u16 = 255;
pub const PARAM_CONNECTION_ATTEMPT_EVENT: u16 = 256;
pub const PARAM_CONNECTION_CLOSE_EVENT: u16 = 257;
pub const PARAM_LLRP_STATUS: u16 = 287;
pub const PARAM_CUSTOM: u16 = 1023;

// TV parameters.
pub const TV_ANTENNA_ID: u8 = 1;
pub const TV_FIRST_SEEN_UTC: u8 = 2;
pub const TV_FIRST_SEEN_UPTIME: u8 = 3;
pub const TV_LAST_SEEN_UTC: u8 = 4;
pub const TV_LAST_SEEN_UPTIME: u8 = 5;
pub const TV_PEAK_RSSI: u8 = 6;
pub const TV_CHANNEL_INDEX: u8 = 7;
pub const TV_TAG_SEEN_COUNT: u8 = 8;
pub const TV_RO_SPEC_ID: u8 = 9;
pub const TV_INVENTORY_PARAMETER_SPEC_ID: u8 = 10;
pub const TV_EPC_96: u8 = 13;
pub const TV_SPEC_INDEX: u8 = 14;
pub const TV_ACCESS_SPEC_ID: u8 = 16;

/// Value size of each LLRP 1.0.1 TV parameter; `None` for a type LLRP 1.0.1 does not define,
/// whose size (and so everything after it) is unknowable.
pub fn tv_value_len(tv_type: u8) -> Option<usize> {
    match tv_type {
        1 => Some(2),       // AntennaID u16
        2..=5 => Some(8),   // First/LastSeenTimestampUTC/Uptime u64 microseconds
        6 => Some(1),       // PeakRSSI s8 dBm
        7 | 8 => Some(2),   // ChannelIndex, TagSeenCount u16
        9 => Some(4),       // ROSpecID u32
        10..=12 => Some(2), // InventoryParameterSpecID, C1G2CRC, C1G2PC u16
        13 => Some(12),     // EPC-96
        14 | 15 => Some(2), // SpecIndex, ClientRequestOpSpecResult u16
        16 => Some(4),      // AccessSpecID u32
        17 => Some(2),      // OpSpecID u16
        18 => Some(4),      // C1G2SingulationDetails: two u16
        _ => None,
    }
}

/// Impinj's IANA Private Enterprise Number.
pub const IMPINJ_PEN: u32 = 25882;
/// IMPINJ_ENABLE_EXTENSIONS (custom message) and its response.
pub const IMPINJ_ENABLE_EXTENSIONS: u8 = 21;
pub const IMPINJ_ENABLE_EXTENSIONS_RESPONSE: u8 = 22;
/// ImpinjTagReportContentSelector, holding ImpinjEnablePeakRSSI (u16 mode, 1 = enabled).
pub const IMPINJ_TAG_REPORT_CONTENT_SELECTOR: u32 = 50;
pub const IMPINJ_ENABLE_PEAK_RSSI: u32 = 53;
/// ImpinjPeakRSSI in a TagReportData: s16 centi-dBm.
pub const IMPINJ_PEAK_RSSI: u32 = 57;
/// ImpinjEnableRFPhaseAngle (u16 mode) and the ImpinjRFPhaseAngle it adds to each report: u16,
/// 0 to 4095 over one turn.
pub const IMPINJ_ENABLE_RF_PHASE_ANGLE: u32 = 52;
pub const IMPINJ_RF_PHASE_ANGLE: u32 = 56;
/// ImpinjEnableRFDopplerFrequency (u16 mode) and the ImpinjRFDopplerFrequency it adds: s16 in
/// sixteenths of a hertz.
pub const IMPINJ_ENABLE_RF_DOPPLER_FREQUENCY: u32 = 67;
pub const IMPINJ_RF_DOPPLER_FREQUENCY: u32 = 68;
/// ImpinjRFPhaseAngle units per turn, and ImpinjRFDopplerFrequency units per hertz.
pub const IMPINJ_PHASE_UNITS_PER_TURN: f64 = 4096.0;
pub const IMPINJ_DOPPLER_UNITS_PER_HZ: f64 = 16.0;

/// LLRPStatus code for success.
pub const STATUS_SUCCESS: u16 = 0;
/// ConnectionAttemptEvent status for success; the others say why the reader refused.
pub const CONNECTION_SUCCESS: u16 = 0;
