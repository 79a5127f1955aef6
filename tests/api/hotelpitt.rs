//! The Anyplace HOTELPITT floor 0 WiFi survey (real RSSI, 206 transmitters) through the API.

use reqwest::StatusCode;
use serde_json::json;

use crate::helpers::spawn_app;

const SURVEY_CSV: &str = include_str!("../fixtures/anyplace-hotelpitt/floor0-fingerprints.csv");
/// Independent reference (the data set's published evaluation): K=3 inverse distance, leave-one-out mean.
const REFERENCE_MEAN_M: f64 = 3.61;

#[tokio::test]
async fn hotelpitt_leave_one_out_matches_the_reference() {
    let app = spawn_app().await;
    let header: Vec<&str> = SURVEY_CSV.lines().next().unwrap().split(',').collect();
    let (mut width, mut length) = (0.0f64, 0.0f64);
    for line in SURVEY_CSV.lines().skip(1) {
        let mut cells = line.split(',');
        width = width.max(cells.next().unwrap().parse().unwrap());
        length = length.max(cells.next().unwrap().parse().unwrap());
    }
    // The radiomap's own header says a transmitter not heard reads -110 dBm.
    let site = app
        .create_site_with(json!({
            "name": "hotelpitt-0", "width_m": width + 1.0, "length_m": length + 1.0,
            "k": 3, "weighting": "idw", "missing": "fill", "default_rssi_dbm": -110.0,
        }))
        .await;
    for mac in &header[4..] {
        app.create_reader(site, mac, 0.0, 0.0).await;
    }
    let response = app
        .post_raw(
            &format!("/api/v1/sites/{site}/fingerprints/import"),
            "text/csv",
            SURVEY_CSV,
        )
        .await;
    assert_eq!(response.status(), StatusCode::CREATED);
    let imported = response.json::<serde_json::Value>().await.unwrap()["imported"]
        .as_u64()
        .unwrap();
    assert_eq!(imported, 208, "one fingerprint per surveyed position");

    let evaluation = app
        .get_ok(&format!("/api/v1/sites/{site}/fingerprints/evaluation"))
        .await;
    let mean = evaluation["mean_m"].as_f64().unwrap();
    assert!(
        (mean - REFERENCE_MEAN_M).abs() <= 0.05 * REFERENCE_MEAN_M,
        "leave-one-out mean {mean:.3} m vs the reference {REFERENCE_MEAN_M} m"
    );
}
