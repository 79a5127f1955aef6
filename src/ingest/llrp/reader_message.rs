//! Messages a reader sends: tag reports, events, keepalives, errors and responses. Decoding is
//! what a client needs; encoding exists so tests and benches can play the reader.
//!
//! Unknown parameters are skipped by their length; unknown messages decode as `Other`.

use super::LlrpError;
use super::header::{HEADER_LEN, MessageHeader, frame};
use super::param::{Cursor, CustomParam, Params, RawParam, Writer};
use super::types::*;

/// LLRPStatus: a status code (0 = success) and the reader's description of a failure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LlrpStatus {
    pub code: u16,
    pub description: String,
}

impl LlrpStatus {
    pub fn success() -> Self {
        Self {
            code: STATUS_SUCCESS,
            description: String::new(),
        }
    }

    pub fn is_success(&self) -> bool {
        self.code == STATUS_SUCCESS
    }

    fn decode(body: &[u8]) -> Result<Self, LlrpError> {
        let mut cursor = Cursor::new(body);
        let code = cursor.u16("LLRPStatus code")?;
        let description = cursor.utf8v("LLRPStatus description")?;
        // FieldError and ParameterError may follow; the description says enough.
        Ok(Self { code, description })
    }

    fn encode(&self, w: &mut Writer) {
        w.tlv(PARAM_LLRP_STATUS, |w| {
            w.u16(self.code);
            w.utf8v(&self.description);
        });
    }
}

/// A tag's EPC with its length in bits (EPC-96 is 96; EPCData can carry any length).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Epc {
    bit_len: u16,
    bytes: Vec<u8>,
}

impl Epc {
    /// An EPC of whole bytes. Longer than 8191 bytes cannot be expressed in LLRP and is cut.
    pub fn from_bytes(bytes: &[u8]) -> Self {
        let bytes = &bytes[..bytes.len().min(usize::from(u16::MAX / 8))];
        Self {
            bit_len: (bytes.len() * 8) as u16,
            bytes: bytes.to_vec(),
        }
    }

    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    pub fn bit_len(&self) -> u16 {
        self.bit_len
    }

    /// Upper-case hex, as Impinj's `epcHex` and most reader software show it.
    pub fn hex(&self) -> String {
        const DIGITS: &[u8; 16] = b"0123456789ABCDEF";
        let mut out = String::with_capacity(self.bytes.len() * 2);
        for byte in &self.bytes {
            out.push(char::from(DIGITS[usize::from(byte >> 4)]));
            out.push(char::from(DIGITS[usize::from(byte & 0xF)]));
        }
        out
    }

    fn decode_epc_data(body: &[u8]) -> Result<Self, LlrpError> {
        let mut cursor = Cursor::new(body);
        let bit_len = cursor.u16("EPCData bit count")?;
        let bytes = cursor.take(usize::from(bit_len).div_ceil(8), "EPCData bits")?;
        Ok(Self {
            bit_len,
            bytes: bytes.to_vec(),
        })
    }

    fn encode(&self, w: &mut Writer) {
        if self.bit_len == 96 && self.bytes.len() == 12 {
            w.tv(TV_EPC_96, &self.bytes);
        } else {
            w.tlv(PARAM_EPC_DATA, |w| {
                w.u16(self.bit_len);
                w.bytes(&self.bytes);
            });
        }
    }
}

/// One TagReportData as sent: every field but the EPC is optional. An absent field that was
/// enabled means "same as the last one" (see `report_state`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TagReport {
    pub epc: Epc,
    pub rospec_id: Option<u32>,
    pub spec_index: Option<u16>,
    pub inventory_parameter_spec_id: Option<u16>,
    pub antenna_id: Option<u16>,
    pub peak_rssi_dbm: Option<i8>,
    pub channel_index: Option<u16>,
    /// Microseconds since the Unix epoch.
    pub first_seen_utc_us: Option<u64>,
    pub first_seen_uptime_us: Option<u64>,
    pub last_seen_utc_us: Option<u64>,
    pub last_seen_uptime_us: Option<u64>,
    pub tag_seen_count: Option<u16>,
    pub access_spec_id: Option<u32>,
    /// Impinj's sub-dB peak RSSI (PEN 25882, subtype 57), in hundredths of a dBm.
    pub impinj_peak_rssi_cdbm: Option<i16>,
    /// ImpinjRFPhaseAngle (subtype 56): 0 to 4095 over one turn.
    pub impinj_phase_angle: Option<u16>,
    /// ImpinjRFDopplerFrequency (subtype 68): sixteenths of a hertz.
    pub impinj_doppler: Option<i16>,
}

