//! The thesis protocol on a small scenario: one start state, v_ij as per-cycle means, and the
//! best of five replicates of each stochastic method by the documented rule.

use lagoon_planner::indices::INDEX_COUNT;
use lagoon_planner::mission::{Method, MissionResult, run_replicate, start_state};
use lagoon_planner::protocol::thesis_benchmark;
use lagoon_planner::ranking::rank;
use lagoon_planner::scenario::PlannerScenario;

/// Every index averaged over the cycles, computed here from the cycle records.
fn per_cycle(r: &MissionResult) -> [f64; INDEX_COUNT] {
    let mut sum = [0.0; INDEX_COUNT];
    for c in &r.cycles {
        for (s, v) in sum.iter_mut().zip(c.indices.to_array()) {
            *s += v;
        }
    }
    sum.map(|s| s / r.cycles.len() as f64)
}

#[test]
fn thesis_protocol_takes_the_best_of_five_by_the_rule_and_ranks_cycle_means() {
    let mut s = PlannerScenario::default();
    s.mission.mission_s = 30_000.0;
    s.world.amussels = 12;
    let seed = 4;
    let b = thesis_benchmark(&s, seed, 5, 2).unwrap();
    let names: Vec<&str> = b.methods.iter().map(|m| m.method).collect();
    assert_eq!(
        names,
        ["roulette", "random", "greedy", "cautious", "rescue", "rush"]
    );
    let start = start_state(&s, seed);
    let methods = Method::thesis(&s);
    let reference: Vec<[f64; INDEX_COUNT]> = methods[2..]
        .iter()
        .map(|&m| per_cycle(&run_replicate(&s, &start, m, seed, 0).unwrap()))
        .collect();
    let mut chosen = reference.clone();
    let mut picked_later = false;
    for (k, &m) in methods[..2].iter().enumerate() {
        // Each replicate's total score beside the four single heuristics.
        let runs: Vec<[f64; INDEX_COUNT]> = (0..5)
            .map(|r| per_cycle(&run_replicate(&s, &start, m, seed, r).unwrap()))
            .collect();
        let scores: Vec<f64> = runs
            .iter()
            .map(|v| {
                let mut rows = reference.clone();
                rows.push(*v);
                rank(&rows)[4].total_score
            })
            .collect();
        let best = (0..5).fold(0, |b, i| if scores[i] > scores[b] { i } else { b });
        let row = &b.methods[k];
        assert_eq!(row.replicate, best as u64, "{}: {scores:?}", row.method);
        assert_eq!(row.replicate_scores, scores);
        assert!(
            scores.iter().any(|&x| x != scores[0]),
            "{}: replicates should differ",
            row.method
        );
        picked_later |= best != 0;
        chosen.insert(k, runs[best]);
    }
    assert!(
        picked_later,
        "the case should not be decided by replicate 0"
    );
    // The table ranks the reported runs' per-cycle means.
    for (row, want) in b.methods.iter().zip(rank(&chosen)) {
        assert_eq!(row.table.ranks, want.ranks, "{}", row.method);
        assert!((row.table.total_score - want.total_score).abs() < 1e-9);
        assert_eq!(
            row.cycles,
            b.missions[b
                .methods
                .iter()
                .position(|m| m.method == row.method)
                .unwrap()]
            .cycles
            .len()
        );
    }
    // Deterministic methods are run once.
    assert!(b.methods[2..].iter().all(|m| m.replicate_scores.is_empty()));
}
