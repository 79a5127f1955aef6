//! The LLRP codec against EdgeX's byte fixtures, hand-made frames and its own round trips.

use std::path::{Path, PathBuf};

use base64::Engine;
use base64::engine::general_purpose::STANDARD as BASE64;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde_json::Value;
use tagsight::ingest::llrp::types::*;
use tagsight::ingest::llrp::{
    AntennaProperties, ClientMessage, ContentSelector, Epc, EventTimestamp, FrameSplitter,
    GeneralDeviceCapabilities, LlrpError, LlrpStatus, MessageHeader, ReaderEvent,
    ReaderEventNotification, ReaderMessage, ReportState, RoSpec, StartTrigger, TagReport,
};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/llrp-edgex")
}

fn load(name: &str) -> (Vec<u8>, Value) {
    let dir = fixtures();
    let bytes = std::fs::read(dir.join(format!("{name}.bytes"))).expect("fixture bytes");
    let json = std::fs::read_to_string(dir.join(format!("{name}.json"))).expect("fixture json");
    (
        bytes,
        serde_json::from_str(&json).expect("fixture json parses"),
    )
}

/// Whitespace-separated hex, for frames written out by hand.
fn hex(text: &str) -> Vec<u8> {
    text.split_whitespace()
        .map(|byte| u8::from_str_radix(byte, 16).expect("hex byte"))
        .collect()
}

fn with_header(message_type: u16, message_id: u32, body: &[u8]) -> Vec<u8> {
    let mut out = MessageHeader::new(message_type, body.len(), message_id)
        .to_bytes()
        .to_vec();
    out.extend_from_slice(body);
    out
}

fn opt_u64(value: &Value) -> Option<u64> {
    value.as_u64()
}

fn assert_status(status: &LlrpStatus, json: &Value) {
    assert_eq!(u64::from(status.code), json["Status"].as_u64().unwrap());
    assert_eq!(
        status.description,
        json["ErrorDescription"].as_str().unwrap()
    );
}

#[test]
fn edgex_ro_access_reports_decode_to_their_json() {
    for index in 1..=9 {
        let name = format!("roAccessReports/ROAccessReport-{index:03}");
        let (body, json) = load(&name);
        let ReaderMessage::RoAccessReport { tags } =
            ReaderMessage::decode_body(RO_ACCESS_REPORT, &body).expect(&name)
        else {
            panic!("{name}: not a report");
        };
        let expected = json["TagReportData"].as_array().unwrap();
        assert_eq!(tags.len(), expected.len(), "{name}");
        for (tag, want) in tags.iter().zip(expected) {
            let epc96 = want["EPC96"]["EPC"]
                .as_str()
                .map(|b64| BASE64.decode(b64).unwrap());
            let epc_data = want["EPCData"]["EPC"]
                .as_str()
                .map(|b64| BASE64.decode(b64).unwrap());
            let epc = epc96.or(epc_data).expect("fixture has an EPC");
            assert_eq!(tag.epc.bytes(), epc.as_slice(), "{name} EPC");
            assert_eq!(
                tag.antenna_id.map(u64::from),
                want["AntennaID"].as_u64(),
                "{name}"
            );
            assert_eq!(
                tag.peak_rssi_dbm.map(i64::from),
                want["PeakRSSI"].as_i64(),
                "{name}"
            );
            assert_eq!(
                tag.first_seen_utc_us,
                opt_u64(&want["FirstSeenUTC"]),
                "{name}"
            );
            assert_eq!(
                tag.last_seen_utc_us,
                opt_u64(&want["LastSeenUTC"]),
                "{name}"
            );
            assert_eq!(
                tag.first_seen_uptime_us,
                opt_u64(&want["FirstSeenUptime"]),
                "{name}"
            );
            assert_eq!(
                tag.channel_index.map(u64::from),
                want["ChannelIndex"].as_u64(),
                "{name}"
            );
            assert_eq!(
                tag.tag_seen_count.map(u64::from),
                want["TagSeenCount"].as_u64(),
                "{name}"
            );
            assert_eq!(
                tag.rospec_id.map(u64::from),
                want["ROSpecID"].as_u64(),
                "{name}"
            );
        }
    }
}

