//! Detection against OpenCV 4.14's `detect` and `detectMultiScale`, and the pyramid's resize
//! against `cv2.resize(INTER_LINEAR_EXACT)` (fixtures from tests/fixtures/hog/generate.py).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use tagsight::geometry::PixelRect;
use tagsight::vision::pyramid::{self, ResizeScratch};
use tagsight::vision::{
    DetectOptions, DetectScratch, Detection, Grouping, HogParams, ImageBuf, LinearSvm, LoadedImage,
    detect_multiscale, detect_single_scale,
};

/// Window scores may differ from OpenCV's by this much: features differ by up to ~4e-4
/// (OpenCV's polynomial atan2, docs/ARCHITECTURE.md); measured worst is 4.4e-3 with |w|_1 ~ 780.
const MAX_SCORE_DIFF: f64 = 0.01;
/// The acceptance level for grouped boxes: 95% matched at IoU >= 0.9, both ways.
const MIN_GROUPED_MATCH: f64 = 0.95;
const MATCH_IOU: f64 = 0.9;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/hog")
        .join(name)
}

#[derive(Deserialize)]
struct DetectFixture {
    detectors: HashMap<String, DetectorJson>,
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct DetectorJson {
    weights: Vec<f32>,
    rho: f32,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    image: String,
    region: Option<[i32; 4]>,
    window: (usize, usize),
    block: (usize, usize),
    block_stride: (usize, usize),
    cell: (usize, usize),
    bins: usize,
    detector: String,
    hit_threshold: f64,
    single_scale: SingleScale,
    raw: Vec<Hit>,
    grouped: Vec<Hit>,
}

#[derive(Deserialize)]
struct SingleScale {
    positions: Vec<[i32; 2]>,
    scores: Vec<f64>,
}

#[derive(Deserialize)]
struct Hit {
    rect: [i32; 4],
    score: f64,
}

struct Loaded {
    image: LoadedImage,
    region: PixelRect,
    params: HogParams,
    svm: LinearSvm,
}

fn load(case: &Case, fixture: &DetectFixture) -> Loaded {
    let image = LoadedImage::open(&self::fixture(&case.image)).unwrap();
    let region = match case.region {
        Some([x, y, w, h]) => PixelRect::new(x, y, w, h),
        None => image.view().bounds(),
    };
    let detector = &fixture.detectors[&case.detector];
    Loaded {
        image,
        region,
        params: HogParams {
            window: case.window,
            block: case.block,
            block_stride: case.block_stride,
            cell: case.cell,
            bins: case.bins,
        },
        svm: LinearSvm {
            weights: detector.weights.clone(),
            bias: detector.rho,
        },
    }
}

/// OpenCV's rectangle, moved from region to full-image coordinates.
fn opencv_rect(hit: &Hit, region: PixelRect) -> PixelRect {
    let [x, y, w, h] = hit.rect;
    PixelRect::new(x + region.x, y + region.y, w, h)
}

fn read_fixture() -> DetectFixture {
    serde_json::from_slice(&std::fs::read(fixture("detect_cases.json")).unwrap()).unwrap()
}

#[test]
fn single_scale_scores_and_hits_match_opencv_detect() {
    let fixture = read_fixture();
    assert_eq!(fixture.cases.len(), 4);
    let mut scratch = DetectScratch::default();
    for case in &fixture.cases {
        let loaded = load(case, &fixture);
        let everything = DetectOptions {
            hit_threshold: f32::NEG_INFINITY,
            ..DetectOptions::default()
        };
        let ours = detect_single_scale(
            loaded.image.view(),
            loaded.region,
            &[&loaded.svm],
            &loaded.params,
            &everything,
            &mut scratch,
        )
        .unwrap()
        .remove(0);
        let expected = &case.single_scale;
        assert_eq!(ours.len(), expected.positions.len(), "{}", case.name);
        let mut worst = 0.0f64;
        for (det, (&[x, y], &score)) in ours
            .iter()
            .zip(expected.positions.iter().zip(&expected.scores))
        {
            assert_eq!(
                (det.rect.x, det.rect.y),
                (x + loaded.region.x, y + loaded.region.y),
                "{}: window order",
                case.name
            );
            worst = worst.max((f64::from(det.score) - score).abs());
        }
        eprintln!(
            "{}: {} windows, max score diff {worst:.2e}",
            case.name,
            ours.len()
        );
        assert!(
            worst <= MAX_SCORE_DIFF,
            "{}: max score diff {worst}",
            case.name
        );

        // At the case's threshold the same windows fire, except any within the score
        // tolerance of it.
        let threshold = case.hit_threshold;
        let options = DetectOptions {
            hit_threshold: threshold as f32,
            ..DetectOptions::default()
        };
        let hits = detect_single_scale(
            loaded.image.view(),
            loaded.region,
            &[&loaded.svm],
            &loaded.params,
            &options,
            &mut scratch,
        )
        .unwrap()
        .remove(0);
        let fired: Vec<(i32, i32)> = hits.iter().map(|d| (d.rect.x, d.rect.y)).collect();
        let mut expected_hits = 0;
        for (&[x, y], &score) in expected.positions.iter().zip(&expected.scores) {
            let pos = (x + loaded.region.x, y + loaded.region.y);
            if score >= threshold + MAX_SCORE_DIFF {
                expected_hits += 1;
                assert!(fired.contains(&pos), "{}: missed window {pos:?}", case.name);
            } else if score < threshold - MAX_SCORE_DIFF {
                assert!(!fired.contains(&pos), "{}: extra window {pos:?}", case.name);
            }
        }
        assert!(
            expected_hits >= 20,
            "{}: only {expected_hits} hits",
            case.name
        );
    }
}

/// Fraction of `from` that has a box of IoU >= MATCH_IOU in `to`.
fn matched_fraction(from: &[PixelRect], to: &[PixelRect]) -> f64 {
    if from.is_empty() {
        return 1.0;
    }
    let matched = from
        .iter()
        .filter(|a| to.iter().any(|b| a.iou(b) >= MATCH_IOU))
        .count();
    matched as f64 / from.len() as f64
}

#[test]
fn multiscale_hits_and_groups_match_opencv_detect_multiscale() {
    let fixture = read_fixture();
    let mut scratch = DetectScratch::default();
    for case in &fixture.cases {
        let loaded = load(case, &fixture);
        let raw_options = DetectOptions {
            hit_threshold: case.hit_threshold as f32,
            grouping: Grouping::None,
            ..DetectOptions::default()
        };
        let raw: Vec<Detection> = detect_multiscale(
            loaded.image.view(),
            loaded.region,
            &[&loaded.svm],
            &loaded.params,
            &raw_options,
            &mut scratch,
        )
        .unwrap()
        .remove(0);
        // Raw hits well clear of the threshold are the same rectangles with the same scores.
        let clear = |score: f64| (score - case.hit_threshold).abs() > MAX_SCORE_DIFF;
        let ours_raw: HashMap<[i32; 4], f32> = raw
            .iter()
            .map(|d| ([d.rect.x, d.rect.y, d.rect.w, d.rect.h], d.score))
            .collect();
        let mut compared = 0;
        for hit in case.raw.iter().filter(|h| clear(h.score)) {
            let r = opencv_rect(hit, loaded.region);
            let key = [r.x, r.y, r.w, r.h];
            let score = ours_raw.get(&key).unwrap_or_else(|| {
                panic!("{}: OpenCV hit {key:?} ({}) missing", case.name, hit.score)
            });
            assert!(
                (f64::from(*score) - hit.score).abs() <= MAX_SCORE_DIFF,
                "{}: {key:?} scores {score} vs {}",
                case.name,
                hit.score
            );
            compared += 1;
        }
        let theirs: Vec<PixelRect> = case
            .raw
            .iter()
            .map(|h| opencv_rect(h, loaded.region))
            .collect();
        for d in raw.iter().filter(|d| clear(f64::from(d.score))) {
            assert!(theirs.contains(&d.rect), "{}: extra hit {:?}", case.name, d);
        }
        assert!(compared >= 100, "{}: only {compared} raw hits", case.name);

        let grouped = detect_multiscale(
            loaded.image.view(),
            loaded.region,
            &[&loaded.svm, &loaded.svm],
            &loaded.params,
            &DetectOptions {
                hit_threshold: case.hit_threshold as f32,
                ..DetectOptions::default()
            },
            &mut scratch,
        )
        .unwrap();
        assert_eq!(
            grouped[0], grouped[1],
            "{}: detectors share the pyramid",
            case.name
        );
        let ours: Vec<PixelRect> = grouped[0].iter().map(|d| d.rect).collect();
        let theirs: Vec<PixelRect> = case
            .grouped
            .iter()
            .map(|h| opencv_rect(h, loaded.region))
            .collect();
        assert!(theirs.len() >= 5, "{}: {} groups", case.name, theirs.len());
        let forward = matched_fraction(&theirs, &ours);
        let backward = matched_fraction(&ours, &theirs);
        eprintln!(
            "{}: {compared} raw hits compared; groups matched {forward:.3} of OpenCV's {}, {backward:.3} of our {}",
            case.name,
            theirs.len(),
            ours.len()
        );
        assert!(
            forward >= MIN_GROUPED_MATCH && backward >= MIN_GROUPED_MATCH,
            "{}: {forward:.3} of OpenCV's {} groups matched, {backward:.3} of our {}",
            case.name,
            theirs.len(),
            ours.len()
        );
    }
}

#[derive(Deserialize)]
struct ResizeCases {
    cases: Vec<ResizeCase>,
}

#[derive(Deserialize)]
struct ResizeCase {
    image: String,
    width: usize,
    height: usize,
    expected: String,
}

#[test]
fn pyramid_resize_is_bit_exact_with_opencv() {
    let cases: ResizeCases =
        serde_json::from_slice(&std::fs::read(fixture("resize_cases.json")).unwrap()).unwrap();
    assert_eq!(cases.cases.len(), 8);
    let mut scratch = ResizeScratch::default();
    let mut out = ImageBuf::default();
    for case in &cases.cases {
        let src = LoadedImage::open(&fixture(&case.image)).unwrap();
        let expected = LoadedImage::open(&fixture(&case.expected)).unwrap();
        pyramid::resize_linear_exact(src.view(), case.width, case.height, &mut out, &mut scratch);
        let ours = out.view();
        assert_eq!((ours.width(), ours.height()), (case.width, case.height));
        let differing = ours
            .data()
            .iter()
            .zip(expected.view().data())
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(differing, 0, "{} -> {}", case.image, case.expected);
    }
}
