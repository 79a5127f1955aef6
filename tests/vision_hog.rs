//! HOG descriptors against OpenCV 4.14 (fixtures from tests/fixtures/hog/generate.py).

use std::path::{Path, PathBuf};

use serde::Deserialize;
use tagsight::vision::hog::{self, HogParams};
use tagsight::vision::{ImageRef, LoadedImage};

/// The accepted distance to OpenCV 4.14: max abs diff <= 1e-3 on every feature.
const MAX_FEATURE_DIFF: f32 = 1e-3;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/hog")
        .join(name)
}

#[derive(Deserialize)]
struct Cases {
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    image: String,
    window: (usize, usize),
    block: (usize, usize),
    block_stride: (usize, usize),
    cell: (usize, usize),
    bins: usize,
    win_stride: (usize, usize),
    positions: Vec<(usize, usize)>,
    descriptor_len: usize,
    offset: usize,
}

fn opencv_descriptors() -> Vec<f32> {
    let bytes = std::fs::read(fixture("hog_descriptors.bin")).unwrap();
    bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

#[test]
fn dense_and_single_window_descriptors_match_opencv() {
    let cases: Cases =
        serde_json::from_slice(&std::fs::read(fixture("hog_cases.json")).unwrap()).unwrap();
    let expected_all = opencv_descriptors();
    assert!(cases.cases.len() >= 14);
    for case in &cases.cases {
        let params = HogParams {
            window: case.window,
            block: case.block,
            block_stride: case.block_stride,
            cell: case.cell,
            bins: case.bins,
        };
        let image = LoadedImage::open(&fixture(&case.image)).unwrap();
        let expected_channels = if case.name.ends_with("_rgb") { 3 } else { 1 };
        assert_eq!(image.view().channels(), expected_channels, "{}", case.name);
        let ours = hog::compute(image.view(), &params, case.win_stride).unwrap();
        assert_eq!(
            ours.positions, case.positions,
            "{}: window order",
            case.name
        );
        assert_eq!(ours.descriptor_len, case.descriptor_len, "{}", case.name);
        let n = ours.values.len();
        let expected = &expected_all[case.offset..case.offset + n];
        let (worst, at) = ours
            .values
            .iter()
            .zip(expected)
            .map(|(a, b)| (a - b).abs())
            .enumerate()
            .fold(
                (0.0f32, 0),
                |(w, i), (j, d)| if d > w { (d, j) } else { (w, i) },
            );
        eprintln!("{}: max |diff| {worst:.2e} over {n} features", case.name);
        assert!(
            worst <= MAX_FEATURE_DIFF,
            "{}: max |diff| {worst} at feature {at} (window {}, index {}): ours {} opencv {}",
            case.name,
            at / case.descriptor_len,
            at % case.descriptor_len,
            ours.values[at],
            expected[at]
        );
        // Sanity: the fixture is not all zeros.
        assert!(expected.iter().any(|&v| v > 0.05), "{}", case.name);
    }
}

#[test]
fn window_descriptor_of_a_crop_equals_the_dense_one() {
    // The single-window fixture image through the training path (one window, no stride).
    let image = LoadedImage::open(&fixture("astronaut_32x80_rgb.png")).unwrap();
    let dense = hog::compute(image.view(), &HogParams::PAPER, (8, 8)).unwrap();
    let mut out = Vec::new();
    hog::window_descriptor(
        image.view(),
        &HogParams::PAPER,
        &mut Default::default(),
        &mut Default::default(),
        &mut out,
    )
    .unwrap();
    assert_eq!(out, dense.descriptor(0));
}

/// Runs `tagsight inspect hog IMAGE --window WxH --stride S`: its stdout, or None if it failed.
fn inspect_hog(image: &Path, window: &str, stride: usize) -> Option<String> {
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_tagsight"))
        .args(["inspect", "hog"])
        .arg(image)
        .args(["--window", window, "--stride", &stride.to_string()])
        .env("RUST_LOG", "error")
        .output()
        .expect("the tagsight binary runs");
    output
        .status
        .success()
        .then(|| String::from_utf8(output.stdout).expect("JSON is UTF-8"))
}

#[test]
fn inspect_hog_lists_windows_in_opencv_order() {
    let path = fixture("astronaut_72x104_gray.png");
    let json = inspect_hog(&path, "32x80", 8).unwrap();
    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(value["window"], serde_json::json!([32, 80]));
    let positions = value["positions"].as_array().unwrap();
    // (72 - 32) / 8 + 1 = 6 columns, (104 - 80) / 8 + 1 = 4 rows, row-major.
    assert_eq!(positions.len(), 24);
    assert_eq!(positions[1], serde_json::json!([8, 0]));
    assert_eq!(positions[6], serde_json::json!([0, 8]));
    let descriptors = value["descriptors"].as_array().unwrap();
    assert_eq!(descriptors.len(), 24);
    assert_eq!(descriptors[0].as_array().unwrap().len(), 972);

    // Same numbers as the library call.
    let image = LoadedImage::open(&path).unwrap();
    let direct = hog::compute(image.view(), &HogParams::PAPER, (8, 8)).unwrap();
    let first: Vec<f32> = descriptors[5]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap() as f32)
        .collect();
    assert_eq!(first, direct.descriptor(5));

    assert!(inspect_hog(&path, "30x80", 8).is_none()); // (30 - 16) % 8 != 0
    assert!(inspect_hog(Path::new("/nonexistent.png"), "32x80", 8).is_none());
}

#[test]
fn gray_and_rgb_of_a_gray_picture_agree() {
    // An RGB image whose three channels are equal has the same gradients as its gray version.
    let image = LoadedImage::open(&fixture("coffee_96x144_gray.png")).unwrap();
    let gray = image.view();
    let rgb: Vec<u8> = gray.data().iter().flat_map(|&v| [v, v, v]).collect();
    let rgb = ImageRef::new(gray.width(), gray.height(), 3, &rgb).unwrap();
    let a = hog::compute(gray, &HogParams::PAPER, (8, 8)).unwrap();
    let b = hog::compute(rgb, &HogParams::PAPER, (8, 8)).unwrap();
    assert_eq!(a.values, b.values);
}