#[test]
fn edgex_reader_event_notification_decodes_to_its_json() {
    let (body, json) = load("ReaderEventNotification-000");
    let ReaderMessage::ReaderEventNotification(notification) =
        ReaderMessage::decode_body(READER_EVENT_NOTIFICATION, &body).unwrap()
    else {
        panic!("not a notification");
    };
    let data = &json["ReaderEventNotificationData"];
    assert_eq!(
        notification.timestamp,
        EventTimestamp::UtcUs(data["UTCTimestamp"].as_u64().unwrap())
    );
    // The JSON has ConnectionCloseEvent {} and no other event.
    assert!(data["ConnectionCloseEvent"].is_object() && data["ConnectionAttemptEvent"].is_null());
    assert_eq!(notification.events, vec![ReaderEvent::ConnectionClose]);
}

#[test]
fn edgex_responses_decode_to_their_json() {
    let cases = [
        ("CloseConnectionResponse-000", CLOSE_CONNECTION_RESPONSE),
        ("GetAccessSpecsResponse-000", GET_ACCESSSPECS_RESPONSE),
        ("GetROSpecsResponse-000", GET_ROSPECS_RESPONSE),
    ];
    for (name, message_type) in cases {
        let (body, json) = load(name);
        let message = ReaderMessage::decode_body(message_type, &body).expect(name);
        assert_eq!(message.message_type(), message_type, "{name}");
        assert!(
            matches!(message, ReaderMessage::Response { .. }),
            "{name}: {message:?}"
        );
        assert_status(message.status().unwrap(), &json["LLRPStatus"]);
    }
}

#[test]
fn edgex_capabilities_decode_to_their_json() {
    let (body, json) = load("GetReaderCapabilitiesResponse-000");
    let ReaderMessage::GetReaderCapabilitiesResponse { status, general } =
        ReaderMessage::decode_body(GET_READER_CAPABILITIES_RESPONSE, &body).unwrap()
    else {
        panic!("not a capabilities response");
    };
    assert_status(&status, &json["LLRPStatus"]);
    let want = &json["GeneralDeviceCapabilities"];
    let general = general.expect("GeneralDeviceCapabilities");
    assert_eq!(
        u64::from(general.max_antennas),
        want["MaxSupportedAntennas"].as_u64().unwrap()
    );
    assert_eq!(
        general.can_set_antenna_properties,
        want["CanSetAntennaProperties"].as_bool().unwrap()
    );
    assert_eq!(
        general.has_utc_clock,
        want["HasUTCClock"].as_bool().unwrap()
    );
    assert_eq!(
        u64::from(general.manufacturer_pen),
        want["DeviceManufacturer"].as_u64().unwrap()
    );
    assert_eq!(u64::from(general.model), want["Model"].as_u64().unwrap());
    assert_eq!(
        general.firmware_version,
        want["FirmwareVersion"].as_str().unwrap()
    );
}

#[test]
fn edgex_reader_config_decodes_to_its_json() {
    let (body, json) = load("GetReaderConfigResponse-000");
    let ReaderMessage::GetReaderConfigResponse {
        status,
        reader_id,
        antennas,
    } = ReaderMessage::decode_body(GET_READER_CONFIG_RESPONSE, &body).unwrap()
    else {
        panic!("not a config response");
    };
    assert_status(&status, &json["LLRPStatus"]);
    let want_id = BASE64
        .decode(json["Identification"]["ReaderID"].as_str().unwrap())
        .unwrap();
    assert_eq!(reader_id, Some(want_id));
    let want: Vec<(bool, u64, i64)> = json["AntennaProperties"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            (
                a["AntennaConnected"].as_bool().unwrap(),
                a["AntennaID"].as_u64().unwrap(),
                a["AntennaGain"].as_i64().unwrap(),
            )
        })
        .collect();
    let got: Vec<(bool, u64, i64)> = antennas
        .iter()
        .map(|a| (a.connected, u64::from(a.antenna_id), i64::from(a.gain_cdbi)))
        .collect();
    assert_eq!(got, want);
}

