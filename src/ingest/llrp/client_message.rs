//! Messages a client sends: the flow of READERS.md from GET_READER_CAPABILITIES to
//! CLOSE_CONNECTION. Encoding is what a client needs; decoding lets tests play the reader and
//! check round trips.

use super::LlrpError;
use super::header::{HEADER_LEN, MessageHeader, frame};
use super::param::{Cursor, CustomParam, Params, RawParam, Writer};
use super::types::*;

/// EPCGlobal Class 1 Gen 2, the only air protocol of LLRP 1.0.1 (AirProtocols enumeration).
const PROTOCOL_EPC_GEN2: u8 = 1;
/// ROReportTrigger Upon_N_Tags_Or_End_Of_ROSpec: a report every N tags.
const REPORT_UPON_N_TAGS_OR_END_OF_ROSPEC: u8 = 2;
/// ROSpec CurrentState Disabled: the state an ADD_ROSPEC must give.
const ROSPEC_STATE_DISABLED: u8 = 0;
const KEEPALIVE_NULL: u8 = 0;
const KEEPALIVE_PERIODIC: u8 = 1;
/// GET_READER_CAPABILITIES RequestedData All.
const REQUESTED_DATA_ALL: u8 = 0;
const RESET_TO_FACTORY_DEFAULT: u8 = 0x80;
/// The mode that turns an Impinj report field on (ImpinjPeakRSSIMode, ImpinjRFPhaseAngleMode
/// and ImpinjRFDopplerFrequencyMode all say Enabled with 1).
const IMPINJ_FIELD_ENABLED: u16 = 1;
/// The Impinj fields a ROSpec asks for: sub-dB RSSI for matching, phase and Doppler for the
/// tracker's motion test.
const IMPINJ_REPORT_FIELDS: [u32; 3] = [
    IMPINJ_ENABLE_PEAK_RSSI,
    IMPINJ_ENABLE_RF_PHASE_ANGLE,
    IMPINJ_ENABLE_RF_DOPPLER_FREQUENCY,
];

/// ROSpecStartTrigger type. `Null` waits for START_ROSPEC; `Immediate` starts on enable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartTrigger {
    Null,
    Immediate,
}

impl StartTrigger {
    fn code(self) -> u8 {
        match self {
            StartTrigger::Null => 0,
            StartTrigger::Immediate => 1,
        }
    }

    fn from_code(code: u8) -> Result<Self, LlrpError> {
        match code {
            0 => Ok(StartTrigger::Null),
            1 => Ok(StartTrigger::Immediate),
            other => Err(LlrpError::Unsupported {
                what: "ROSpecStartTrigger type",
                value: other.into(),
            }),
        }
    }
}

/// TagReportContentSelector: which optional fields each TagReportData carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ContentSelector {
    pub rospec_id: bool,
    pub spec_index: bool,
    pub inventory_parameter_spec_id: bool,
    pub antenna_id: bool,
    pub channel_index: bool,
    pub peak_rssi: bool,
    pub first_seen_timestamp: bool,
    pub last_seen_timestamp: bool,
    pub tag_seen_count: bool,
    pub access_spec_id: bool,
}

impl ContentSelector {
    /// The fields READERS.md asks for: AntennaID, PeakRSSI, FirstSeenTimestampUTC.
    pub fn antenna_rssi_first_seen() -> Self {
        Self {
            antenna_id: true,
            peak_rssi: true,
            first_seen_timestamp: true,
            ..Self::default()
        }
    }

    /// Ten flags from the top bit down, then 6 reserved bits (LLRP 1.0.1, 16.2.7.1).
    fn flags(&self) -> [bool; 10] {
        [
            self.rospec_id,
            self.spec_index,
            self.inventory_parameter_spec_id,
            self.antenna_id,
            self.channel_index,
            self.peak_rssi,
            self.first_seen_timestamp,
            self.last_seen_timestamp,
            self.tag_seen_count,
            self.access_spec_id,
        ]
    }

    fn bits(&self) -> u16 {
        self.flags()
            .iter()
            .enumerate()
            .filter(|(_, on)| **on)
            .fold(0, |bits, (index, _)| bits | (0x8000 >> index))
    }

