//! Summary statistics of error samples, shared by the RFID leave-one-out evaluation and the
//! evaluation harness, so both report the same measures computed the same way.

/// The p-th percentile (0..=100) of ascending, non-empty `sorted`, interpolating linearly
/// between order statistics at rank p/100 * (n - 1) (numpy's default, so p50 is the usual
/// median).
pub fn percentile_linear(sorted: &[f64], p: f64) -> f64 {
    let rank = p / 100.0 * (sorted.len() - 1) as f64;
    let lower = rank.floor() as usize;
    let upper = (lower + 1).min(sorted.len() - 1);
    sorted[lower] + (rank - lower as f64) * (sorted[upper] - sorted[lower])
}

/// Root mean square; NaN for no values.
pub fn rmse(values: &[f64]) -> f64 {
    (values.iter().map(|e| e * e).sum::<f64>() / values.len() as f64).sqrt()
}

/// Mean of values; NaN for none.
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// Median of unsorted values (the linear-interpolation p50: the mean of the middle two of an
/// even count); NaN for none.
pub fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    percentile_linear(&sorted, 50.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_linearly() {
        // numpy.percentile([1, 2, 3, 4], [0, 50, 90, 100]) = 1, 2.5, 3.7, 4.
        let values = [1.0, 2.0, 3.0, 4.0];
        for (p, expected) in [(0.0, 1.0), (50.0, 2.5), (90.0, 3.7), (100.0, 4.0)] {
            assert!(
                (percentile_linear(&values, p) - expected).abs() < 1e-12,
                "p{p}"
            );
        }
        assert_eq!(percentile_linear(&[7.0], 90.0), 7.0);
    }

    #[test]
    fn rmse_mean_and_median_of_known_values() {
        // [3, 4]: RMSE sqrt((9 + 16) / 2), mean 3.5, median 3.5; [5, 1, 3]: median 3.
        assert!((rmse(&[4.0, 3.0]) - 12.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(mean(&[4.0, 3.0]), 3.5);
        assert_eq!(median(&[4.0, 3.0]), 3.5);
        assert_eq!(median(&[5.0, 1.0, 3.0]), 3.0);
        assert!(rmse(&[]).is_nan() && mean(&[]).is_nan() && median(&[]).is_nan());
    }
}
