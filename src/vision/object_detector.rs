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
}

/// Platt scaling (Platt 1999): P(object | score) = 1 / (1 + exp(a * score + b)), with a < 0
/// fitted on held-out scores.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlattScaling {
    pub a: f64,
    pub b: f64,
}

impl PlattScaling {
    pub fn probability(&self, score: f32) -> f64 {
        let z = self.a * f64::from(score) + self.b;
        if z >= 0.0 {
            let e = (-z).exp();
            e / (1.0 + e)
        } else {
            1.0 / (1.0 + z.exp())
        }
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
}