    fn from_bits(bits: u16) -> Self {
        let on = |index: u32| bits & (0x8000 >> index) != 0;
        Self {
            rospec_id: on(0),
            spec_index: on(1),
            inventory_parameter_spec_id: on(2),
            antenna_id: on(3),
            channel_index: on(4),
            peak_rssi: on(5),
            first_seen_timestamp: on(6),
            last_seen_timestamp: on(7),
            tag_seen_count: on(8),
            access_spec_id: on(9),
        }
    }
}

/// The ROSpec of READERS.md: inventory on the given antennas (0 = all) with EPC Gen2 until
/// STOP_ROSPEC, a report every N tags with the selected fields.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RoSpec {
    pub rospec_id: u32,
    pub priority: u8,
    pub start_trigger: StartTrigger,
    pub antenna_ids: Vec<u16>,
    pub inventory_parameter_spec_id: u16,
    pub report_every_n_tags: u16,
    pub content: ContentSelector,
    /// Adds Impinj's content selector asking for the centi-dBm peak RSSI, the RF phase angle
    /// and the Doppler frequency (needs IMPINJ_ENABLE_EXTENSIONS first, and an Impinj reader).
    pub impinj_reports: bool,
}

impl Default for RoSpec {
    /// Id 1; a Null start trigger plus START_ROSPEC works on every reader (llrpkit's emulator
    /// ignores Immediate); all antennas; N = 1 for the lowest latency.
    fn default() -> Self {
        Self {
            rospec_id: 1,
            priority: 0,
            start_trigger: StartTrigger::Null,
            antenna_ids: vec![0],
            inventory_parameter_spec_id: 1,
            report_every_n_tags: 1,
            content: ContentSelector::antenna_rssi_first_seen(),
            impinj_reports: false,
        }
    }
}

impl RoSpec {
    fn encode(&self, w: &mut Writer) {
        w.tlv(PARAM_RO_SPEC, |w| {
            w.u32(self.rospec_id);
            w.u8(self.priority);
            w.u8(ROSPEC_STATE_DISABLED);
            w.tlv(PARAM_RO_BOUNDARY_SPEC, |w| {
                w.tlv(PARAM_RO_SPEC_START_TRIGGER, |w| {
                    w.u8(self.start_trigger.code())
                });
                // Null stop trigger: run until STOP_ROSPEC; u32 duration unused.
                w.tlv(PARAM_RO_SPEC_STOP_TRIGGER, |w| {
                    w.u8(0);
                    w.u32(0);
                });
            });
            w.tlv(PARAM_AI_SPEC, |w| {
                w.u16(self.antenna_ids.len() as u16);
                self.antenna_ids.iter().for_each(|id| w.u16(*id));
                w.tlv(PARAM_AI_SPEC_STOP_TRIGGER, |w| {
                    w.u8(0);
                    w.u32(0);
                });
                w.tlv(PARAM_INVENTORY_PARAMETER_SPEC, |w| {
                    w.u16(self.inventory_parameter_spec_id);
                    w.u8(PROTOCOL_EPC_GEN2);
                });
            });
            w.tlv(PARAM_RO_REPORT_SPEC, |w| {
                w.u8(REPORT_UPON_N_TAGS_OR_END_OF_ROSPEC);
                w.u16(self.report_every_n_tags);
                w.tlv(PARAM_TAG_REPORT_CONTENT_SELECTOR, |w| {
                    w.u16(self.content.bits())
                });
                if self.impinj_reports {
                    w.custom(IMPINJ_PEN, IMPINJ_TAG_REPORT_CONTENT_SELECTOR, |w| {
                        for subtype in IMPINJ_REPORT_FIELDS {
                            w.custom(IMPINJ_PEN, subtype, |w| w.u16(IMPINJ_FIELD_ENABLED));
                        }
                    });
                }
            });
        });
    }

