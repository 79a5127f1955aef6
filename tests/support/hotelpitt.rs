//! Anyplace's HOTELPITT WiFi surveys (tests/fixtures/anyplace-hotelpitt), as the API's CSV
//! holds them: `x,y,z,survey,<reader>...`, an empty cell meaning not heard. Shared by the
//! real-survey tests and the tune benchmark.

use tagsight::rfid::{ReferencePoint, Survey};

/// Floor 0 (208 positions, 206 transmitters) or floor 1 (289, 198), each transmitter a reader.
pub fn load_floor(floor: u8) -> Survey {
    let path = format!(
        "{}/tests/fixtures/anyplace-hotelpitt/floor{floor}-fingerprints.csv",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    assert_eq!(header[..4], ["x", "y", "z", "survey"], "{path}");
    let mut survey = Survey::new(header[4..].iter().map(|s| s.to_string()).collect());
    for (row, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let number = |cell: &str| cell.parse::<f64>().expect("a coordinate");
        let rssi_dbm = cells[4..]
            .iter()
            .map(|c| {
                if c.is_empty() {
                    f32::NAN
                } else {
                    c.parse().expect("an RSSI")
                }
            })
            .collect();
        let point = ReferencePoint {
            id: row as i64 + 1,
            x: number(cells[0]),
            y: number(cells[1]),
            z: number(cells[2]),
            rssi_dbm,
        };
        survey.push(point).expect("a point of the survey");
    }
    survey
}