impl TagReport {
    pub fn new(epc: Epc) -> Self {
        Self {
            epc,
            rospec_id: None,
            spec_index: None,
            inventory_parameter_spec_id: None,
            antenna_id: None,
            peak_rssi_dbm: None,
            channel_index: None,
            first_seen_utc_us: None,
            first_seen_uptime_us: None,
            last_seen_utc_us: None,
            last_seen_uptime_us: None,
            tag_seen_count: None,
            access_spec_id: None,
            impinj_peak_rssi_cdbm: None,
            impinj_phase_angle: None,
            impinj_doppler: None,
        }
    }

    fn decode(body: &[u8]) -> Result<Self, LlrpError> {
        let mut epc = None;
        let mut report = TagReport::new(Epc {
            bit_len: 0,
            bytes: Vec::new(),
        });
        for param in Params::new(body, "TagReportData") {
            match param? {
                RawParam::Tv { tv_type, value } => match tv_type {
                    TV_EPC_96 => {
                        epc = Some(Epc {
                            bit_len: 96,
                            bytes: value.to_vec(),
                        })
                    }
                    TV_ANTENNA_ID => report.antenna_id = Some(be_u16(value)),
                    TV_PEAK_RSSI => report.peak_rssi_dbm = Some(value[0] as i8),
                    TV_CHANNEL_INDEX => report.channel_index = Some(be_u16(value)),
                    TV_FIRST_SEEN_UTC => report.first_seen_utc_us = Some(be_u64(value)),
                    TV_FIRST_SEEN_UPTIME => report.first_seen_uptime_us = Some(be_u64(value)),
                    TV_LAST_SEEN_UTC => report.last_seen_utc_us = Some(be_u64(value)),
                    TV_LAST_SEEN_UPTIME => report.last_seen_uptime_us = Some(be_u64(value)),
                    TV_TAG_SEEN_COUNT => report.tag_seen_count = Some(be_u16(value)),
                    TV_RO_SPEC_ID => report.rospec_id = Some(be_u32(value)),
                    TV_SPEC_INDEX => report.spec_index = Some(be_u16(value)),
                    TV_INVENTORY_PARAMETER_SPEC_ID => {
                        report.inventory_parameter_spec_id = Some(be_u16(value))
                    }
                    TV_ACCESS_SPEC_ID => report.access_spec_id = Some(be_u32(value)),
                    _ => {}
                },
                RawParam::Tlv {
                    tlv_type: PARAM_EPC_DATA,
                    body,
                } => epc = Some(Epc::decode_epc_data(body)?),
                RawParam::Tlv {
                    tlv_type: PARAM_CUSTOM,
                    body,
                } => {
                    let custom = CustomParam::parse(body)?;
                    let mut data = Cursor::new(custom.data);
                    match (custom.vendor, custom.subtype) {
                        (IMPINJ_PEN, IMPINJ_PEAK_RSSI) => {
                            report.impinj_peak_rssi_cdbm = Some(data.i16("ImpinjPeakRSSI")?)
                        }
                        (IMPINJ_PEN, IMPINJ_RF_PHASE_ANGLE) => {
                            report.impinj_phase_angle = Some(data.u16("ImpinjRFPhaseAngle")?)
                        }
                        (IMPINJ_PEN, IMPINJ_RF_DOPPLER_FREQUENCY) => {
                            report.impinj_doppler = Some(data.i16("ImpinjRFDopplerFrequency")?)
                        }
                        _ => {}
                    }
                }
                RawParam::Tlv { .. } => {}
            }
        }
        report.epc = epc.ok_or(LlrpError::MissingParameter {
            context: "TagReportData",
            parameter: "EPCData or EPC-96",
        })?;
        Ok(report)
    }

