//! Benchmark protocols. `lagoon` ([`crate::benchmark`]): many start states, methods ranked per
//! seed on mission totals, paired intervals across seeds. `thesis` (§4.2.1, §4.3): the
//! original's protocol, here:
//!
//! * **One start state.** "All runs of the same experiment case have the same starting
//!   conditions": one seed's aMussel positions and batteries, and the zones from it.
//! * **v_ij as per-cycle means.** "The mean value of the scores heuristic h_i achieved in
//!   performance index e_j throughout the length of the experiment": each index averaged over
//!   the charging cycles ([`crate::mission::MissionResult::cycle_means`]), then ranked and
//!   scored (eq. 4.2, total of the scaled means eq. 4.3) by [`crate::ranking::rank`].
//! * **Best of five.** The single heuristics are deterministic and run once; every stochastic
//!   method (roulette, random selection, and the Random heuristic where it is in the pool)
//!   runs as replicates 0..5 of the start state (other selector and heuristic streams,
//!   [`crate::mission::run_replicate`]). The rule for "best" (the thesis
//!   does not state one): the replicate whose total score is highest when it is ranked
//!   beside the deterministic methods alone — each stochastic method's choice independent of
//!   the others' — ties to the earliest replicate. Without deterministic methods each
//!   replicate is ranked alone (every replicate ties and the first is taken).

use serde::Serialize;

use crate::PlannerError;
use crate::benchmark::parallel_map;
use crate::indices::{INDEX_COUNT, Indices};
use crate::mission::{Method, MissionResult, run_replicate, start_state};
use crate::ranking::{RankRow, rank};
use crate::scenario::PlannerScenario;

/// Runs per stochastic method in the thesis protocol ("best of five").
pub const THESIS_RUNS: usize = 5;

/// A benchmark protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Protocol {
    /// One start state, per-cycle means, best of five for stochastic methods.
    Thesis,
    /// Many start states, per-seed ranking of mission totals, paired bootstrap intervals.
    Lagoon,
}

impl Protocol {
    /// Name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Protocol::Thesis => "thesis",
            Protocol::Lagoon => "lagoon",
        }
    }

    /// The protocol called `name`.
    pub fn parse(name: &str) -> Option<Protocol> {
        [Protocol::Thesis, Protocol::Lagoon]
            .into_iter()
            .find(|p| p.name() == name)
    }
}

/// The thesis' v_ij: every index of each method averaged over its cycles (`cycles[method]`),
/// then ranked and scored.
pub fn rank_cycle_means(cycles: &[Vec<Indices>]) -> Vec<RankRow> {
    let means: Vec<[f64; INDEX_COUNT]> = cycles
        .iter()
        .map(|c| Indices::mean(c.iter().copied()).to_array())
        .collect();
    rank(&means)
}

/// The best-of-N rule: the index of the candidate (v_ij per candidate run) whose total score
/// is highest when ranked beside `reference` (the deterministic methods' v_ij) alone, ties to
/// the lowest index; with every candidate's score.
pub fn best_of(
    candidates: &[[f64; INDEX_COUNT]],
    reference: &[[f64; INDEX_COUNT]],
) -> (usize, Vec<f64>) {
    let scores: Vec<f64> = candidates
        .iter()
        .map(|c| {
            let mut rows = reference.to_vec();
            rows.push(*c);
            rank(&rows).last().map_or(0.0, |r| r.total_score)
        })
        .collect();
    let mut best = 0;
    for (i, s) in scores.iter().enumerate() {
        if *s > scores[best] {
            best = i;
        }
    }
    (best, scores)
}

