//! Benchmarks of methods on shared start states (the `lagoon` protocol): every method runs
//! on the same seeds, each seed giving one start state; per seed the methods are ranked on
//! mission totals (§4.2.1), and across seeds means and 95 % bootstrap intervals summarise
//! indices and total scores. Each method's per-seed total score is compared with roulette's
//! by a paired bootstrap (seeds resampled together), since the scaling couples methods on a
//! seed. The thesis' own protocol is in [`crate::protocol`].

use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Serialize;

use crate::PlannerError;
use crate::indices::INDEX_COUNT;
use crate::mission::{Method, MissionResult, run_mission};
use crate::partition::{stream, streams};
use crate::ranking::{RankRow, rank};
use crate::scenario::PlannerScenario;
use crate::stats::{PairedDiff, bootstrap_ci95, mean, paired_bootstrap_ci95};

/// Bootstrap resamples for every interval.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// Maps `f` over `items` on `threads` worker threads; results keep the input order, so the
/// output does not depend on scheduling.
pub fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let mut tagged: Vec<(usize, R)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads.clamp(1, items.len().max(1)))
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(item) = items.get(i) else { break done };
                        done.push((i, f(item)));
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    tagged.sort_by_key(|(i, _)| *i);
    tagged.into_iter().map(|(_, r)| r).collect()
}

/// One method's summary over all seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MethodSummary {
    /// Method name.
    pub method: &'static str,
    /// The original-style row, from the index means over seeds.
    pub table: RankRow,
    /// Mean over seeds of the per-seed total score.
    pub total_score: f64,
    /// 95 % bootstrap interval of that mean.
    pub total_score_ci95: [f64; 2],
    /// Rank by `total_score` among all methods (1 = best).
    pub rank_by_total_score: usize,
    /// Mean of every index over seeds, in `INDEX_NAMES` order.
    pub indices_mean: [f64; INDEX_COUNT],
    /// 95 % bootstrap interval of every index mean.
    pub indices_ci95: [[f64; 2]; INDEX_COUNT],
    /// Mean number of active aMussels.
    pub active_mean: f64,
    /// Mean aPad distance over ground, m.
    pub movement_m: f64,
    /// Total score on every seed, in seed order.
    pub per_seed_totals: Vec<f64>,
    /// This method's per-seed total score minus roulette's, paired over seeds; `None` for
    /// roulette itself or when roulette was not run.
    pub vs_roulette: Option<PairedDiff>,
}

/// All missions of a benchmark and their summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Benchmark {
    /// Scenario name.
    pub scenario: String,
    /// Seeds run.
    pub seeds: Vec<u64>,
    /// Methods, in table order.
    pub methods: Vec<&'static str>,
    /// `runs[method][seed]`.
    #[serde(skip)]
    pub runs: Vec<Vec<MissionResult>>,
    /// Per-method summaries, in `methods` order.
    pub summary: Vec<MethodSummary>,
}

/// Runs every method of every scenario on `seeds`, over `threads` threads.
pub fn benchmark_all(
    scenarios: &[PlannerScenario],
    seeds: &[u64],
    threads: usize,
) -> Result<Vec<Benchmark>, PlannerError> {
    let mut jobs = Vec::new();
    for (si, s) in scenarios.iter().enumerate() {
        for m in Method::all(s) {
            jobs.extend(seeds.iter().map(|&seed| (si, m, seed)));
        }
    }
    let mut results = parallel_map(&jobs, threads, |&(si, m, seed)| {
        run_mission(&scenarios[si], m, seed)
    })
    .into_iter();
    scenarios
        .iter()
        .map(|s| {
            let methods = Method::all(s);
            let runs = per_method(&mut results, methods.len(), seeds.len())?;
            Ok(summarise(s.name.clone(), seeds.to_vec(), &methods, runs))
        })
        .collect()
}

/// Runs `methods` of one scenario on `seeds`, over `threads` threads.
pub fn benchmark(
    s: &PlannerScenario,
    methods: &[Method],
    seeds: &[u64],
    threads: usize,
) -> Result<Benchmark, PlannerError> {
    benchmark_with(s, methods, seeds, threads, |m, seed| {
        run_mission(s, m, seed)
    })
}

/// [`benchmark`] with each mission run by `run` (method, seed): any executor of the
/// planner's orders, e.g. the physical testbed; the same summary at every fidelity.
pub fn benchmark_with<E: Send>(
    s: &PlannerScenario,
    methods: &[Method],
    seeds: &[u64],
    threads: usize,
    run: impl Fn(Method, u64) -> Result<MissionResult, E> + Sync,
) -> Result<Benchmark, E> {
    let jobs: Vec<(Method, u64)> = methods
        .iter()
        .flat_map(|&m| seeds.iter().map(move |&seed| (m, seed)))
        .collect();
    let mut results = parallel_map(&jobs, threads, |&(m, seed)| run(m, seed)).into_iter();
    let runs = per_method(&mut results, methods.len(), seeds.len())?;
    Ok(summarise(s.name.clone(), seeds.to_vec(), methods, runs))
}