    fn decode(body: &[u8]) -> Result<Self, LlrpError> {
        let mut cursor = Cursor::new(body);
        let rospec_id = cursor.u32("ROSpecID")?;
        let priority = cursor.u8("ROSpec priority")?;
        cursor.u8("ROSpec state")?;
        let mut spec = RoSpec {
            rospec_id,
            priority,
            antenna_ids: Vec::new(),
            content: ContentSelector::default(),
            report_every_n_tags: 0,
            ..RoSpec::default()
        };
        for param in Params::new(cursor.rest(), "ROSpec") {
            let RawParam::Tlv { tlv_type, body } = param? else {
                continue;
            };
            match tlv_type {
                PARAM_RO_BOUNDARY_SPEC => {
                    for inner in Params::new(body, "ROBoundarySpec") {
                        if let RawParam::Tlv {
                            tlv_type: PARAM_RO_SPEC_START_TRIGGER,
                            body,
                        } = inner?
                        {
                            spec.start_trigger =
                                StartTrigger::from_code(Cursor::new(body).u8("start trigger")?)?;
                        }
                    }
                }
                PARAM_AI_SPEC => {
                    let mut ai = Cursor::new(body);
                    let count = usize::from(ai.u16("AISpec antenna count")?);
                    spec.antenna_ids = (0..count)
                        .map(|_| ai.u16("AISpec AntennaID"))
                        .collect::<Result<_, _>>()?;
                    for inner in Params::new(ai.rest(), "AISpec") {
                        if let RawParam::Tlv {
                            tlv_type: PARAM_INVENTORY_PARAMETER_SPEC,
                            body,
                        } = inner?
                        {
                            spec.inventory_parameter_spec_id =
                                Cursor::new(body).u16("InventoryParameterSpecID")?;
                        }
                    }
                }
                PARAM_RO_REPORT_SPEC => {
                    let mut report = Cursor::new(body);
                    report.u8("ROReportTrigger")?;
                    spec.report_every_n_tags = report.u16("ROReportSpec N")?;
                    for inner in Params::new(report.rest(), "ROReportSpec") {
                        match inner? {
                            RawParam::Tlv {
                                tlv_type: PARAM_TAG_REPORT_CONTENT_SELECTOR,
                                body,
                            } => {
                                spec.content = ContentSelector::from_bits(
                                    Cursor::new(body).u16("TagReportContentSelector")?,
                                );
                            }
                            RawParam::Tlv {
                                tlv_type: PARAM_CUSTOM,
                                body,
                            } => {
                                let custom = CustomParam::parse(body)?;
                                if (custom.vendor, custom.subtype)
                                    == (IMPINJ_PEN, IMPINJ_TAG_REPORT_CONTENT_SELECTOR)
                                {
                                    spec.impinj_reports = impinj_peak_rssi_enabled(custom.data)?;
                                }
                            }
                            _ => {}
                        }
                    }
                }
                _ => {}
            }
        }
        Ok(spec)
    }
}

