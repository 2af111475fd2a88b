//! Mission-level tests: a hand-computed charging cycle, exact reproduction per seed, and
//! every planner scenario file in `assets/scenarios` parsing and validating.

use lagoon_planner::battery::{DISCHARGE_PER_MIN, minutes_to_charge_to};
use lagoon_planner::geometry::Point;
use lagoon_planner::heuristics::Heuristic;
use lagoon_planner::mission::{Method, StartState, run_from, run_mission};
use lagoon_planner::scenario::PlannerScenario;

/// θ = 60 (one simulated minute per second), one aPad at the origin at 1 m/s, five
/// aMussels on the x axis: four at 0.79 (in the pool) 3–12 m out, one full at 40 m.
fn hand_computed() -> (PlannerScenario, StartState) {
    let mut s = PlannerScenario::default();
    s.mission.mission_s = 200.0;
    s.mission.time_scale = 60.0;
    s.world.amussels = 5;
    s.fleet.apads = vec![Point::new(0.0, 0.0)];
    s.fleet.apad_speed_m_s = 1.0;
    let start = StartState {
        homes: [3.0, 6.0, 9.0, 12.0, 40.0]
            .map(|x| Point::new(x, 0.0))
            .to_vec(),
        batteries: vec![0.79, 0.79, 0.79, 0.79, 1.0],
    };
    (s, start)
}

#[test]
fn first_greedy_cycle_matches_a_hand_computation() {
    let (s, start) = hand_computed();
    let r = run_from(&s, &start, Method::Single(Heuristic::Greedy), 1).unwrap();
    let c = &r.cycles[0];
    // Four in the pool at t = 0; Greedy docks them at 3, 6, 9 and 12 s.
    assert_eq!(c.route, vec![1, 2, 3, 4]);
    assert_eq!(c.planned_s, 0.0);
    let docked: Vec<f64> = r
        .events
        .iter()
        .filter(|e| e.kind == "docked")
        .map(|e| e.t_s)
        .take(4)
        .collect();
    assert_eq!(docked, vec![3.0, 6.0, 9.0, 12.0]);
    // The last one docks at u = 0.79 − 12·rate and charges to 0.99 (eq. 2.5, top segment).
    let full = (0..4)
        .map(|k| {
            let t = 3.0 * (k + 1) as f64;
            t + minutes_to_charge_to(0.79 - t * DISCHARGE_PER_MIN, 0.99)
        })
        .fold(0.0, f64::max);
    assert!((full - (12.0 + (0.99 - (0.79 - 12.0 * DISCHARGE_PER_MIN)) / 0.002911)).abs() < 1e-9);
    // Greedy Redeploy from (12, 0): 4 at once, then 3, 2, 1, 3 s apart.
    let undocked: Vec<(u32, f64)> = r
        .events
        .iter()
        .filter(|e| e.kind == "undocked")
        .map(|e| (e.amussel, e.t_s))
        .take(4)
        .collect();
    let expected = [(4, full), (3, full + 3.0), (2, full + 6.0), (1, full + 9.0)];
    for ((id, t), (eid, et)) in undocked.iter().zip(expected) {
        assert_eq!(*id, eid);
        assert!((t - et).abs() < 1e-9, "{t} vs {et}");
    }
    assert!((c.end_s - (full + 9.0)).abs() < 1e-9);
    assert!((c.indices.movement_s - 21.0).abs() < 1e-9);
    assert!((c.indices.movement_m - 21.0).abs() < 1e-9);
    // Cycle uptime: aMussels 1–4 active until docked (3+6+9+12 s) and after redeploy
    // (9, 6, 3, 0 s before the cycle end); aMussel 5 throughout.
    let span = c.end_s;
    let active = 30.0 + 18.0 + span;
    assert!((c.indices.uptime_pct - 100.0 * active / (5.0 * span)).abs() < 1e-9);
}