    fn encode(&self, w: &mut Writer) {
        w.tlv(PARAM_TAG_REPORT_DATA, |w| {
            self.epc.encode(w);
            if let Some(v) = self.rospec_id {
                w.tv(TV_RO_SPEC_ID, &v.to_be_bytes());
            }
            if let Some(v) = self.spec_index {
                w.tv(TV_SPEC_INDEX, &v.to_be_bytes());
            }
            if let Some(v) = self.inventory_parameter_spec_id {
                w.tv(TV_INVENTORY_PARAMETER_SPEC_ID, &v.to_be_bytes());
            }
            if let Some(v) = self.antenna_id {
                w.tv(TV_ANTENNA_ID, &v.to_be_bytes());
            }
            if let Some(v) = self.peak_rssi_dbm {
                w.tv(TV_PEAK_RSSI, &v.to_be_bytes());
            }
            if let Some(v) = self.channel_index {
                w.tv(TV_CHANNEL_INDEX, &v.to_be_bytes());
            }
            if let Some(v) = self.first_seen_utc_us {
                w.tv(TV_FIRST_SEEN_UTC, &v.to_be_bytes());
            }
            if let Some(v) = self.first_seen_uptime_us {
                w.tv(TV_FIRST_SEEN_UPTIME, &v.to_be_bytes());
            }
            if let Some(v) = self.last_seen_utc_us {
                w.tv(TV_LAST_SEEN_UTC, &v.to_be_bytes());
            }
            if let Some(v) = self.last_seen_uptime_us {
                w.tv(TV_LAST_SEEN_UPTIME, &v.to_be_bytes());
            }
            if let Some(v) = self.tag_seen_count {
                w.tv(TV_TAG_SEEN_COUNT, &v.to_be_bytes());
            }
            if let Some(v) = self.access_spec_id {
                w.tv(TV_ACCESS_SPEC_ID, &v.to_be_bytes());
            }
            if let Some(v) = self.impinj_peak_rssi_cdbm {
                w.custom(IMPINJ_PEN, IMPINJ_PEAK_RSSI, |w| w.i16(v));
            }
            if let Some(v) = self.impinj_phase_angle {
                w.custom(IMPINJ_PEN, IMPINJ_RF_PHASE_ANGLE, |w| w.u16(v));
            }
            if let Some(v) = self.impinj_doppler {
                w.custom(IMPINJ_PEN, IMPINJ_RF_DOPPLER_FREQUENCY, |w| w.i16(v));
            }
        });
    }
}