fn impinj_peak_rssi_enabled(selector_data: &[u8]) -> Result<bool, LlrpError> {
    for param in Params::new(selector_data, "ImpinjTagReportContentSelector") {
        if let RawParam::Tlv {
            tlv_type: PARAM_CUSTOM,
            body,
        } = param?
        {
            let custom = CustomParam::parse(body)?;
            if (custom.vendor, custom.subtype) == (IMPINJ_PEN, IMPINJ_ENABLE_PEAK_RSSI) {
                return Ok(
                    Cursor::new(custom.data).u16("ImpinjEnablePeakRSSI")? == IMPINJ_FIELD_ENABLED
                );
            }
        }
    }
    Ok(false)
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClientMessage {
    /// Asks for all capabilities.
    GetReaderCapabilities,
    /// `keepalive_period_ms`: `None` leaves keepalives as they are, `Some(0)` turns them off,
    /// `Some(ms)` asks for a KEEPALIVE every `ms`.
    SetReaderConfig {
        reset_to_factory_default: bool,
        keepalive_period_ms: Option<u32>,
    },
    AddRoSpec(RoSpec),
    /// `rospec_id` 0 means all ROSpecs (llrpkit's emulator refuses it).
    DeleteRoSpec {
        rospec_id: u32,
    },
    EnableRoSpec {
        rospec_id: u32,
    },
    StartRoSpec {
        rospec_id: u32,
    },
    StopRoSpec {
        rospec_id: u32,
    },
    KeepaliveAck,
    CloseConnection,
    EnableEventsAndReports,
    ImpinjEnableExtensions,
}

impl ClientMessage {
    pub fn message_type(&self) -> u16 {
        match self {
            Self::GetReaderCapabilities => GET_READER_CAPABILITIES,
            Self::SetReaderConfig { .. } => SET_READER_CONFIG,
            Self::AddRoSpec(_) => ADD_ROSPEC,
            Self::DeleteRoSpec { .. } => DELETE_ROSPEC,
            Self::EnableRoSpec { .. } => ENABLE_ROSPEC,
            Self::StartRoSpec { .. } => START_ROSPEC,
            Self::StopRoSpec { .. } => STOP_ROSPEC,
            Self::KeepaliveAck => KEEPALIVE_ACK,
            Self::CloseConnection => CLOSE_CONNECTION,
            Self::EnableEventsAndReports => ENABLE_EVENTS_AND_REPORTS,
            Self::ImpinjEnableExtensions => CUSTOM_MESSAGE,
        }
    }

    /// The message type of the reader's answer, if it sends one.
    pub fn response_type(&self) -> Option<u16> {
        match self {
            Self::GetReaderCapabilities => Some(GET_READER_CAPABILITIES_RESPONSE),
            Self::SetReaderConfig { .. } => Some(SET_READER_CONFIG_RESPONSE),
            Self::AddRoSpec(_) => Some(ADD_ROSPEC_RESPONSE),
            Self::DeleteRoSpec { .. } => Some(DELETE_ROSPEC_RESPONSE),
            Self::EnableRoSpec { .. } => Some(ENABLE_ROSPEC_RESPONSE),
            Self::StartRoSpec { .. } => Some(START_ROSPEC_RESPONSE),
            Self::StopRoSpec { .. } => Some(STOP_ROSPEC_RESPONSE),
            Self::CloseConnection => Some(CLOSE_CONNECTION_RESPONSE),
            Self::ImpinjEnableExtensions => Some(CUSTOM_MESSAGE),
            Self::KeepaliveAck | Self::EnableEventsAndReports => None,
        }
    }

    /// The whole message with this id.
    pub fn encode(&self, message_id: u32) -> Vec<u8> {
        let mut w = Writer::with_capacity(96);
        match self {
            Self::GetReaderCapabilities => w.u8(REQUESTED_DATA_ALL),
            Self::SetReaderConfig {
                reset_to_factory_default,
                keepalive_period_ms,
            } => {
                w.u8(if *reset_to_factory_default {
                    RESET_TO_FACTORY_DEFAULT
                } else {
                    0
                });
                if let Some(period_ms) = keepalive_period_ms {
                    w.tlv(PARAM_KEEPALIVE_SPEC, |w| {
                        w.u8(if *period_ms == 0 {
                            KEEPALIVE_NULL
                        } else {
                            KEEPALIVE_PERIODIC
                        });
                        w.u32(*period_ms);
                    });
                }
            }
            Self::AddRoSpec(spec) => spec.encode(&mut w),
            Self::DeleteRoSpec { rospec_id }
            | Self::EnableRoSpec { rospec_id }
            | Self::StartRoSpec { rospec_id }
            | Self::StopRoSpec { rospec_id } => w.u32(*rospec_id),
            Self::KeepaliveAck | Self::CloseConnection | Self::EnableEventsAndReports => {}
            Self::ImpinjEnableExtensions => {
                w.u32(IMPINJ_PEN);
                w.u8(IMPINJ_ENABLE_EXTENSIONS);
                w.u32(0); // reserved
            }
        }
        frame(self.message_type(), message_id, &w.buf)
    }

    /// Decodes one whole client message (header and body).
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
        let mut body = Cursor::new(&frame[HEADER_LEN..length]);
        let message = match header.message_type {
            GET_READER_CAPABILITIES => {
                body.u8("RequestedData")?;
                Self::GetReaderCapabilities
            }
            SET_READER_CONFIG => {
                let flags = body.u8("SET_READER_CONFIG flags")?;
                let mut keepalive_period_ms = None;
                for param in Params::new(body.rest(), "SET_READER_CONFIG") {
                    if let RawParam::Tlv {
                        tlv_type: PARAM_KEEPALIVE_SPEC,
                        body,
                    } = param?
                    {
                        let mut spec = Cursor::new(body);
                        let trigger = spec.u8("KeepaliveSpec trigger")?;
                        let period_ms = spec.u32("KeepaliveSpec period")?;
                        keepalive_period_ms = Some(if trigger == KEEPALIVE_NULL {
                            0
                        } else {
                            period_ms
                        });
                    }
                }
                Self::SetReaderConfig {
                    reset_to_factory_default: flags & RESET_TO_FACTORY_DEFAULT != 0,
                    keepalive_period_ms,
                }
            }
            ADD_ROSPEC => {
                let rospec = Params::new(body.rest(), "ADD_ROSPEC")
                    .find_map(|param| match param {
                        Ok(RawParam::Tlv {
                            tlv_type: PARAM_RO_SPEC,
                            body,
                        }) => Some(Ok(body)),
                        Ok(_) => None,
                        Err(error) => Some(Err(error)),
                    })
                    .transpose()?
                    .ok_or(LlrpError::MissingParameter {
                        context: "ADD_ROSPEC",
                        parameter: "ROSpec",
                    })?;
                Self::AddRoSpec(RoSpec::decode(rospec)?)
            }
            DELETE_ROSPEC => Self::DeleteRoSpec {
                rospec_id: body.u32("ROSpecID")?,
            },
            ENABLE_ROSPEC => Self::EnableRoSpec {
                rospec_id: body.u32("ROSpecID")?,
            },
            START_ROSPEC => Self::StartRoSpec {
                rospec_id: body.u32("ROSpecID")?,
            },
            STOP_ROSPEC => Self::StopRoSpec {
                rospec_id: body.u32("ROSpecID")?,
            },
            KEEPALIVE_ACK => Self::KeepaliveAck,
            CLOSE_CONNECTION => Self::CloseConnection,
            ENABLE_EVENTS_AND_REPORTS => Self::EnableEventsAndReports,
            CUSTOM_MESSAGE => {
                let vendor = body.u32("custom message vendor")?;
                let subtype = body.u8("custom message subtype")?;
                if (vendor, subtype) != (IMPINJ_PEN, IMPINJ_ENABLE_EXTENSIONS) {
                    return Err(LlrpError::Unsupported {
                        what: "custom message subtype",
                        value: subtype.into(),
                    });
                }
                Self::ImpinjEnableExtensions
            }
            message_type => return Err(LlrpError::UnknownClientMessage { message_type }),
        };
        Ok((header, message))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn content_selector_bits_follow_the_spec_order() {
        // AntennaID is the 4th flag from the top (0x1000), PeakRSSI the 6th (0x0400),
        // FirstSeenTimestamp the 7th (0x0200): 0x1600, as in EdgeX's GetReaderConfigResponse.
        assert_eq!(ContentSelector::antenna_rssi_first_seen().bits(), 0x1600);
        let all = ContentSelector::from_bits(0xFFC0);
        assert!(all.flags().iter().all(|on| *on));
        assert_eq!(all.bits(), 0xFFC0);
        assert_eq!(
            ContentSelector::from_bits(0x003F),
            ContentSelector::default()
        );
    }

    #[test]
    fn simple_messages_have_the_documented_bytes() {
        let cases = [
            // (message, expected bytes, source)
            (
                ClientMessage::KeepaliveAck,
                vec![0x04, 0x48, 0, 0, 0, 10, 0, 0, 0, 7],
                "type 72, empty",
            ),
            (
                ClientMessage::CloseConnection,
                vec![0x04, 0x0E, 0, 0, 0, 10, 0, 0, 0, 7],
                "type 14",
            ),
            (
                ClientMessage::DeleteRoSpec { rospec_id: 0 },
                vec![0x04, 0x15, 0, 0, 0, 14, 0, 0, 0, 7, 0, 0, 0, 0],
                "type 21, u32 id 0 = all",
            ),
            (
                ClientMessage::GetReaderCapabilities,
                vec![0x04, 0x01, 0, 0, 0, 11, 0, 0, 0, 7, 0],
                "type 1, RequestedData 0 = all",
            ),
            (
                ClientMessage::SetReaderConfig {
                    reset_to_factory_default: false,
                    keepalive_period_ms: Some(5000),
                },
                // flags 0, KeepaliveSpec TLV 220 length 9: periodic (1), 5000 = 0x1388.
                vec![
                    0x04, 0x03, 0, 0, 0, 20, 0, 0, 0, 7, 0, 0x00, 0xDC, 0x00, 0x09, 1, 0, 0, 0x13,
                    0x88,
                ],
                "type 3 with KeepaliveSpec",
            ),
            (
                ClientMessage::ImpinjEnableExtensions,
                // PEN 25882 = 0x651A, subtype 21, u32 reserved.
                vec![
                    0x07, 0xFF, 0, 0, 0, 19, 0, 0, 0, 7, 0, 0, 0x65, 0x1A, 21, 0, 0, 0, 0,
                ],
                "custom message 1023",
            ),
        ];
        for (message, expected, source) in cases {
            assert_eq!(message.encode(7), expected, "{source}");
        }
    }
}