#[test]
fn edgex_messages_survive_framing_in_small_chunks() {
    let names = [
        ("ReaderEventNotification-000", READER_EVENT_NOTIFICATION),
        (
            "GetReaderCapabilitiesResponse-000",
            GET_READER_CAPABILITIES_RESPONSE,
        ),
        ("GetReaderConfigResponse-000", GET_READER_CONFIG_RESPONSE),
        ("roAccessReports/ROAccessReport-001", RO_ACCESS_REPORT),
        ("roAccessReports/ROAccessReport-009", RO_ACCESS_REPORT),
        ("CloseConnectionResponse-000", CLOSE_CONNECTION_RESPONSE),
    ];
    let mut stream = Vec::new();
    let mut expected = Vec::new();
    for (id, (name, message_type)) in names.iter().enumerate() {
        let (body, _) = load(name);
        expected.push(ReaderMessage::decode_body(*message_type, &body).unwrap());
        stream.extend(with_header(*message_type, id as u32, &body));
    }
    let mut splitter = FrameSplitter::default();
    let mut decoded = Vec::new();
    for chunk in stream.chunks(5) {
        splitter.push(chunk);
        while let Some(frame) = splitter.next_frame().unwrap() {
            let (header, message) = ReaderMessage::decode(&frame.bytes).unwrap();
            assert_eq!(header.message_id as usize, decoded.len());
            decoded.push(message);
        }
    }
    assert_eq!(decoded, expected);
}

