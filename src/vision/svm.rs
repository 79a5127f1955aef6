//! Linear SVM training for the HOG detectors.
//!
//! Solver: dual coordinate descent for L2-regularised linear SVMs (Hsieh, Chang, Lin, Keerthi,
//! Sathiya, Sundararajan, ICML 2008), the default solver of LIBLINEAR, written here from the
//! paper. Why this one: for a linear kernel over dense features of a few thousand dimensions it
//! needs no kernel matrix (memory is the samples plus one weight vector, where SMO on a kernel
//! matrix grows with n^2), has no learning rate to tune (unlike Pegasos or other SGD), reaches a
//! tight optimum in a few dozen passes with a stopping rule on the projected gradient, and is
//! exactly reproducible with a seeded visiting order. The bias is an extra constant feature and
//! is regularised like the weights (LIBLINEAR's `-B 1`), which makes the optimum unique.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::error::VisionError;

/// A linear detector: `score = weights . x + bias`. OpenCV's `setSVMDetector` takes the same
/// numbers as `[weights..., rho]` with `rho = bias` (see [`LinearSvm::to_opencv`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearSvm {
    pub weights: Vec<f32>,
    pub bias: f32,
}

impl LinearSvm {
    pub fn score(&self, features: &[f32]) -> f32 {
        let dot: f64 = self
            .weights
            .iter()
            .zip(features)
            .map(|(&w, &x)| f64::from(w) * f64::from(x))
            .sum();
        (dot + f64::from(self.bias)) as f32
    }

    /// The coefficient vector for `cv2.HOGDescriptor.setSVMDetector`: weights, then rho.
    pub fn to_opencv(&self) -> Vec<f32> {
        let mut v = self.weights.clone();
        v.push(self.bias);
        v
    }

    /// Reads OpenCV's layout: `descriptor_len` weights, optionally followed by rho.
    pub fn from_opencv(coefficients: &[f32], descriptor_len: usize) -> Result<Self, VisionError> {
        match coefficients.len() {
            n if n == descriptor_len => Ok(Self {
                weights: coefficients.to_vec(),
                bias: 0.0,
            }),
            n if n == descriptor_len + 1 => Ok(Self {
                weights: coefficients[..descriptor_len].to_vec(),
                bias: coefficients[descriptor_len],
            }),
            n => Err(VisionError::DetectorLength {
                expected: descriptor_len,
                actual: n,
            }),
        }
    }
}

/// Labelled feature vectors, stored as one flat matrix.
#[derive(Debug, Clone, Default)]
pub struct SampleSet {
    dim: usize,
    features: Vec<f32>,
    labels: Vec<bool>,
}

