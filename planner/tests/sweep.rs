//! A sweep of one parameter: one row (and one table line) per value, in order, each from its
//! own modified scenario.

use lagoon_planner::protocol::Protocol;
use lagoon_planner::scenario::PlannerScenario;
use lagoon_planner::sweep::{Sweep, markdown, run_sweep};

#[test]
fn a_sweep_of_one_parameter_gives_one_row_per_value() {
    let mut s = PlannerScenario::default();
    s.mission.mission_s = 20_000.0;
    s.world.amussels = 12;
    let sweep: Sweep = "amussels=6,12,18".parse().unwrap();
    for protocol in [Protocol::Lagoon, Protocol::Thesis] {
        let rows = run_sweep(&s, &sweep, protocol, &[0, 1, 2], 5, 2).unwrap();
        let values: Vec<f64> = rows.iter().map(|r| r.value).collect();
        assert_eq!(values, vec![6.0, 12.0, 18.0]);
        assert!(
            rows.iter()
                .all(|r| r.methods.len() == 6 && r.total_scores.len() == 6)
        );
        assert!(rows.iter().all(|r| (1..=6).contains(&r.roulette_rank)));
        // Each row comes from its own scenario: the scores differ between values.
        assert_ne!(rows[0].total_scores, rows[2].total_scores);
        assert_eq!(
            rows.iter().all(|r| r.roulette_vs_best_other.is_some()),
            protocol == Protocol::Lagoon
        );
        let table = markdown(sweep.param, &rows);
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines.len(), 2 + 3, "{table}");
        for (line, v) in lines[2..].iter().zip(["6", "12", "18"]) {
            assert!(line.starts_with(&format!("| {v} |")), "{line}");
        }
    }
    // With 6 aMussels and 4 docks the aPad must wait for the pool; the row says so.
    let rows = run_sweep(
        &s,
        &"amussels=6".parse().unwrap(),
        Protocol::Lagoon,
        &[0],
        1,
        1,
    )
    .unwrap();
    assert!(rows[0].idle_wait_share > 0.0, "{:?}", rows[0]);
}

/// The Venice files' regime (5 aMussels, 30 s docking, roulette's w_max 3) was chosen on the
/// tuning seeds 1000..1029 because there the model shows the thesis' signature in all four
/// scenarios: the aPad waits for the pool, and Rush and Cautious are each best on some index.
/// If a model change moves the regime, this fails and the defaults must be chosen again
/// (BENCHMARKS.md, "The regime").
#[test]
fn the_venice_defaults_show_the_thesis_signature_on_the_tuning_seeds() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios");
    let tuning: Vec<u64> = (1000..1030).collect();
    for name in [
        "venice-baseline",
        "venice-thruster-failure-third",
        "venice-thruster-failure-half",
        "venice-outlier",
    ] {
        let s = PlannerScenario::load(dir.join(format!("{name}.ron"))).unwrap();
        let same = format!("dock_s={}", s.fleet.dock_s).parse().unwrap();
        let rows = run_sweep(&s, &same, Protocol::Lagoon, &tuning, 1, 2).unwrap();
        assert!(rows[0].thesis_signature, "{name}: {:?}", rows[0]);
    }
}