/// One method under the thesis protocol.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ThesisMethod {
    /// Method name.
    pub method: &'static str,
    /// Replicate reported (0 for deterministic methods).
    pub replicate: u64,
    /// Total score of every replicate beside the deterministic methods (the best-of rule);
    /// empty for deterministic methods.
    pub replicate_scores: Vec<f64>,
    /// v_ij of the reported run: indices averaged over its cycles.
    pub cycle_means: Indices,
    /// Mission totals of the reported run (for comparison with the `lagoon` protocol).
    pub totals: Indices,
    /// Charging cycles of the reported run.
    pub cycles: usize,
    /// Its row of the table: ranks, differential ranks and total score (eq. 4.3) of the
    /// per-cycle means.
    pub table: RankRow,
}

/// A thesis-protocol benchmark of one scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ThesisBenchmark {
    /// Scenario name.
    pub scenario: String,
    /// Seed of the one start state (and of every stream of replicate 0).
    pub seed: u64,
    /// Runs per stochastic method.
    pub runs: usize,
    /// Per method, in [`Method::thesis`] order.
    pub methods: Vec<ThesisMethod>,
    /// The reported mission of every method, same order.
    #[serde(skip)]
    pub missions: Vec<MissionResult>,
}

impl ThesisBenchmark {
    /// The row of `method`, if it was run.
    pub fn method(&self, method: &str) -> Option<&ThesisMethod> {
        self.methods.iter().find(|m| m.method == method)
    }

    /// Rank of `method` by total score among the methods (1 = best, ties share the best).
    pub fn rank_of(&self, method: &str) -> Option<usize> {
        let score = self.method(method)?.table.total_score;
        Some(
            1 + self
                .methods
                .iter()
                .filter(|m| m.table.total_score > score)
                .count(),
        )
    }
}

/// Runs the thesis protocol on `s`: the start state of `seed`, the thesis' methods, `runs`
/// (≥ 1; 0 is taken as 1) replicates of each stochastic one, over `threads` threads.
pub fn thesis_benchmark(
    s: &PlannerScenario,
    seed: u64,
    runs: usize,
    threads: usize,
) -> Result<ThesisBenchmark, PlannerError> {
    let start = start_state(s, seed);
    thesis_benchmark_with(s, seed, runs, threads, |method, replicate| {
        run_replicate(s, &start, method, seed, replicate)
    })
}

