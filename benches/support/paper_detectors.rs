//! The detector pair the vision benches and the callgrind example time: the OpenCV fixtures'
//! `paper_random` weights as the frontal view, the same reversed as the side view, and the
//! fixtures' hit threshold.

use std::path::Path;

use tagsight::vision::LinearSvm;

/// `(frontal, side, hit_threshold)` from `fixtures/detect_cases.json`.
pub fn detectors_and_threshold(fixtures: &Path) -> (LinearSvm, LinearSvm, f32) {
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fixtures.join("detect_cases.json")).unwrap())
            .unwrap();
    let weights: Vec<f32> = json["detectors"]["paper_random"]["weights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap() as f32)
        .collect();
    let threshold = json["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "paper_random_gray")
        .unwrap()["hit_threshold"]
        .as_f64()
        .unwrap() as f32;
    let frontal = LinearSvm {
        weights: weights.clone(),
        bias: 0.0,
    };
    let side = LinearSvm {
        weights: weights.into_iter().rev().collect(),
        bias: 0.0,
    };
    (frontal, side, threshold)
}
