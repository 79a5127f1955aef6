//! An object's trained detector pair: a frontal and a side view detector sharing one HOG layout,
//! and the detection options they run with. Training (the simulator's sample sets, the API's
//! uploads) builds it; the per-frame pipeline runs it.

use serde::{Deserialize, Serialize};

use super::{DetectOptions, Grouping, HogParams, LinearSvm};

/// An object's two view detectors, sharing one HOG layout (and so one feature pyramid).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectDetector {
    pub params: HogParams,
    pub frontal: LinearSvm,
    pub side: LinearSvm,
    pub options: DetectOptions,
    /// Maps a window's score to the probability that it holds the object; `None` for a
    /// detector trained before calibration existed (see [`ObjectDetector::probability`]).
    #[serde(default)]
    pub calibration: Option<PlattScaling>,
}

impl ObjectDetector {
    /// The probability that a window of this `score` holds the object.
    pub fn probability(&self, score: f32) -> f64 {
        self.calibration
            .unwrap_or_else(|| PlattScaling::uncalibrated(self.options.hit_threshold))
            .probability(score)
    }

    /// The score of a window with this `probability` of holding the object, in (0, 1).
    pub fn score_at_probability(&self, probability: f64) -> f32 {
        self.calibration
            .unwrap_or_else(|| PlattScaling::uncalibrated(self.options.hit_threshold))
            .score_at(probability)
    }
}

/// Platt scaling (Platt 1999): P(object | score) = 1 / (1 + exp(a * score + b)), with a < 0
/// fitted on held-out scores.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlattScaling {
    pub a: f64,
    pub b: f64,
}

impl PlattScaling {
    /// The score whose probability is `probability`, in (0, 1): the inverse of
    /// [`PlattScaling::probability`].
    pub fn score_at(&self, probability: f64) -> f32 {
        let z = (1.0 / probability - 1.0).ln();
        ((z - self.b) / self.a) as f32
    }

    pub fn probability(&self, score: f32) -> f64 {
        let z = self.a * f64::from(score) + self.b;
        if z >= 0.0 {
            let e = (-z).exp();
            e / (1.0 + e)
        } else {
            1.0 / (1.0 + z.exp())
        }
    }

    /// Fits `a` and `b` to held-out `(score, is_object)` pairs by maximum likelihood, as Platt
    /// (1999) proposed, with his prior-corrected targets ((N+ + 1) / (N+ + 2) for objects,
    /// 1 / (N- + 2) for the rest, so a separable set does not drive `a` to infinity) and the
    /// numerically robust Newton iteration with backtracking of Lin, Lin and Weng (2007, "A
    /// note on Platt's probabilistic outputs for support vector machines", Algorithm 1).
    /// `None` without both classes.
    pub fn fit(scores: &[(f32, bool)]) -> Option<Self> {
        const MAX_ITER: usize = 100;
        const MIN_STEP: f64 = 1e-10;
        const SIGMA: f64 = 1e-12;
        const EPS: f64 = 1e-5;
        let prior1 = scores.iter().filter(|(_, y)| *y).count() as f64;
        let prior0 = scores.len() as f64 - prior1;
        if prior1 == 0.0 || prior0 == 0.0 {
            return None;
        }
        let hi = (prior1 + 1.0) / (prior1 + 2.0);
        let lo = 1.0 / (prior0 + 2.0);
        let data: Vec<(f64, f64)> = scores
            .iter()
            .map(|&(f, y)| (f64::from(f), if y { hi } else { lo }))
            .collect();
        // Negative log-likelihood, written to avoid overflow of exp for either sign.
        let objective = |a: f64, b: f64| -> f64 {
            data.iter()
                .map(|&(f, t)| {
                    let z = f * a + b;
                    if z >= 0.0 {
                        t * z + (1.0 + (-z).exp()).ln()
                    } else {
                        (t - 1.0) * z + (1.0 + z.exp()).ln()
                    }
                })
                .sum()
        };
        let (mut a, mut b) = (0.0, ((prior0 + 1.0) / (prior1 + 1.0)).ln());
        let mut fval = objective(a, b);
        for _ in 0..MAX_ITER {
            // Gradient and Hessian (plus sigma on the diagonal, to keep it positive definite).
            let (mut h11, mut h22, mut h21, mut g1, mut g2) = (SIGMA, SIGMA, 0.0, 0.0, 0.0);
            for &(f, t) in &data {
                let z = f * a + b;
                let (p, q) = if z >= 0.0 {
                    let e = (-z).exp();
                    (e / (1.0 + e), 1.0 / (1.0 + e))
                } else {
                    let e = z.exp();
                    (1.0 / (1.0 + e), e / (1.0 + e))
                };
                let d2 = p * q;
                h11 += f * f * d2;
                h22 += d2;
                h21 += f * d2;
                let d1 = t - p;
                g1 += f * d1;
                g2 += d1;
            }
            if g1.abs() < EPS && g2.abs() < EPS {
                break;
            }
            let det = h11 * h22 - h21 * h21;
            let da = -(h22 * g1 - h21 * g2) / det;
            let db = -(-h21 * g1 + h11 * g2) / det;
            let gd = g1 * da + g2 * db;
            let mut step = 1.0;
            while step >= MIN_STEP {
                let (na, nb) = (a + step * da, b + step * db);
                let nf = objective(na, nb);
                if nf < fval + 1e-4 * step * gd {
                    (a, b, fval) = (na, nb, nf);
                    break;
                }
                step /= 2.0;
            }
            if step < MIN_STEP {
                // Line search failed: the current point is as good as it gets.
                break;
            }
        }
        Some(Self { a, b })
    }