/// When a reader event happened: UTC microseconds, or microseconds since the reader booted
/// (readers without a clock).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventTimestamp {
    UtcUs(u64),
    UptimeUs(u64),
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReaderEvent {
    /// Status 0 = accepted; otherwise the reader refused this connection (another client holds
    /// it: 1, 2 or 4; another reason: 3).
    ConnectionAttempt {
        status: u16,
    },
    ConnectionClose,
    /// Event type 0 = start, 1 = end, 2 = preempted.
    RoSpec {
        event_type: u8,
        rospec_id: u32,
    },
    Antenna {
        connected: bool,
        antenna_id: u16,
    },
    ReaderException {
        message: String,
    },
    /// An event this codec does not look into, by parameter type.
    Other {
        parameter_type: u16,
    },
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReaderEventNotification {
    pub timestamp: EventTimestamp,
    pub events: Vec<ReaderEvent>,
}

impl ReaderEventNotification {
    fn decode(body: &[u8]) -> Result<Self, LlrpError> {
        let data = find_tlv(
            body,
            "READER_EVENT_NOTIFICATION",
            PARAM_READER_EVENT_NOTIFICATION_DATA,
        )?
        .ok_or(LlrpError::MissingParameter {
            context: "READER_EVENT_NOTIFICATION",
            parameter: "ReaderEventNotificationData",
        })?;
        let mut timestamp = None;
        let mut events = Vec::new();
        for param in Params::new(data, "ReaderEventNotificationData") {
            let RawParam::Tlv { tlv_type, body } = param? else {
                continue;
            };
            let mut cursor = Cursor::new(body);
            match tlv_type {
                PARAM_UTC_TIMESTAMP => {
                    timestamp = Some(EventTimestamp::UtcUs(cursor.u64("UTCTimestamp")?))
                }
                PARAM_UPTIME => timestamp = Some(EventTimestamp::UptimeUs(cursor.u64("Uptime")?)),
                PARAM_CONNECTION_ATTEMPT_EVENT => events.push(ReaderEvent::ConnectionAttempt {
                    status: cursor.u16("ConnectionAttemptEvent status")?,
                }),
                PARAM_CONNECTION_CLOSE_EVENT => events.push(ReaderEvent::ConnectionClose),
                PARAM_RO_SPEC_EVENT => events.push(ReaderEvent::RoSpec {
                    event_type: cursor.u8("ROSpecEvent type")?,
                    rospec_id: cursor.u32("ROSpecEvent ROSpecID")?,
                }),
                PARAM_ANTENNA_EVENT => events.push(ReaderEvent::Antenna {
                    connected: cursor.u8("AntennaEvent type")? == 1,
                    antenna_id: cursor.u16("AntennaEvent AntennaID")?,
                }),
                PARAM_READER_EXCEPTION_EVENT => events.push(ReaderEvent::ReaderException {
                    message: cursor.utf8v("ReaderExceptionEvent message")?,
                }),
                parameter_type => events.push(ReaderEvent::Other { parameter_type }),
            }
        }
        let timestamp = timestamp.ok_or(LlrpError::MissingParameter {
            context: "ReaderEventNotificationData",
            parameter: "UTCTimestamp or Uptime",
        })?;
        Ok(Self { timestamp, events })
    }

    fn encode(&self, w: &mut Writer) {
        w.tlv(PARAM_READER_EVENT_NOTIFICATION_DATA, |w| {
            match self.timestamp {
                EventTimestamp::UtcUs(us) => w.tlv(PARAM_UTC_TIMESTAMP, |w| w.u64(us)),
                EventTimestamp::UptimeUs(us) => w.tlv(PARAM_UPTIME, |w| w.u64(us)),
            }
            for event in &self.events {
                match event {
                    ReaderEvent::ConnectionAttempt { status } => {
                        w.tlv(PARAM_CONNECTION_ATTEMPT_EVENT, |w| w.u16(*status))
                    }
                    ReaderEvent::ConnectionClose => w.tlv(PARAM_CONNECTION_CLOSE_EVENT, |_| {}),
                    ReaderEvent::RoSpec {
                        event_type,
                        rospec_id,
                    } => {
                        w.tlv(PARAM_RO_SPEC_EVENT, |w| {
                            w.u8(*event_type);
                            w.u32(*rospec_id);
                            w.u32(0); // PreemptingROSpecID
                        })
                    }
                    ReaderEvent::Antenna {
                        connected,
                        antenna_id,
                    } => w.tlv(PARAM_ANTENNA_EVENT, |w| {
                        w.u8(u8::from(*connected));
                        w.u16(*antenna_id);
                    }),
                    ReaderEvent::ReaderException { message } => {
                        w.tlv(PARAM_READER_EXCEPTION_EVENT, |w| w.utf8v(message))
                    }
                    ReaderEvent::Other { parameter_type } => w.tlv(*parameter_type, |_| {}),
                }
            }
        });
    }
}

/// GeneralDeviceCapabilities: who made the reader and what it can do.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GeneralDeviceCapabilities {
    pub max_antennas: u16,
    pub can_set_antenna_properties: bool,
    pub has_utc_clock: bool,
    /// IANA Private Enterprise Number: 25882 is Impinj.
    pub manufacturer_pen: u32,
    pub model: u32,
    pub firmware_version: String,
}

