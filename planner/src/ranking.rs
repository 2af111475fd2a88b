//! Ranking and scoring of methods (thesis §4.2.1): rank per index (best = 1, ties share the
//! mean rank), differential percent rank (eq. 4.2), and total score (eq. 4.3): per index the
//! methods' means scaled to [0, 100] across methods — reciprocals where lower is better, as
//! the thesis passes "an inverse of the mean" — summed over the four indices (max 400).

use serde::Serialize;

use crate::indices::{HIGHER_IS_BETTER, INDEX_COUNT};

/// One method's line of the results table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RankRow {
    /// Rank per index, 1 = best.
    pub ranks: [f64; INDEX_COUNT],
    /// Differential percent rank per index (eq. 4.2), %.
    pub differential_pct: [f64; INDEX_COUNT],
    /// Median of the differential ranks, %.
    pub median_pct: f64,
    /// Smallest differential rank, %.
    pub min_pct: f64,
    /// Largest differential rank, %.
    pub max_pct: f64,
    /// Mean of the ranks.
    pub average_rank: f64,
    /// Scaled score per index, [0, 100].
    pub scaled: [f64; INDEX_COUNT],
    /// Sum of the scaled scores (eq. 4.3), [0, 400].
    pub total_score: f64,
}

/// Median of `values` (mean of the middle two for an even count); 0 when empty.
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// Scores methods from their mean index values (`means[method][index]`).
pub fn rank(means: &[[f64; INDEX_COUNT]]) -> Vec<RankRow> {
    let n = means.len();
    let mut rows: Vec<RankRow> = (0..n)
        .map(|_| RankRow {
            ranks: [0.0; INDEX_COUNT],
            differential_pct: [0.0; INDEX_COUNT],
            median_pct: 0.0,
            min_pct: 0.0,
            max_pct: 0.0,
            average_rank: 0.0,
            scaled: [0.0; INDEX_COUNT],
            total_score: 0.0,
        })
        .collect();
    for j in 0..INDEX_COUNT {
        let goodness = |v: f64| if HIGHER_IS_BETTER[j] { v } else { -v };
        let column: Vec<f64> = means.iter().map(|m| m[j]).collect();
        let best = column
            .iter()
            .copied()
            .max_by(|a, b| goodness(*a).total_cmp(&goodness(*b)))
            .unwrap_or(0.0);
        // Scores scaled on v, or on 1/v where lower is better (−v if some v ≤ 0).
        let transformed: Vec<f64> = column
            .iter()
            .map(|&v| {
                if HIGHER_IS_BETTER[j] {
                    v
                } else if column.iter().all(|&c| c > 0.0) {
                    1.0 / v
                } else {
                    -v
                }
            })
            .collect();
        let lo = transformed.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = transformed
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        for (i, row) in rows.iter_mut().enumerate() {
            let v = column[i];
            let better = column
                .iter()
                .filter(|&&o| goodness(o) > goodness(v))
                .count();
            let ties = column
                .iter()
                .filter(|&&o| goodness(o) == goodness(v))
                .count();
            row.ranks[j] = better as f64 + (ties as f64 + 1.0) / 2.0;
            row.differential_pct[j] = if v == best {
                0.0
            } else {
                100.0 * (v - best).abs() / best.abs().max(f64::MIN_POSITIVE)
            };
            row.scaled[j] = if hi > lo {
                100.0 * (transformed[i] - lo) / (hi - lo)
            } else {
                100.0
            };
        }
    }
    for row in &mut rows {
        row.median_pct = median(&row.differential_pct);
        row.min_pct = row
            .differential_pct
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        row.max_pct = row
            .differential_pct
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        row.average_rank = row.ranks.iter().sum::<f64>() / INDEX_COUNT as f64;
        row.total_score = row.scaled.iter().sum();
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_hand_computed_table() {
        // [uptime ↑, movement ↓, outlier ↑, imbalance ↓] for three methods A, B, C.
        let means = [
            [50.0, 100.0, 10.0, 4.0],
            [40.0, 200.0, 20.0, 2.0],
            [60.0, 400.0, 10.0, 8.0],
        ];
        let rows = rank(&means);
        // Ranks: uptime C A B; movement A B C; outlier B then A = C (2.5); imbalance B A C.
        assert_eq!(rows[0].ranks, [2.0, 1.0, 2.5, 2.0]);
        assert_eq!(rows[1].ranks, [3.0, 2.0, 1.0, 1.0]);
        assert_eq!(rows[2].ranks, [1.0, 3.0, 2.5, 3.0]);
        assert_eq!(rows[0].average_rank, 1.875);
        // d for A: |50−60|/60 = 16.67 %, 0, |10−20|/20 = 50 %, |4−2|/2 = 100 %.
        let d = rows[0].differential_pct;
        assert!((d[0] - 100.0 / 6.0).abs() < 1e-9 && d[1] == 0.0 && d[2] == 50.0 && d[3] == 100.0);
        assert!((rows[0].median_pct - (100.0 / 6.0 + 50.0) / 2.0).abs() < 1e-9);
        assert_eq!((rows[0].min_pct, rows[0].max_pct), (0.0, 100.0));
        // Scaled: uptime A 50; movement 1/v: A 100, B (1/200 − 1/400)/(1/100 − 1/400) = 33.33;
        // outlier A 0; imbalance 1/v: A (1/4 − 1/8)/(1/2 − 1/8) = 33.33.
        assert!((rows[0].total_score - (50.0 + 100.0 + 0.0 + 100.0 / 3.0)).abs() < 1e-9);
        assert!((rows[1].total_score - (0.0 + 100.0 / 3.0 + 100.0 + 100.0)).abs() < 1e-9);
        assert!((rows[2].total_score - (100.0 + 0.0 + 0.0 + 0.0)).abs() < 1e-9);
    }

    #[test]
    fn medians_of_odd_even_single_and_empty_lists() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[9.0, 1.0, 5.0, 7.0, 3.0]), 5.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[5.0]), 5.0);
        assert_eq!(median(&[]), 0.0);
    }

    #[test]
    fn a_zero_where_lower_is_better_scales_on_minus_v_and_equal_means_all_score_100() {
        // Movement (lower is better) 0, 50, 100: no reciprocal of 0, so scaled on −v.
        // Every other index equal across the methods: 100 each.
        let means = [
            [10.0, 0.0, 1.0, 2.0],
            [10.0, 50.0, 1.0, 2.0],
            [10.0, 100.0, 1.0, 2.0],
        ];
        let rows = rank(&means);
        let movement: Vec<f64> = rows.iter().map(|r| r.scaled[1]).collect();
        assert_eq!(movement, vec![100.0, 50.0, 0.0]);
        for row in &rows {
            assert_eq!([row.scaled[0], row.scaled[2], row.scaled[3]], [100.0; 3]);
            assert_eq!([row.ranks[0], row.ranks[2], row.ranks[3]], [2.0; 3]);
        }
        assert_eq!(rows[0].total_score, 400.0);
    }
}