    /// Without held-out scores: even odds at the hit threshold, a factor e per unit of score.
    pub fn uncalibrated(hit_threshold: f32) -> Self {
        Self {
            a: -1.0,
            b: f64::from(hit_threshold),
        }
    }
}

/// Default detection options for trained object detectors: OpenCV's multi-scale defaults with
/// non-maximum suppression, since one object is expected per region.
pub fn default_detect_options() -> DetectOptions {
    DetectOptions {
        grouping: Grouping::Nms { iou: 0.3 },
        ..DetectOptions::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn platt_probabilities_are_monotone_and_even_at_the_threshold() {
        let platt = PlattScaling::uncalibrated(0.3);
        assert!((platt.probability(0.3) - 0.5).abs() < 1e-12);
        assert!(platt.probability(2.0) > platt.probability(1.0));
        assert!(platt.probability(-800.0) >= 0.0 && platt.probability(800.0) <= 1.0);
        let fitted = PlattScaling { a: -4.0, b: 1.0 };
        assert!((fitted.probability(0.25) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn score_at_inverts_the_probability() {
        let platt = PlattScaling { a: -4.0, b: 1.0 };
        // ln(1 / 0.2 - 1) = ln 4, and (ln 4 - 1) / -4 = -0.09657 (by hand).
        assert!((platt.score_at(0.2) + 0.096_57).abs() < 1e-4);
        for p in [0.05, 0.2, 0.5, 0.9] {
            assert!(
                (platt.probability(platt.score_at(p)) - p).abs() < 1e-6,
                "{p}"
            );
        }
    }

    #[test]
    fn platt_fit_recovers_a_known_sigmoid() {
        // Scores on a fine grid, labels drawn from P = 1 / (1 + exp(-2 s + 0.5)) by a fixed
        // low-discrepancy rule (a label is positive when a golden-ratio sequence falls below
        // P), so the empirical frequencies follow the sigmoid closely.
        let truth = PlattScaling { a: -2.0, b: 0.5 };
        let mut u = 0.0f64;
        let scores: Vec<(f32, bool)> = (0..20_000)
            .map(|i| {
                let s = -3.0 + 6.0 * (i % 400) as f32 / 399.0;
                u = (u + 0.618_033_988_749_895) % 1.0;
                (s, u < truth.probability(s))
            })
            .collect();
        let fitted = PlattScaling::fit(&scores).unwrap();
        assert!((fitted.a - truth.a).abs() < 0.05, "{fitted:?}");
        assert!((fitted.b - truth.b).abs() < 0.05, "{fitted:?}");
        // Separable scores: the prior-corrected targets keep the slope finite.
        let separable = [(-1.0, false), (-0.5, false), (0.5, true), (1.0, true)];
        let fitted = PlattScaling::fit(&separable).unwrap();
        assert!(fitted.a.is_finite() && fitted.a < 0.0, "{fitted:?}");
        assert!(fitted.probability(1.0) > 0.5 && fitted.probability(-1.0) < 0.5);
        // One class only: nothing to fit.
        assert_eq!(PlattScaling::fit(&[(1.0, true)]), None);
    }
}