impl GeneralDeviceCapabilities {
    const CAN_SET_ANTENNA_PROPERTIES: u16 = 0x8000;
    const HAS_UTC_CLOCK: u16 = 0x4000;

    fn decode(body: &[u8]) -> Result<Self, LlrpError> {
        let mut cursor = Cursor::new(body);
        let max_antennas = cursor.u16("GeneralDeviceCapabilities antennas")?;
        let flags = cursor.u16("GeneralDeviceCapabilities flags")?;
        Ok(Self {
            max_antennas,
            can_set_antenna_properties: flags & Self::CAN_SET_ANTENNA_PROPERTIES != 0,
            has_utc_clock: flags & Self::HAS_UTC_CLOCK != 0,
            manufacturer_pen: cursor.u32("GeneralDeviceCapabilities manufacturer")?,
            model: cursor.u32("GeneralDeviceCapabilities model")?,
            firmware_version: cursor.utf8v("GeneralDeviceCapabilities firmware")?,
        })
    }

    fn encode(&self, w: &mut Writer) {
        w.tlv(PARAM_GENERAL_DEVICE_CAPABILITIES, |w| {
            w.u16(self.max_antennas);
            let mut flags = 0;
            if self.can_set_antenna_properties {
                flags |= Self::CAN_SET_ANTENNA_PROPERTIES;
            }
            if self.has_utc_clock {
                flags |= Self::HAS_UTC_CLOCK;
            }
            w.u16(flags);
            w.u32(self.manufacturer_pen);
            w.u32(self.model);
            w.utf8v(&self.firmware_version);
        });
    }
}

/// AntennaProperties from GET_READER_CONFIG_RESPONSE.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AntennaProperties {
    pub connected: bool,
    pub antenna_id: u16,
    /// Hundredths of a dBi.
    pub gain_cdbi: i16,
}

impl AntennaProperties {
    fn decode(body: &[u8]) -> Result<Self, LlrpError> {
        let mut cursor = Cursor::new(body);
        Ok(Self {
            connected: cursor.u8("AntennaProperties connected")? & 0x80 != 0,
            antenna_id: cursor.u16("AntennaProperties AntennaID")?,
            gain_cdbi: cursor.i16("AntennaProperties gain")?,
        })
    }