#[test]
fn docking_times_and_surfacing_on_departure_match_a_hand_computation() {
    // The scenario above with 2 s docking, 1 s undocking, surfacing when the aPad departs.
    let (mut s, start) = hand_computed();
    s.fleet.dock_s = 2.0;
    s.fleet.undock_s = 1.0;
    s.mission.surface_on_departure = true;
    let r = run_from(&s, &start, Method::Single(Heuristic::Greedy), 1).unwrap();
    let c = &r.cycles[0];
    assert_eq!(c.route, vec![1, 2, 3, 4]);
    let times = |kind: &str| -> Vec<f64> {
        r.events
            .iter()
            .filter(|e| e.kind == kind)
            .map(|e| e.t_s)
            .take(4)
            .collect()
    };
    // aMussel k surfaces when the aPad leaves the previous one (3 s legs, 2 s docking).
    assert_eq!(times("surfaced"), vec![0.0, 5.0, 10.0, 15.0]);
    assert_eq!(times("docked"), vec![5.0, 10.0, 15.0, 20.0]);
    // Each discharges until docked, then charges to 0.99.
    let full = (1..=4)
        .map(|k| {
            let t = 5.0 * k as f64;
            t + minutes_to_charge_to(0.79 - t * DISCHARGE_PER_MIN, 0.99)
        })
        .fold(0.0, f64::max);
    // Redeploy from (12, 0): 4 at once, then 3, 2, 1, each 3 s of travel plus 1 s undocking.
    let undocked: Vec<(u32, f64)> = r
        .events
        .iter()
        .filter(|e| e.kind == "undocked")
        .map(|e| (e.amussel, e.t_s))
        .take(4)
        .collect();
    let expected = [
        (4, full),
        (3, full + 4.0),
        (2, full + 8.0),
        (1, full + 12.0),
    ];
    for ((id, t), (eid, et)) in undocked.iter().zip(expected) {
        assert_eq!(*id, eid);
        assert!((t - et).abs() < 1e-9, "{t} vs {et}");
    }
    assert!((c.end_s - (full + 13.0)).abs() < 1e-9);
    // Docking and undocking are not movement: 21 s and 21 m of travel, as without them.
    assert!((c.indices.movement_s - 21.0).abs() < 1e-9);
    assert!((c.indices.movement_m - 21.0).abs() < 1e-9);
    // Uptime: before surfacing 0 + 5 + 10 + 15 s; after undocking (1 s later) 0, 4, 8, 12 s
    // before the cycle end; aMussel 5 throughout.
    let span = c.end_s;
    let active = 30.0 + 24.0 + span;
    assert!((c.indices.uptime_pct - 100.0 * active / (5.0 * span)).abs() < 1e-9);
}

#[test]
fn one_seed_reproduces_a_mission_exactly() {
    let mut s = PlannerScenario::default();
    s.mission.mission_s = 30_000.0;
    for method in [Method::Roulette, Method::Bandit, Method::RandomSelection] {
        let a = run_mission(&s, method, 11).unwrap();
        let b = run_mission(&s, method, 11).unwrap();
        assert_eq!(a, b);
        let bits =
            |r: &lagoon_planner::mission::MissionResult| r.indices.to_array().map(f64::to_bits);
        assert_eq!(bits(&a), bits(&b));
        assert!(a.cycles.len() > 5);
        let c = run_mission(&s, method, 12).unwrap();
        assert_ne!(a.indices, c.indices);
    }
}

#[test]
fn several_apads_split_the_swarm_and_share_the_work() {
    let mut s = PlannerScenario::default();
    s.mission.mission_s = 20_000.0;
    s.world.amussels = 30;
    s.world.area = lagoon_planner::scenario::Area {
        min: Point::new(0.0, 0.0),
        max: Point::new(300.0, 100.0),
    };
    s.fleet.apads = vec![
        Point::new(0.0, 50.0),
        Point::new(150.0, 50.0),
        Point::new(300.0, 50.0),
    ];
    let r = run_mission(&s, Method::Roulette, 3).unwrap();
    let mut zones = r.partition.zone_of_apad.clone();
    zones.sort();
    assert_eq!(zones, vec![0, 1, 2]);
    for apad in 1..=3 {
        assert!(
            r.cycles.iter().any(|c| c.apad == apad),
            "aPad {apad} never cycled"
        );
    }
}

#[test]
fn every_planner_scenario_file_parses_and_validates() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/scenarios");
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let first = text
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && !l.starts_with("//"));
        if path.extension().is_some_and(|e| e == "ron")
            && first.is_some_and(|l| l.starts_with("PlannerScenario("))
        {
            let s = PlannerScenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
            names.push(s.name);
        }
    }
    names.sort();
    let expected = [
        "biograd-bay",
        "biograd-pool",
        "venice-baseline",
        "venice-outlier",
        "venice-thruster-failure-half",
        "venice-thruster-failure-third",
    ];
    assert_eq!(names, expected);
}
