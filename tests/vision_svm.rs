//! The SVM solver against LIBLINEAR through scikit-learn's LinearSVC
//! (fixture from tests/fixtures/svm/generate.py).

use std::collections::HashMap;
use std::path::Path;

use serde::Deserialize;
use tagsight::vision::svm::{self, ClassWeights, Loss, SampleSet, TrainOptions};

/// Both solvers run to a projected-gradient tolerance of ~1e-8, so the unique optimum agrees to
/// far better than this.
const MAX_COEFF_DIFF: f32 = 1e-3;

#[derive(Deserialize)]
struct Fixture {
    data: HashMap<String, Data>,
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Data {
    x: Vec<Vec<f32>>,
    y: Vec<i32>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum Weighting {
    Named(String),
    Manual { positive: f64, negative: f64 },
}

#[derive(Deserialize)]
struct Case {
    data: String,
    loss: String,
    c: f64,
    class_weights: Weighting,
    weights: Vec<f32>,
    bias: f32,
}

#[test]
fn optimum_matches_liblinear() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/svm/liblinear_cases.json");
    let fixture: Fixture = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    assert_eq!(fixture.cases.len(), 24);
    for case in &fixture.cases {
        let data = &fixture.data[&case.data];
        let mut set = SampleSet::new(data.x[0].len());
        for (x, &y) in data.x.iter().zip(&data.y) {
            set.push(x, y > 0).unwrap();
        }
        let options = TrainOptions {
            c_grid: vec![case.c],
            loss: if case.loss == "hinge" {
                Loss::Hinge
            } else {
                Loss::SquaredHinge
            },
            class_weights: match &case.class_weights {
                Weighting::Named(name) if name == "equal" => ClassWeights::Equal,
                Weighting::Named(name) if name == "balanced" => ClassWeights::Balanced,
                Weighting::Named(other) => panic!("unknown weighting {other}"),
                Weighting::Manual { positive, negative } => ClassWeights::Manual {
                    positive: *positive,
                    negative: *negative,
                },
            },
            tolerance: 1e-8,
            max_epochs: 100_000,
            ..TrainOptions::default()
        };
        let svm = svm::fit(&set, case.c, &options).unwrap();
        let label = format!("{} {} C={}", case.data, case.loss, case.c);
        for (ours, theirs) in svm.weights.iter().zip(&case.weights) {
            assert!(
                (ours - theirs).abs() <= MAX_COEFF_DIFF,
                "{label}: {:?} vs {:?}",
                svm.weights,
                case.weights
            );
        }
        assert!(
            (svm.bias - case.bias).abs() <= MAX_COEFF_DIFF,
            "{label}: bias {} vs {}",
            svm.bias,
            case.bias
        );
    }
}

#[test]
fn cross_validation_prefers_regularisation_on_noisy_data_deterministically() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/svm/liblinear_cases.json");
    let fixture: Fixture = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let data = &fixture.data["noisy"];
    let mut set = SampleSet::new(data.x[0].len());
    for (x, &y) in data.x.iter().zip(&data.y) {
        set.push(x, y > 0).unwrap();
    }
    let model = svm::train(&set, &TrainOptions::default()).unwrap();
    // 10% of the labels are flipped: no C can fit them all, and the chosen C's cross-validated
    // accuracy is the best of the grid.
    assert!(
        model.train_accuracy < 0.95 && model.train_accuracy > 0.7,
        "{model:?}"
    );
    let best = model.cv_scores.iter().map(|&(_, a)| a).fold(0.0, f64::max);
    assert_eq!(model.cv_accuracy, Some(best));
    assert!(best > 0.7);
    assert_eq!(model, svm::train(&set, &TrainOptions::default()).unwrap());
}