    fn encode(&self, w: &mut Writer) {
        w.tlv(PARAM_ANTENNA_PROPERTIES, |w| {
            w.u8(if self.connected { 0x80 } else { 0 });
            w.u16(self.antenna_id);
            w.i16(self.gain_cdbi);
        });
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReaderMessage {
    RoAccessReport {
        tags: Vec<TagReport>,
    },
    ReaderEventNotification(ReaderEventNotification),
    Keepalive,
    ErrorMessage {
        status: LlrpStatus,
    },
    GetReaderCapabilitiesResponse {
        status: LlrpStatus,
        general: Option<GeneralDeviceCapabilities>,
    },
    GetReaderConfigResponse {
        status: LlrpStatus,
        /// Identification's ReaderID (a MAC address or an EPC).
        reader_id: Option<Vec<u8>>,
        antennas: Vec<AntennaProperties>,
    },
    /// Any other response that carries only an LLRPStatus worth reading (SET_READER_CONFIG,
    /// the ROSpec operations, CLOSE_CONNECTION, GET_ROSPECS, ...).
    Response {
        message_type: u16,
        status: LlrpStatus,
    },
    /// A vendor message; `status` is read for IMPINJ_ENABLE_EXTENSIONS_RESPONSE.
    Custom {
        vendor: u32,
        subtype: u8,
        status: Option<LlrpStatus>,
    },
    /// A message type this codec does not decode.
    Other {
        message_type: u16,
    },
}

/// Reader-to-client response types that carry an LLRPStatus first.
const STATUS_RESPONSES: [u16; 14] = [
    CLOSE_CONNECTION_RESPONSE,
    SET_READER_CONFIG_RESPONSE,
    ADD_ROSPEC_RESPONSE,
    DELETE_ROSPEC_RESPONSE,
    START_ROSPEC_RESPONSE,
    STOP_ROSPEC_RESPONSE,
    ENABLE_ROSPEC_RESPONSE,
    DISABLE_ROSPEC_RESPONSE,
    GET_ROSPECS_RESPONSE,
    GET_ACCESSSPECS_RESPONSE,
    // ADD_, DELETE_, ENABLE_ and DISABLE_ACCESSSPEC_RESPONSE.
    50,
    51,
    52,
    53,
];

impl ReaderMessage {
    /// Decodes one whole message (header and body).
    pub fn decode(frame: &[u8]) -> Result<(MessageHeader, Self), LlrpError> {
        let header = MessageHeader::parse(frame)?;
        let length = header.length as usize;
        if frame.len() < length {
            return Err(LlrpError::Truncated {
                what: "message",
                needed: length,
                available: frame.len(),
            });
        }
        Ok((
            header,
            Self::decode_body(header.message_type, &frame[HEADER_LEN..length])?,
        ))
    }

    /// Decodes a message body of the given type (EdgeX's fixtures are bodies).
    pub fn decode_body(message_type: u16, body: &[u8]) -> Result<Self, LlrpError> {
        Ok(match message_type {
            RO_ACCESS_REPORT => {
                let mut tags = Vec::new();
                for param in Params::new(body, "RO_ACCESS_REPORT") {
                    if let RawParam::Tlv {
                        tlv_type: PARAM_TAG_REPORT_DATA,
                        body,
                    } = param?
                    {
                        tags.push(TagReport::decode(body)?);
                    }
                }
                Self::RoAccessReport { tags }
            }
            READER_EVENT_NOTIFICATION => {
                Self::ReaderEventNotification(ReaderEventNotification::decode(body)?)
            }
            KEEPALIVE => Self::Keepalive,
            ERROR_MESSAGE => Self::ErrorMessage {
                status: status_of(body, "ERROR_MESSAGE")?,
            },
            GET_READER_CAPABILITIES_RESPONSE => {
                let context = "GET_READER_CAPABILITIES_RESPONSE";
                let general = find_tlv(body, context, PARAM_GENERAL_DEVICE_CAPABILITIES)?
                    .map(GeneralDeviceCapabilities::decode)
                    .transpose()?;
                Self::GetReaderCapabilitiesResponse {
                    status: status_of(body, context)?,
                    general,
                }
            }
            GET_READER_CONFIG_RESPONSE => {
                let context = "GET_READER_CONFIG_RESPONSE";
                let mut reader_id = None;
                let mut antennas = Vec::new();
                for param in Params::new(body, context) {
                    match param? {
                        RawParam::Tlv {
                            tlv_type: PARAM_IDENTIFICATION,
                            body,
                        } => {
                            let mut cursor = Cursor::new(body);
                            cursor.u8("Identification type")?;
                            let len = usize::from(cursor.u16("Identification length")?);
                            reader_id = Some(cursor.take(len, "Identification ReaderID")?.to_vec());
                        }
                        RawParam::Tlv {
                            tlv_type: PARAM_ANTENNA_PROPERTIES,
                            body,
                        } => antennas.push(AntennaProperties::decode(body)?),
                        _ => {}
                    }
                }
                Self::GetReaderConfigResponse {
                    status: status_of(body, context)?,
                    reader_id,
                    antennas,
                }
            }
            CUSTOM_MESSAGE => {
                let mut cursor = Cursor::new(body);
                let vendor = cursor.u32("custom message vendor")?;
                let subtype = cursor.u8("custom message subtype")?;
                let status = if (vendor, subtype) == (IMPINJ_PEN, IMPINJ_ENABLE_EXTENSIONS_RESPONSE)
                {
                    Some(status_of(
                        cursor.rest(),
                        "IMPINJ_ENABLE_EXTENSIONS_RESPONSE",
                    )?)
                } else {
                    None
                };
                Self::Custom {
                    vendor,
                    subtype,
                    status,
                }
            }
            message_type if STATUS_RESPONSES.contains(&message_type) => Self::Response {
                message_type,
                status: status_of(body, "response")?,
            },
            message_type => Self::Other { message_type },
        })
    }

    pub fn message_type(&self) -> u16 {
        match self {
            Self::RoAccessReport { .. } => RO_ACCESS_REPORT,
            Self::ReaderEventNotification(_) => READER_EVENT_NOTIFICATION,
            Self::Keepalive => KEEPALIVE,
            Self::ErrorMessage { .. } => ERROR_MESSAGE,
            Self::GetReaderCapabilitiesResponse { .. } => GET_READER_CAPABILITIES_RESPONSE,
            Self::GetReaderConfigResponse { .. } => GET_READER_CONFIG_RESPONSE,
            Self::Response { message_type, .. } | Self::Other { message_type } => *message_type,
            Self::Custom { .. } => CUSTOM_MESSAGE,
        }
    }

    /// The status a response carries, if it is one.
    pub fn status(&self) -> Option<&LlrpStatus> {
        match self {
            Self::ErrorMessage { status }
            | Self::GetReaderCapabilitiesResponse { status, .. }
            | Self::GetReaderConfigResponse { status, .. }
            | Self::Response { status, .. } => Some(status),
            Self::Custom { status, .. } => status.as_ref(),
            _ => None,
        }
    }

    /// The whole message with this id.
    pub fn encode(&self, message_id: u32) -> Vec<u8> {
        let mut w = Writer::with_capacity(64);
        self.encode_body(&mut w);
        frame(self.message_type(), message_id, &w.buf)
    }

    fn encode_body(&self, w: &mut Writer) {
        match self {
            Self::RoAccessReport { tags } => tags.iter().for_each(|tag| tag.encode(w)),
            Self::ReaderEventNotification(notification) => notification.encode(w),
            Self::Keepalive | Self::Other { .. } => {}
            Self::ErrorMessage { status } | Self::Response { status, .. } => status.encode(w),
            Self::GetReaderCapabilitiesResponse { status, general } => {
                status.encode(w);
                if let Some(general) = general {
                    general.encode(w);
                }
            }
            Self::GetReaderConfigResponse {
                status,
                reader_id,
                antennas,
            } => {
                status.encode(w);
                if let Some(reader_id) = reader_id {
                    w.tlv(PARAM_IDENTIFICATION, |w| {
                        w.u8(0); // IDType: MAC address
                        w.u16(reader_id.len() as u16);
                        w.bytes(reader_id);
                    });
                }
                antennas.iter().for_each(|antenna| antenna.encode(w));
            }
            Self::Custom {
                vendor,
                subtype,
                status,
            } => {
                w.u32(*vendor);
                w.u8(*subtype);
                if let Some(status) = status {
                    status.encode(w);
                }
            }
        }
    }
}

/// The body of the first TLV of `tlv_type` among the top-level parameters.
fn find_tlv<'a>(
    body: &'a [u8],
    context: &'static str,
    tlv_type: u16,
) -> Result<Option<&'a [u8]>, LlrpError> {
    for param in Params::new(body, context) {
        if let RawParam::Tlv {
            tlv_type: found,
            body,
        } = param?
        {
            if found == tlv_type {
                return Ok(Some(body));
            }
        }
    }
    Ok(None)
}

fn status_of(body: &[u8], context: &'static str) -> Result<LlrpStatus, LlrpError> {
    let status_body =
        find_tlv(body, context, PARAM_LLRP_STATUS)?.ok_or(LlrpError::MissingParameter {
            context,
            parameter: "LLRPStatus",
        })?;
    LlrpStatus::decode(status_body)
}

// TV values have the size `tv_value_len` gave them, so these cannot fail.
fn be_u16(value: &[u8]) -> u16 {
    u16::from_be_bytes([value[0], value[1]])
}

fn be_u32(value: &[u8]) -> u32 {
    u32::from_be_bytes([value[0], value[1], value[2], value[3]])
}

fn be_u64(value: &[u8]) -> u64 {
    let mut bytes = [0u8; 8];
    bytes.copy_from_slice(&value[..8]);
    u64::from_be_bytes(bytes)
}