/// The next `methods × seeds` results of `results` (method-major, as the jobs were made),
/// one vector of `seeds` runs per method; the first error if any run failed.
fn per_method<T, E>(
    results: &mut impl Iterator<Item = Result<T, E>>,
    methods: usize,
    seeds: usize,
) -> Result<Vec<Vec<T>>, E> {
    (0..methods)
        .map(|_| results.by_ref().take(seeds).collect())
        .collect()
}

/// Summarises `runs[method][seed]`.
pub fn summarise(
    scenario: String,
    seeds: Vec<u64>,
    methods: &[Method],
    runs: Vec<Vec<MissionResult>>,
) -> Benchmark {
    let n = seeds.len();
    let per_seed_totals: Vec<Vec<f64>> = {
        let mut totals = vec![Vec::with_capacity(n); methods.len()];
        for k in 0..n {
            let means: Vec<[f64; INDEX_COUNT]> =
                runs.iter().map(|r| r[k].indices.to_array()).collect();
            for (m, row) in rank(&means).into_iter().enumerate() {
                totals[m].push(row.total_score);
            }
        }
        totals
    };
    let indices_of = |m: usize, j: usize| -> Vec<f64> {
        runs[m].iter().map(|r| r.indices.to_array()[j]).collect()
    };
    let means: Vec<[f64; INDEX_COUNT]> = (0..methods.len())
        .map(|m| std::array::from_fn(|j| mean(&indices_of(m, j))))
        .collect();
    let table = rank(&means);
    let mut rng = stream(0, streams::BOOTSTRAP);
    let totals: Vec<f64> = per_seed_totals.iter().map(|t| mean(t)).collect();
    // A stream of its own, so adding the paired intervals left the others unchanged.
    let mut paired_rng = stream(0, streams::PAIRED_BOOTSTRAP);
    let roulette = methods.iter().position(|&m| m == Method::Roulette);
    let vs_roulette: Vec<Option<PairedDiff>> = (0..methods.len())
        .map(|m| {
            let r = roulette.filter(|&r| r != m)?;
            Some(paired_bootstrap_ci95(
                &per_seed_totals[m],
                &per_seed_totals[r],
                BOOTSTRAP_RESAMPLES,
                &mut paired_rng,
            ))
        })
        .collect();
    let summary = methods
        .iter()
        .enumerate()
        .map(|(m, method)| MethodSummary {
            method: method.name(),
            table: table[m].clone(),
            total_score: totals[m],
            total_score_ci95: bootstrap_ci95(&per_seed_totals[m], BOOTSTRAP_RESAMPLES, &mut rng),
            rank_by_total_score: 1 + totals.iter().filter(|&&t| t > totals[m]).count(),
            indices_mean: means[m],
            indices_ci95: std::array::from_fn(|j| {
                bootstrap_ci95(&indices_of(m, j), BOOTSTRAP_RESAMPLES, &mut rng)
            }),
            active_mean: mean(&runs[m].iter().map(|r| r.active_mean).collect::<Vec<_>>()),
            movement_m: mean(
                &runs[m]
                    .iter()
                    .map(|r| r.indices.movement_m)
                    .collect::<Vec<_>>(),
            ),
            per_seed_totals: per_seed_totals[m].clone(),
            vs_roulette: vs_roulette[m],
        })
        .collect();
    Benchmark {
        scenario,
        seeds,
        methods: methods.iter().map(|m| m.name()).collect(),
        runs,
        summary,
    }
}

impl Benchmark {
    /// The benchmark re-scored over the methods named in `names` only (scaled scores depend
    /// on which methods are compared); unknown names are skipped.
    pub fn subset(&self, names: &[&str]) -> Benchmark {
        let keep: Vec<usize> = names
            .iter()
            .filter_map(|n| self.methods.iter().position(|m| m == n))
            .collect();
        let methods: Vec<Method> = keep
            .iter()
            .filter_map(|&i| Method::parse(self.methods[i]))
            .collect();
        let runs = keep.iter().map(|&i| self.runs[i].clone()).collect();
        summarise(self.scenario.clone(), self.seeds.clone(), &methods, runs)
    }

    /// The summary of `method`, if it was run.
    pub fn method(&self, method: &str) -> Option<&MethodSummary> {
        self.summary.iter().find(|s| s.method == method)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_map_keeps_order() {
        let v: Vec<u64> = (0..100).collect();
        assert_eq!(
            parallel_map(&v, 3, |x| x * 2),
            v.iter().map(|x| x * 2).collect::<Vec<_>>()
        );
    }
}