impl SampleSet {
    pub fn new(dim: usize) -> Self {
        Self {
            dim,
            features: Vec::new(),
            labels: Vec::new(),
        }
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Adds one sample; `positive` is the label.
    pub fn push(&mut self, features: &[f32], positive: bool) -> Result<(), VisionError> {
        if features.len() != self.dim {
            return Err(VisionError::TrainingSet(format!(
                "sample has {} features, the set has {}",
                features.len(),
                self.dim
            )));
        }
        if features.iter().any(|v| !v.is_finite()) {
            return Err(VisionError::TrainingSet(
                "sample has a non-finite feature".into(),
            ));
        }
        self.features.extend_from_slice(features);
        self.labels.push(positive);
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.labels.len()
    }

    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    pub fn features(&self, index: usize) -> &[f32] {
        &self.features[index * self.dim..(index + 1) * self.dim]
    }

    pub fn label(&self, index: usize) -> bool {
        self.labels[index]
    }

    pub fn positives(&self) -> usize {
        self.labels.iter().filter(|&&l| l).count()
    }

    pub fn negatives(&self) -> usize {
        self.len() - self.positives()
    }

    pub fn subset(&self, indices: &[usize]) -> SampleSet {
        let mut out = SampleSet::new(self.dim);
        for &i in indices {
            out.features.extend_from_slice(self.features(i));
            out.labels.push(self.labels[i]);
        }
        out
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Loss {
    /// max(0, 1 - y f(x)): LIBLINEAR `-s 3`, SVMLight (what Dalal and Triggs used).
    Hinge,
    /// max(0, 1 - y f(x))^2: LIBLINEAR `-s 1`.
    SquaredHinge,
}

/// Per-class multipliers of C.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ClassWeights {
    /// Both classes weigh 1.
    Equal,
    /// n / (2 n_class), scikit-learn's "balanced": the rarer class weighs more.
    Balanced,
    Manual {
        positive: f64,
        negative: f64,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainOptions {
    /// Candidate values of C; with more than one, k-fold cross-validation picks one.
    pub c_grid: Vec<f64>,
    pub folds: usize,
    pub class_weights: ClassWeights,
    pub loss: Loss,
    /// Value of the constant feature that carries the bias (LIBLINEAR `-B`).
    pub bias_feature: f64,
    /// Stop when the projected gradient's spread is below this (LIBLINEAR's `eps`).
    pub tolerance: f64,
    pub max_epochs: usize,
    /// Seeds the visiting order and the fold assignment: same data, same model.
    pub seed: u64,
}

impl Default for TrainOptions {
    fn default() -> Self {
        Self {
            c_grid: vec![0.001, 0.01, 0.1, 1.0, 10.0],
            folds: 5,
            class_weights: ClassWeights::Balanced,
            loss: Loss::Hinge,
            bias_feature: 1.0,
            tolerance: 1e-3,
            max_epochs: 1000,
            seed: 0x5eed,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainedModel {
    pub svm: LinearSvm,
    /// The C the model was trained with.
    pub c: f64,
    /// Fraction of the training samples classified right (score >= 0 is positive).
    pub train_accuracy: f64,
    /// Mean k-fold accuracy at the chosen C; `None` when only one C was given.
    pub cv_accuracy: Option<f64>,
    /// (C, cross-validated accuracy) for every candidate.
    pub cv_scores: Vec<(f64, f64)>,
}

/// Trains on `set`, choosing C by deterministic stratified k-fold cross-validation when
/// `options.c_grid` has more than one value (ties go to the smaller C), then refits on all data.
pub fn train(set: &SampleSet, options: &TrainOptions) -> Result<TrainedModel, VisionError> {
    validate(set, options)?;
    let (cv_scores, c) = if options.c_grid.len() == 1 {
        (Vec::new(), options.c_grid[0])
    } else {
        let folds = stratified_folds(set, options)?;
        let mut scores = Vec::with_capacity(options.c_grid.len());
        for &c in &options.c_grid {
            scores.push((c, cross_validate(set, &folds, c, options)));
        }
        let mut best = scores[0];
        for &(c, acc) in &scores[1..] {
            if acc > best.1 || (acc == best.1 && c < best.0) {
                best = (c, acc);
            }
        }
        (scores, best.0)
    };
    let svm = fit(set, c, options)?;
    let cv_accuracy = cv_scores.iter().find(|(cc, _)| *cc == c).map(|&(_, a)| a);
    Ok(TrainedModel {
        train_accuracy: accuracy(&svm, set),
        svm,
        c,
        cv_accuracy,
        cv_scores,
    })
}

fn validate(set: &SampleSet, options: &TrainOptions) -> Result<(), VisionError> {
    if set.positives() == 0 || set.negatives() == 0 {
        return Err(VisionError::TrainingSet(format!(
            "need positives and negatives, got {} and {}",
            set.positives(),
            set.negatives()
        )));
    }
    if options.c_grid.is_empty() || options.c_grid.iter().any(|&c| !(c > 0.0 && c.is_finite())) {
        return Err(VisionError::TrainOptions(format!(
            "C candidates must be positive: {:?}",
            options.c_grid
        )));
    }
    if options.c_grid.len() > 1 && options.folds < 2 {
        return Err(VisionError::TrainOptions(
            "choosing C needs at least 2 folds".into(),
        ));
    }
    if let ClassWeights::Manual { positive, negative } = options.class_weights {
        if !(positive > 0.0 && negative > 0.0) {
            return Err(VisionError::TrainOptions(
                "class weights must be positive".into(),
            ));
        }
    }
    if options.tolerance.is_nan() || options.tolerance <= 0.0 || options.max_epochs == 0 {
        return Err(VisionError::TrainOptions(
            "tolerance and max_epochs must be positive".into(),
        ));
    }
    Ok(())
}

/// Fraction of samples on the right side of the hyperplane (score >= 0 means positive, as
/// OpenCV's `detect` with hitThreshold 0).
pub fn accuracy(svm: &LinearSvm, set: &SampleSet) -> f64 {
    if set.is_empty() {
        return 0.0;
    }
    let right = (0..set.len())
        .filter(|&i| (svm.score(set.features(i)) >= 0.0) == set.label(i))
        .count();
    right as f64 / set.len() as f64
}

/// Fold of every sample: each class shuffled with the seed and dealt round-robin.
fn stratified_folds(set: &SampleSet, options: &TrainOptions) -> Result<Vec<usize>, VisionError> {
    let smallest = set.positives().min(set.negatives());
    if smallest < options.folds {
        return Err(VisionError::TrainingSet(format!(
            "{}-fold cross-validation needs at least {} samples of each class, the smaller class has {smallest}",
            options.folds, options.folds
        )));
    }
    let mut rng = Pcg64::seed_from_u64(options.seed ^ 0xf01d);
    let mut fold = vec![0usize; set.len()];
    for class in [true, false] {
        let mut members: Vec<usize> = (0..set.len()).filter(|&i| set.label(i) == class).collect();
        members.shuffle(&mut rng);
        for (rank, i) in members.into_iter().enumerate() {
            fold[i] = rank % options.folds;
        }
    }
    Ok(fold)
}

fn cross_validate(set: &SampleSet, folds: &[usize], c: f64, options: &TrainOptions) -> f64 {
    let mut right = 0usize;
    for k in 0..options.folds {
        let train_idx: Vec<usize> = (0..set.len()).filter(|&i| folds[i] != k).collect();
        let test_idx: Vec<usize> = (0..set.len()).filter(|&i| folds[i] == k).collect();
        let train_set = set.subset(&train_idx);
        // Both classes are in every training split: each class has >= folds members.
        let svm = fit(&train_set, c, options).expect("stratified split keeps both classes");
        right += test_idx
            .iter()
            .filter(|&&i| (svm.score(set.features(i)) >= 0.0) == set.label(i))
            .count();
    }
    right as f64 / set.len() as f64
}

/// Solves the SVM for one C by dual coordinate descent (with LIBLINEAR's shrinking).
pub fn fit(set: &SampleSet, c: f64, options: &TrainOptions) -> Result<LinearSvm, VisionError> {
    let mut one_c = options.clone();
    one_c.c_grid = vec![c];
    validate(set, &one_c)?;
    let n = set.len();
    let dim = set.dim();
    let (weight_pos, weight_neg) = match options.class_weights {
        ClassWeights::Equal => (1.0, 1.0),
        ClassWeights::Balanced => {
            let half = n as f64 / 2.0;
            (half / set.positives() as f64, half / set.negatives() as f64)
        }
        ClassWeights::Manual { positive, negative } => (positive, negative),
    };
    // Per-sample box bound U and diagonal shift D of the dual (Hsieh et al., table 1).
    let bounds = |positive: bool| {
        let ci = c * if positive { weight_pos } else { weight_neg };
        match options.loss {
            Loss::Hinge => (ci, 0.0),
            Loss::SquaredHinge => (f64::INFINITY, 0.5 / ci),
        }
    };
    let bias_x = options.bias_feature;
    let sign = |i: usize| if set.label(i) { 1.0 } else { -1.0 };
    let q_diag: Vec<f64> = (0..n)
        .map(|i| {
            let norm: f64 = set.features(i).iter().map(|&v| f64::from(v).powi(2)).sum();
            norm + bias_x * bias_x + bounds(set.label(i)).1
        })
        .collect();

    let mut w = vec![0.0f64; dim];
    let mut b = 0.0f64;
    let mut alpha = vec![0.0f64; n];
    let mut index: Vec<usize> = (0..n).collect();
    let mut active = n;
    let mut rng = Pcg64::seed_from_u64(options.seed);
    let (mut pg_max_old, mut pg_min_old) = (f64::INFINITY, f64::NEG_INFINITY);
    for _epoch in 0..options.max_epochs {
        let (mut pg_max, mut pg_min) = (f64::NEG_INFINITY, f64::INFINITY);
        index[..active].shuffle(&mut rng);
        let mut s = 0;
        while s < active {
            let i = index[s];
            let x = set.features(i);
            let y = sign(i);
            let (upper, diag) = bounds(set.label(i));
            let wx: f64 = w
                .iter()
                .zip(x)
                .map(|(&wk, &xk)| wk * f64::from(xk))
                .sum::<f64>()
                + b * bias_x;
            let g = y * wx - 1.0 + diag * alpha[i];
            let mut pg = 0.0;
            if alpha[i] == 0.0 {
                if g > pg_max_old {
                    active -= 1;
                    index.swap(s, active);
                    continue;
                }
                if g < 0.0 {
                    pg = g;
                }
            } else if alpha[i] == upper {
                if g < pg_min_old {
                    active -= 1;
                    index.swap(s, active);
                    continue;
                }
                if g > 0.0 {
                    pg = g;
                }
            } else {
                pg = g;
            }
            pg_max = pg_max.max(pg);
            pg_min = pg_min.min(pg);
            if pg.abs() > 1e-12 {
                let old = alpha[i];
                alpha[i] = (old - g / q_diag[i]).clamp(0.0, upper);
                let step = (alpha[i] - old) * y;
                for (wk, &xk) in w.iter_mut().zip(x) {
                    *wk += step * f64::from(xk);
                }
                b += step * bias_x;
            }
            s += 1;
        }
        if pg_max - pg_min <= options.tolerance {
            if active == n {
                break;
            }
            // Converged on the shrunk problem: check once more on all samples.
            active = n;
            pg_max_old = f64::INFINITY;
            pg_min_old = f64::NEG_INFINITY;
            continue;
        }
        pg_max_old = if pg_max <= 0.0 { f64::INFINITY } else { pg_max };
        pg_min_old = if pg_min >= 0.0 {
            f64::NEG_INFINITY
        } else {
            pg_min
        };
    }
    Ok(LinearSvm {
        weights: w.iter().map(|&v| v as f32).collect(),
        bias: (b * bias_x) as f32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_points() -> SampleSet {
        let mut set = SampleSet::new(1);
        set.push(&[1.0], true).unwrap();
        set.push(&[-1.0], false).unwrap();
        set
    }

    fn options(loss: Loss) -> TrainOptions {
        TrainOptions {
            c_grid: vec![1.0],
            class_weights: ClassWeights::Equal,
            loss,
            tolerance: 1e-9,
            ..TrainOptions::default()
        }
    }

    #[test]
    fn two_symmetric_points_have_closed_form_solutions() {
        // Points x = +1 (positive) and x = -1 (negative), bias feature 1. By symmetry the bias
        // is 0 and both duals are equal (alpha). Hinge: dual 2 alpha - 2 alpha^2 with alpha <= C,
        // so w = 2 min(C, 0.5). Squared hinge: primal 1/2 w^2 + 2 C (1 - w)^2, so
        // w = 4C / (4C + 1).
        let cases = [
            (Loss::Hinge, 0.1, 0.2),
            (Loss::Hinge, 0.25, 0.5),
            (Loss::Hinge, 1.0, 1.0),
            (Loss::Hinge, 100.0, 1.0),
            (Loss::SquaredHinge, 0.25, 0.5),
            (Loss::SquaredHinge, 1.0, 0.8),
            (Loss::SquaredHinge, 10.0, 40.0 / 41.0),
        ];
        for (loss, c, w) in cases {
            let svm = fit(&two_points(), c, &options(loss)).unwrap();
            assert!(
                (svm.weights[0] - w as f32).abs() < 1e-5,
                "{loss:?} C={c}: {svm:?}"
            );
            assert!(svm.bias.abs() < 1e-6, "{loss:?} C={c}: {svm:?}");
        }
    }

    #[test]
    fn class_weight_moves_the_boundary_towards_the_lighter_class() {
        // Hinge with C = 0.1 keeps both duals at their bounds C * weight: alpha+ = 0.3,
        // alpha- = 0.1, so w = 0.3 + 0.1 = 0.4 and b = 0.3 - 0.1 = 0.2 (positive side grows).
        let opts = TrainOptions {
            class_weights: ClassWeights::Manual {
                positive: 3.0,
                negative: 1.0,
            },
            ..options(Loss::Hinge)
        };
        let svm = fit(&two_points(), 0.1, &opts).unwrap();
        assert!((svm.weights[0] - 0.4).abs() < 1e-6, "{svm:?}");
        assert!((svm.bias - 0.2).abs() < 1e-6, "{svm:?}");
    }

    #[test]
    fn separable_blobs_are_learned_perfectly_and_deterministically() {
        let mut set = SampleSet::new(2);
        for k in 0..40 {
            let t = k as f32 * 0.1;
            set.push(&[2.0 + t.sin(), 1.0 + t.cos()], true).unwrap();
            set.push(&[-2.0 + t.cos(), -1.0 + t.sin()], false).unwrap();
        }
        let model = train(&set, &TrainOptions::default()).unwrap();
        assert_eq!(model.train_accuracy, 1.0);
        assert_eq!(model.cv_accuracy, Some(1.0));
        assert_eq!(model.cv_scores.len(), 5);
        // Every C separates these blobs, so the tie goes to the smallest one.
        assert_eq!(model.c, 0.001);
        let again = train(&set, &TrainOptions::default()).unwrap();
        assert_eq!(model, again);
    }

    #[test]
    fn refuses_degenerate_training_sets() {
        let mut only_pos = SampleSet::new(1);
        only_pos.push(&[1.0], true).unwrap();
        assert!(train(&only_pos, &TrainOptions::default()).is_err());
        // Cross-validation with 5 folds needs 5 of each class.
        assert!(train(&two_points(), &TrainOptions::default()).is_err());
        let mut set = SampleSet::new(2);
        assert!(set.push(&[1.0], true).is_err());
        assert!(set.push(&[f32::NAN, 0.0], true).is_err());
    }

    #[test]
    fn opencv_coefficient_layout_round_trips() {
        let svm = LinearSvm {
            weights: vec![1.0, -2.0],
            bias: 0.5,
        };
        assert_eq!(svm.to_opencv(), vec![1.0, -2.0, 0.5]);
        assert_eq!(LinearSvm::from_opencv(&svm.to_opencv(), 2).unwrap(), svm);
        assert_eq!(svm.score(&[3.0, 1.0]), 1.5);
        assert!(LinearSvm::from_opencv(&[1.0; 5], 2).is_err());
    }
}