/// A hand-made RO_ACCESS_REPORT (id 42) with three TagReportData; lengths worked out by hand.
fn batched_report() -> Vec<u8> {
    hex("
        04 3D 00 00 00 73 00 00 00 2A
        00 F0 00 1F
            8D E2 00 00 17 01 0B 01 62 10 00 00 01
            81 00 02
            86 C3
            82 00 05 A9 E4 BE F8 62 E0
        00 F0 00 11
            8D E2 00 00 17 01 0B 01 62 10 00 00 02
        00 F0 00 39
            00 F1 00 0E 00 40 30 08 33 B2 DD D9 01 40
            86 BA
            03 E7 00 06 AA BB
            03 FF 00 0E 00 00 00 01 00 00 00 39 12 34
            03 FF 00 0E 00 00 65 1A 00 00 00 39 E4 B5
            88 00 03
    ")
    // TagReportData 1: EPC-96 (13) + AntennaID 2 (3) + PeakRSSI -61 = 0xC3 (2)
    //   + FirstSeenTimestampUTC (9) = 27 + 4 = 31 = 0x1F.
    // TagReportData 2: EPC-96 only: 13 + 4 = 17 = 0x11.
    // TagReportData 3: EPCData of 64 bits (14) + PeakRSSI -70 = 0xBA (2) + unknown TLV 999 (6)
    //   + custom of vendor 1 subtype 57 (14, not Impinj's) + ImpinjPeakRSSI -6987 cdBm =
    //   0xE4B5 (14) + TagSeenCount 3 (3) = 53 + 4 = 57 = 0x39.
    // Message: 10 + 31 + 17 + 57 = 115 = 0x73.
}

#[test]
fn a_batched_report_with_absent_fields_resolves_per_the_spec() {
    let frame = batched_report();
    let (header, message) = ReaderMessage::decode(&frame).unwrap();
    assert_eq!(
        (header.message_type, header.message_id, header.length),
        (61, 42, 115)
    );
    let ReaderMessage::RoAccessReport { tags } = message else {
        panic!("{message:?}")
    };
    assert_eq!(tags.len(), 3);
    assert_eq!(tags[1].antenna_id, None);
    assert_eq!(tags[1].peak_rssi_dbm, None);
    assert_eq!(tags[2].epc.bit_len(), 64);
    assert_eq!(tags[2].impinj_peak_rssi_cdbm, Some(-6987));

    let mut state = ReportState::default();
    let reads: Vec<_> = tags.iter().map(|tag| state.resolve(tag).unwrap()).collect();
    let summary: Vec<(String, u16, f64, Option<u64>, u16)> = reads
        .iter()
        .map(|r| {
            (
                r.epc.hex(),
                r.antenna_id,
                r.rssi_dbm,
                r.timestamp_utc_us,
                r.seen_count,
            )
        })
        .collect();
    let first_seen = Some(1_594_174_805_140_192);
    assert_eq!(
        summary,
        vec![
            (
                "E2000017010B016210000001".to_string(),
                2,
                -61.0,
                first_seen,
                1
            ),
            // Absent AntennaID, PeakRSSI and timestamp: the last values.
            (
                "E2000017010B016210000002".to_string(),
                2,
                -61.0,
                first_seen,
                1
            ),
            // Impinj's -69.87 dBm is preferred over PeakRSSI -70.
            ("300833B2DDD90140".to_string(), 2, -69.87, first_seen, 3),
        ]
    );
}

#[test]
fn event_keepalive_error_and_responses_from_hand_made_frames() {
    let cases: Vec<(Vec<u8>, ReaderMessage)> = vec![
        (
            // READER_EVENT_NOTIFICATION: data 4 + UTCTimestamp 12 + ConnectionAttemptEvent 6 = 22.
            hex("04 3F 00 00 00 20 00 00 00 00
                 00 F6 00 16 00 80 00 0C 00 05 AC 35 BD 20 D1 DA 01 00 00 06 00 02"),
            ReaderMessage::ReaderEventNotification(ReaderEventNotification {
                timestamp: EventTimestamp::UtcUs(0x0005_AC35_BD20_D1DA),
                events: vec![ReaderEvent::ConnectionAttempt { status: 2 }],
            }),
        ),
        (
            hex("04 3E 00 00 00 0A 00 00 00 05"),
            ReaderMessage::Keepalive,
        ),
        (
            // ERROR_MESSAGE (100): LLRPStatus 109 M_UnsupportedMessage "nope", 4+2+2+4 = 12.
            hex("04 64 00 00 00 16 00 00 00 07 01 1F 00 0C 00 6D 00 04 6E 6F 70 65"),
            ReaderMessage::ErrorMessage {
                status: LlrpStatus {
                    code: 109,
                    description: "nope".into(),
                },
            },
        ),
        (
            // DELETE_ROSPEC_RESPONSE (31): status 100 "no ROSpec 0" (11 bytes): 19 = 0x13.
            hex("04 1F 00 00 00 1D 00 00 00 08 01 1F 00 13 00 64 00 0B
                 6E 6F 20 52 4F 53 70 65 63 20 30"),
            ReaderMessage::Response {
                message_type: DELETE_ROSPEC_RESPONSE,
                status: LlrpStatus {
                    code: 100,
                    description: "no ROSpec 0".into(),
                },
            },
        ),
        (
            // IMPINJ_ENABLE_EXTENSIONS_RESPONSE: custom 1023, PEN, subtype 22, LLRPStatus ok.
            hex("07 FF 00 00 00 17 00 00 00 09 00 00 65 1A 16 01 1F 00 08 00 00 00 00"),
            ReaderMessage::Custom {
                vendor: IMPINJ_PEN,
                subtype: IMPINJ_ENABLE_EXTENSIONS_RESPONSE,
                status: Some(LlrpStatus::success()),
            },
        ),
        // An unknown message type is reported, not an error.
        (
            hex("04 7B 00 00 00 0C 00 00 00 01 AB CD"),
            ReaderMessage::Other { message_type: 123 },
        ),
    ];
    for (frame, expected) in cases {
        assert_eq!(
            ReaderMessage::decode(&frame).map(|(_, m)| m),
            Ok(expected.clone())
        );
        // And our encoder writes the same bytes back (apart from the message id).
        let id = MessageHeader::parse(&frame).unwrap().message_id;
        if !matches!(expected, ReaderMessage::Other { .. }) {
            assert_eq!(expected.encode(id), frame, "{expected:?}");
        }
    }
}

#[test]
fn malformed_tag_reports_fail_with_clear_errors() {
    let cases: Vec<(&str, Vec<u8>, LlrpError)> = vec![
        (
            "no EPC",
            hex("00 F0 00 07 81 00 01"),
            LlrpError::MissingParameter {
                context: "TagReportData",
                parameter: "EPCData or EPC-96",
            },
        ),
        (
            "TV type 100 has no known size",
            hex("00 F0 00 13 8D 00 00 00 00 00 00 00 00 00 00 00 01 E4 00"),
            LlrpError::UnknownTvParameter {
                tv_type: 100,
                context: "TagReportData",
            },
        ),
        (
            "EPCData claims 96 bits, carries 4 bytes",
            hex("00 F0 00 0E 00 F1 00 0A 00 60 01 02 03 04"),
            LlrpError::Truncated {
                what: "EPCData bits",
                needed: 12,
                available: 4,
            },
        ),
        (
            "TagReportData longer than the body",
            hex("00 F0 00 40 8D 00"),
            LlrpError::Truncated {
                what: "TLV parameter body",
                needed: 60,
                available: 2,
            },
        ),
        (
            "Impinj RSSI without its value",
            hex(
                "00 F0 00 1D 8D 00 00 00 00 00 00 00 00 00 00 00 01 03 FF 00 0C 00 00 65 1A 00 00 00 39",
            ),
            LlrpError::Truncated {
                what: "ImpinjPeakRSSI",
                needed: 2,
                available: 0,
            },
        ),
    ];
    for (what, body, expected) in cases {
        assert_eq!(
            ReaderMessage::decode_body(RO_ACCESS_REPORT, &body),
            Err(expected),
            "{what}"
        );
    }
}

#[test]
fn truncated_frames_and_bodies_never_panic() {
    let frame = batched_report();
    for cut in 0..frame.len() {
        // A frame shorter than its header says is truncated.
        assert!(
            ReaderMessage::decode(&frame[..cut]).is_err(),
            "cut at {cut}"
        );
        // A body cut anywhere decodes or fails, but never panics.
        let _ = ReaderMessage::decode_body(
            RO_ACCESS_REPORT,
            &frame[10..10 + cut.min(frame.len() - 10)],
        );
    }
    // Random corruption of a valid report: decoding stays total.
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    for _ in 0..20_000 {
        let mut corrupted = frame.clone();
        for _ in 0..rng.gen_range(1..4) {
            let at = rng.gen_range(10..corrupted.len());
            corrupted[at] = rng.r#gen();
        }
        let _ = ReaderMessage::decode(&corrupted);
    }
    // And random bodies of every kind.
    for message_type in [
        RO_ACCESS_REPORT,
        READER_EVENT_NOTIFICATION,
        GET_READER_CAPABILITIES_RESPONSE,
        GET_READER_CONFIG_RESPONSE,
        ERROR_MESSAGE,
        ADD_ROSPEC_RESPONSE,
        CUSTOM_MESSAGE,
    ] {
        for len in 0..64 {
            let body: Vec<u8> = (0..len).map(|_| rng.r#gen()).collect();
            let _ = ReaderMessage::decode_body(message_type, &body);
            let _ = ClientMessage::decode(&with_header(ADD_ROSPEC, 1, &body));
        }
    }
}

#[test]
fn garbage_in_the_stream_is_fatal_and_clean() {
    let mut splitter = FrameSplitter::new(64 * 1024);
    let mut stream = batched_report();
    stream.extend(b"\x00\x00garbage that is not LLRP");
    stream.extend(batched_report());
    splitter.push(&stream);
    let first = splitter.next_frame().unwrap().expect("the first report");
    assert_eq!(first.header.message_id, 42);
    // 0x0000 has version 0.
    let error = splitter.next_frame().unwrap_err();
    assert_eq!(error, LlrpError::UnsupportedVersion { version: 0 });
    assert_eq!(splitter.next_frame().unwrap_err(), error);
    assert_eq!(splitter.buffered_len(), 0);
}

#[test]
fn reader_messages_round_trip() {
    let mut full = TagReport::new(Epc::from_bytes(&[
        0x30, 0x08, 0x33, 0xB2, 0xDD, 0xD9, 0x01, 0x40, 0, 0, 0, 7,
    ]));
    full.rospec_id = Some(1);
    full.spec_index = Some(1);
    full.inventory_parameter_spec_id = Some(1);
    full.antenna_id = Some(4);
    full.peak_rssi_dbm = Some(-72);
    full.channel_index = Some(17);
    full.first_seen_utc_us = Some(1_700_000_000_000_000);
    full.first_seen_uptime_us = Some(12);
    full.last_seen_utc_us = Some(1_700_000_000_000_123);
    full.last_seen_uptime_us = Some(135);
    full.tag_seen_count = Some(9);
    full.access_spec_id = Some(3);
    full.impinj_peak_rssi_cdbm = Some(-7213);
    full.impinj_phase_angle = Some(2624);
    full.impinj_doppler = Some(-3984);
    let bare = TagReport::new(Epc::from_bytes(&[0xAB; 4]));
    let messages = vec![
        ReaderMessage::RoAccessReport {
            tags: vec![full, bare],
        },
        ReaderMessage::RoAccessReport { tags: vec![] },
        ReaderMessage::ReaderEventNotification(ReaderEventNotification {
            timestamp: EventTimestamp::UptimeUs(99),
            events: vec![
                ReaderEvent::ConnectionAttempt { status: 0 },
                ReaderEvent::RoSpec {
                    event_type: 1,
                    rospec_id: 1,
                },
                ReaderEvent::Antenna {
                    connected: false,
                    antenna_id: 2,
                },
                ReaderEvent::ReaderException {
                    message: "overheat".into(),
                },
                ReaderEvent::ConnectionClose,
            ],
        }),
        ReaderMessage::Keepalive,
        ReaderMessage::ErrorMessage {
            status: LlrpStatus {
                code: 101,
                description: "field".into(),
            },
        },
        ReaderMessage::GetReaderCapabilitiesResponse {
            status: LlrpStatus::success(),
            general: Some(GeneralDeviceCapabilities {
                max_antennas: 4,
                can_set_antenna_properties: true,
                has_utc_clock: true,
                manufacturer_pen: IMPINJ_PEN,
                model: 700,
                firmware_version: "llrpkit-emu 0.1".into(),
            }),
        },
        ReaderMessage::GetReaderConfigResponse {
            status: LlrpStatus::success(),
            reader_id: Some(vec![0, 0x16, 0x25, 0xFF]),
            antennas: vec![AntennaProperties {
                connected: true,
                antenna_id: 1,
                gain_cdbi: -300,
            }],
        },
        ReaderMessage::Response {
            message_type: START_ROSPEC_RESPONSE,
            status: LlrpStatus::success(),
        },
        ReaderMessage::Custom {
            vendor: IMPINJ_PEN,
            subtype: 22,
            status: Some(LlrpStatus::success()),
        },
    ];
    for (id, message) in messages.into_iter().enumerate() {
        let bytes = message.encode(id as u32);
        let (header, decoded) = ReaderMessage::decode(&bytes).unwrap();
        assert_eq!(header.length as usize, bytes.len());
        assert_eq!(header.message_id, id as u32);
        assert_eq!(decoded, message);
    }
}

#[test]
fn the_default_add_rospec_has_the_bytes_worked_out_by_hand() {
    let expected = hex("
        04 14 00 00 00 4B 00 00 00 03
        00 B1 00 41 00 00 00 01 00 00
            00 B2 00 12
                00 B3 00 05 00
                00 B6 00 09 00 00 00 00 00
            00 B7 00 18 00 01 00 00
                00 B8 00 09 00 00 00 00 00
                00 BA 00 07 00 01 01
            00 ED 00 0D 02 00 01
                00 EE 00 06 16 00
    ");
    // ROSpec 177: id 1, priority 0, Disabled (6) + ROBoundarySpec 18 (Null start 5, Null stop 9)
    // + AISpec 24 (1 antenna: 0 = all; Null stop 9; InventoryParameterSpec id 1, Gen2: 7)
    // + ROReportSpec 13 (trigger 2, N = 1; content AntennaID|PeakRSSI|FirstSeen = 0x1600)
    // = 61 + 4 = 65 = 0x41. Message 75 = 0x4B.
    assert_eq!(
        ClientMessage::AddRoSpec(RoSpec::default()).encode(3),
        expected
    );
}

/// The ROSpec's Impinj selector asks for each field: a Custom parameter (type 1023) of PEN
/// 25882 whose subtype is the field's enable parameter, in mode Enabled (1).
#[test]
fn an_impinj_rospec_asks_for_rssi_phase_and_doppler() {
    let spec = RoSpec {
        impinj_reports: true,
        ..RoSpec::default()
    };
    let bytes = ClientMessage::AddRoSpec(spec).encode(1);
    let enables = |subtype: u32| {
        let mut param = vec![0x03, 0xFF, 0x00, 14, 0x00, 0x00, 0x65, 0x1A];
        param.extend_from_slice(&subtype.to_be_bytes());
        param.extend_from_slice(&[0x00, 0x01]);
        bytes.windows(param.len()).any(|w| w == param.as_slice())
    };
    for (subtype, field) in [(53, "peak RSSI"), (52, "phase angle"), (67, "Doppler")] {
        assert!(
            enables(subtype),
            "ImpinjEnable {field} ({subtype}) is missing"
        );
    }
    let plain = ClientMessage::AddRoSpec(RoSpec::default()).encode(1);
    assert!(!plain.windows(4).any(|w| w == [0x00, 0x00, 0x65, 0x1A]));
}

#[test]
fn client_messages_round_trip() {
    let custom_spec = RoSpec {
        rospec_id: 7,
        priority: 3,
        start_trigger: StartTrigger::Immediate,
        antenna_ids: vec![1, 2, 4],
        inventory_parameter_spec_id: 9,
        report_every_n_tags: 20,
        content: ContentSelector {
            channel_index: true,
            last_seen_timestamp: true,
            tag_seen_count: true,
            ..ContentSelector::antenna_rssi_first_seen()
        },
        impinj_reports: true,
    };
    let messages = [
        ClientMessage::GetReaderCapabilities,
        ClientMessage::SetReaderConfig {
            reset_to_factory_default: false,
            keepalive_period_ms: Some(10_000),
        },
        ClientMessage::SetReaderConfig {
            reset_to_factory_default: true,
            keepalive_period_ms: Some(0),
        },
        ClientMessage::SetReaderConfig {
            reset_to_factory_default: false,
            keepalive_period_ms: None,
        },
        ClientMessage::AddRoSpec(RoSpec::default()),
        ClientMessage::AddRoSpec(custom_spec),
        ClientMessage::DeleteRoSpec { rospec_id: 0 },
        ClientMessage::EnableRoSpec { rospec_id: 1 },
        ClientMessage::StartRoSpec { rospec_id: 1 },
        ClientMessage::StopRoSpec { rospec_id: 1 },
        ClientMessage::KeepaliveAck,
        ClientMessage::CloseConnection,
        ClientMessage::EnableEventsAndReports,
        ClientMessage::ImpinjEnableExtensions,
    ];
    for (id, message) in messages.into_iter().enumerate() {
        let bytes = message.encode(id as u32 + 100);
        let (header, decoded) = ClientMessage::decode(&bytes).unwrap();
        assert_eq!(header.message_type, message.message_type());
        assert_eq!(header.message_id, id as u32 + 100);
        assert_eq!(decoded, message);
    }
}
