//! Summary statistics: mean and percentile-bootstrap confidence intervals.

use rand::Rng;

/// Arithmetic mean; 0 when empty.
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        0.0
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

/// 95 % percentile-bootstrap interval of the mean of `values` from `resamples` resamples.
pub fn bootstrap_ci95(values: &[f64], resamples: usize, rng: &mut impl Rng) -> [f64; 2] {
    if values.len() < 2 {
        let m = mean(values);
        return [m, m];
    }
    let mut means: Vec<f64> = (0..resamples.max(1))
        .map(|_| {
            (0..values.len())
                .map(|_| values[rng.random_range(0..values.len())])
                .sum::<f64>()
                / values.len() as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    let at = |q: f64| means[((q * (means.len() - 1) as f64).round() as usize).min(means.len() - 1)];
    [at(0.025), at(0.975)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn bootstrap_interval_brackets_the_mean() {
        let v: Vec<f64> = (0..30).map(f64::from).collect();
        let [lo, hi] = bootstrap_ci95(&v, 2000, &mut ChaCha8Rng::seed_from_u64(0));
        // Mean 14.5, standard error 8.8/√30 ≈ 1.6: interval ≈ 14.5 ± 3.2.
        assert!(
            lo < 14.5 && hi > 14.5 && lo > 10.0 && hi < 19.0,
            "{lo} {hi}"
        );
        assert_eq!(
            bootstrap_ci95(&[3.0], 10, &mut ChaCha8Rng::seed_from_u64(0)),
            [3.0, 3.0]
        );
    }
}
