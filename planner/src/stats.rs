//! Summary statistics: mean, percentile-bootstrap confidence intervals, and paired
//! comparisons.

use rand::Rng;
use serde::Serialize;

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

/// What a paired comparison of A with B shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// The interval of A − B lies above 0: A beats B.
    Beats,
    /// The interval lies below 0: B beats A.
    Loses,
    /// The interval contains 0: not resolved.
    Unresolved,
}

/// A paired comparison of A with B over the same units (seeds): the mean of A − B with its
/// 95 % percentile-bootstrap interval, pairs resampled together.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PairedDiff {
    /// Mean of aᵢ − bᵢ, in the values' unit.
    pub mean: f64,
    /// 95 % bootstrap interval of that mean.
    pub ci95: [f64; 2],
    /// Pairs where A is strictly larger.
    pub wins: usize,
    /// Pairs compared.
    pub n: usize,
}

impl PairedDiff {
    /// [`Verdict::Beats`] or [`Verdict::Loses`] only where the interval excludes 0.
    pub fn verdict(&self) -> Verdict {
        if self.ci95[0] > 0.0 {
            Verdict::Beats
        } else if self.ci95[1] < 0.0 {
            Verdict::Loses
        } else {
            Verdict::Unresolved
        }
    }
}

/// Paired bootstrap of `a` against `b` (`a[i]` and `b[i]` measured on the same unit, e.g. a
/// seed): the percentile-bootstrap interval of the mean difference, resampling units, so
/// what the units share cancels. Pairs beyond the shorter slice are ignored.
pub fn paired_bootstrap_ci95(
    a: &[f64],
    b: &[f64],
    resamples: usize,
    rng: &mut impl Rng,
) -> PairedDiff {
    let diffs: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    PairedDiff {
        mean: mean(&diffs),
        ci95: bootstrap_ci95(&diffs, resamples, rng),
        wins: diffs.iter().filter(|&&d| d > 0.0).count(),
        n: diffs.len(),
    }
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

    #[test]
    fn bootstrap_takes_the_2_5_and_97_5_percent_points_of_the_resampled_means() {
        // Two values: the resampled means are 0, 5 or 10, so the interval is [0, 10].
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        assert_eq!(bootstrap_ci95(&[0.0, 10.0], 1000, &mut rng), [0.0, 10.0]);
        assert_eq!(bootstrap_ci95(&[], 10, &mut rng), [0.0, 0.0]);
        // 41 resamples: the sorted means' items round(0.025 · 40) = 1 and
        // round(0.975 · 40) = 39, drawn here from a copy of the stream.
        let v = [1.0, 2.0, 4.0, 8.0, 16.0];
        let mut copy = ChaCha8Rng::seed_from_u64(2);
        let mut means: Vec<f64> = (0..41)
            .map(|_| (0..5).map(|_| v[copy.random_range(0..5)]).sum::<f64>() / 5.0)
            .collect();
        means.sort_by(f64::total_cmp);
        assert_ne!(means[39], means[40]);
        let ci = bootstrap_ci95(&v, 41, &mut ChaCha8Rng::seed_from_u64(2));
        assert_eq!(ci, [means[1], means[39]]);
    }

    #[test]
    fn an_interval_touching_zero_is_not_resolved() {
        let diff = |lo: f64, hi: f64| PairedDiff {
            mean: (lo + hi) / 2.0,
            ci95: [lo, hi],
            wins: 0,
            n: 10,
        };
        assert_eq!(diff(0.5, 1.0).verdict(), Verdict::Beats);
        assert_eq!(diff(-1.0, -0.5).verdict(), Verdict::Loses);
        assert_eq!(diff(0.0, 1.0).verdict(), Verdict::Unresolved);
        assert_eq!(diff(-1.0, 0.0).verdict(), Verdict::Unresolved);
        assert_eq!(diff(-1.0, 1.0).verdict(), Verdict::Unresolved);
    }

    #[test]
    fn paired_bootstrap_matches_known_answers() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // A shifted copy: the difference is exactly 2.5 on every seed, so the paired interval
        // is [2.5, 2.5], although the unpaired intervals (spread 0..29) overlap widely.
        let b: Vec<f64> = (0..30).map(|i| f64::from(i * 7 % 30)).collect();
        let a: Vec<f64> = b.iter().map(|v| v + 2.5).collect();
        let d = paired_bootstrap_ci95(&a, &b, 2000, &mut rng);
        assert!((d.mean - 2.5).abs() < 1e-12 && (d.ci95[0] - 2.5).abs() < 1e-12);
        assert!((d.ci95[1] - 2.5).abs() < 1e-12);
        assert_eq!((d.wins, d.n, d.verdict()), (30, 30, Verdict::Beats));
        let [_, hi_b] = bootstrap_ci95(&b, 2000, &mut rng);
        let [lo_a, _] = bootstrap_ci95(&a, 2000, &mut rng);
        assert!(lo_a < hi_b, "unpaired intervals overlap: {lo_a} < {hi_b}");
        // Differences ±1 alternately, n = 400: mean 0, σ = 1, standard error 0.05, so the
        // interval is 0 ± 1.96 · 0.05 = ±0.098: unresolved.
        let zeros = vec![0.0; 400];
        let pm: Vec<f64> = (0..400)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let d = paired_bootstrap_ci95(&pm, &zeros, 4000, &mut rng);
        assert_eq!(d.mean, 0.0);
        assert!((d.ci95[0] + 0.098).abs() < 0.015 && (d.ci95[1] - 0.098).abs() < 0.015);
        assert_eq!((d.wins, d.verdict()), (200, Verdict::Unresolved));
        // Differences 0 or −2 (mean −1, σ = 1): interval −1 ± 0.098, B beats A.
        let shifted: Vec<f64> = pm.iter().map(|v| v - 1.0).collect();
        let d = paired_bootstrap_ci95(&shifted, &zeros, 4000, &mut rng);
        assert!((d.ci95[0] + 1.098).abs() < 0.015 && (d.ci95[1] + 0.902).abs() < 0.015);
        assert_eq!((d.wins, d.verdict()), (0, Verdict::Loses));
    }
}