/// [`thesis_benchmark`] with each mission run by `run` (method, replicate) from the start
/// state of `seed`: any executor of the planner's orders, e.g. the physical testbed.
pub fn thesis_benchmark_with<E: Send>(
    s: &PlannerScenario,
    seed: u64,
    runs: usize,
    threads: usize,
    run: impl Fn(Method, u64) -> Result<MissionResult, E> + Sync,
) -> Result<ThesisBenchmark, E> {
    let runs = runs.max(1);
    let methods = Method::thesis(s);
    let jobs: Vec<(usize, u64)> = methods
        .iter()
        .enumerate()
        .flat_map(|(m, method)| {
            let n = if method.is_stochastic() { runs } else { 1 };
            (0..n as u64).map(move |r| (m, r))
        })
        .collect();
    let results = parallel_map(&jobs, threads, |&(m, r)| run(methods[m], r))
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;
    let mut per_method: Vec<Vec<MissionResult>> = vec![Vec::new(); methods.len()];
    for (&(m, _), r) in jobs.iter().zip(results) {
        per_method[m].push(r);
    }
    let values = |r: &MissionResult| r.cycle_means().to_array();
    let reference: Vec<[f64; INDEX_COUNT]> = methods
        .iter()
        .zip(&per_method)
        .filter(|(m, _)| !m.is_stochastic())
        .map(|(_, r)| values(&r[0]))
        .collect();
    let mut chosen = Vec::with_capacity(methods.len());
    for (method, mut reps) in methods.iter().zip(per_method) {
        let (pick, scores) = if method.is_stochastic() {
            let candidates: Vec<_> = reps.iter().map(values).collect();
            best_of(&candidates, &reference)
        } else {
            (0, Vec::new())
        };
        chosen.push((pick as u64, scores, reps.swap_remove(pick)));
    }
    let table = rank_cycle_means(
        &chosen
            .iter()
            .map(|(_, _, r)| r.cycles.iter().map(|c| c.indices).collect())
            .collect::<Vec<_>>(),
    );
    let rows = chosen
        .iter()
        .zip(table)
        .map(|((replicate, scores, r), table)| ThesisMethod {
            method: r.method,
            replicate: *replicate,
            replicate_scores: scores.clone(),
            cycle_means: r.cycle_means(),
            totals: r.indices,
            cycles: r.cycles.len(),
            table,
        })
        .collect();
    Ok(ThesisBenchmark {
        scenario: s.name.clone(),
        seed,
        runs,
        methods: rows,
        missions: chosen.into_iter().map(|(_, _, r)| r).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cycle(uptime_pct: f64, movement_s: f64, outlier_m: f64, imbalance_pct: f64) -> Indices {
        Indices {
            uptime_pct,
            movement_s,
            outlier_m,
            imbalance_pct,
            movement_m: 0.3 * movement_s,
        }
    }

    #[test]
    fn ranks_by_per_cycle_means_not_totals() {
        // [uptime ↑, movement ↓, outlier ↑, imbalance ↓] per cycle.
        let a = vec![cycle(50.0, 10.0, 20.0, 4.0), cycle(70.0, 30.0, 40.0, 2.0)];
        let b = vec![cycle(40.0, 30.0, 30.0, 3.0)];
        let c = vec![cycle(50.0, 15.0, 10.0, 6.0); 4];
        // Per-cycle means: A (60, 20, 30, 3), B (40, 30, 30, 3), C (50, 15, 10, 6). Movement
        // totals would rank B (30 s) A (40 s) C (60 s); the means rank C (15) A (20) B (30).
        let rows = rank_cycle_means(&[a, b, c]);
        assert_eq!(rows[0].ranks, [1.0, 2.0, 1.5, 1.5]);
        assert_eq!(rows[1].ranks, [3.0, 3.0, 1.5, 1.5]);
        assert_eq!(rows[2].ranks, [2.0, 1.0, 3.0, 3.0]);
        // Scaled: uptime A 100, C 50, B 0; movement on 1/v: C 100, A (1/20 − 1/30)/(1/15 −
        // 1/30) = 50, B 0; outlier A = B 100, C 0; imbalance on 1/v: A = B 100, C 0.
        let totals: Vec<f64> = rows.iter().map(|r| r.total_score).collect();
        for (got, want) in totals.iter().zip([350.0, 200.0, 150.0]) {
            assert!((got - want).abs() < 1e-9, "{totals:?}");
        }
        // Differential rank of B's movement: |30 − 15| / 15 = 100 %.
        assert!((rows[1].differential_pct[1] - 100.0).abs() < 1e-9);
    }

    #[test]
    fn best_of_takes_the_highest_score_beside_the_deterministic_methods() {
        let reference = [[60.0, 20.0, 30.0, 3.0], [50.0, 15.0, 10.0, 6.0]];
        // Candidate 1 equals the first reference row; candidate 2 is better on every index
        // (scaled 100 each: 400); candidate 0 is worst on every index (0); 3 ties with 2.
        let candidates = [
            [40.0, 30.0, 5.0, 9.0],
            [60.0, 20.0, 30.0, 3.0],
            [70.0, 10.0, 40.0, 1.0],
            [70.0, 10.0, 40.0, 1.0],
        ];
        let (best, scores) = best_of(&candidates, &reference);
        assert_eq!(best, 2);
        assert_eq!(scores[0], 0.0);
        assert_eq!(scores[2], 400.0);
        assert_eq!(scores[3], 400.0);
        // Candidate 1 beside the references: uptime 100 (it ties the best, 60); movement 0
        // (1/20 is the lowest of 1/20, 1/15, 1/20); outlier 100; imbalance 100.
        assert!((scores[1] - 300.0).abs() < 1e-9, "{scores:?}");
        assert_eq!(best_of(&candidates[..2], &[]).0, 0);
    }
}
