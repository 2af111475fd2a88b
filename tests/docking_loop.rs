//! The closed docking loop, headless: rendered frames → hue/CLAHE → tracker → docking
//! controller → vessels → physics.

use lagoon::closed_loop::{DockOutcome, LoopIo, LoopParams, dock};
use lagoon::docking::{ParameterSet, Phase};
use lagoon::scenario::Scenario;
use lagoon::simulation::Simulation;
use lagoon_camera::render::{KinectModel, Renderer};

fn calm_params() -> LoopParams {
    LoopParams::new(1, 0, ParameterSet::Calm, 1)
}

/// Runs one attempt with the hue thresholder alone and no observer.
fn run_dock(sim: &mut Simulation, params: &LoopParams, max_time_s: f64) -> DockOutcome {
    let mut renderer = Renderer::new(KinectModel::default()).unwrap();
    let io = LoopIo {
        renderer: &mut renderer,
        detector: None,
        observer: &mut (),
    };
    dock(sim, io, params, max_time_s).unwrap()
}

fn dock_calm() -> (Scenario, std::path::PathBuf) {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/dock-calm.ron");
    (Scenario::load(&path).unwrap(), path)
}

#[test]
fn calm_docking_succeeds_end_to_end_and_replays_identically() {
    let (scenario, path) = dock_calm();
    let run = || {
        let mut sim = scenario.build(path.parent().unwrap(), "dock-calm").unwrap();
        let outcome = run_dock(&mut sim, &calm_params(), 60.0);
        let dock0 = sim.fleet.apads()[0].docks()[0];
        (outcome, dock0.captured, dock0.coils_aligned)
    };
    let (outcome, captured, coils_aligned) = run();
    let phases: Vec<Phase> = outcome.timeline.iter().map(|c| c.phase).collect();
    assert!(outcome.success, "{phases:?}");
    assert_eq!(phases.first(), Some(&Phase::Pan));
    assert!(
        phases.contains(&Phase::Search)
            && phases.contains(&Phase::Approach)
            && phases.contains(&Phase::Grasp)
    );
    assert_eq!(
        captured,
        Some(0),
        "the dock's slot sensor and latched shutter hold aMussel 0"
    );
    assert!(
        coils_aligned,
        "captured with the receiver coils over the dock coils"
    );
    let (again, _, _) = run();
    assert_eq!(
        outcome, again,
        "one seed replays the same trial bit for bit"
    );
}

#[test]
fn with_no_amussel_the_controller_never_grasps() {
    let (mut scenario, path) = dock_calm();
    scenario.amussels.clear();
    let mut sim = scenario.build(path.parent().unwrap(), "dock-calm").unwrap();
    let outcome = run_dock(&mut sim, &calm_params(), 8.0);
    assert!(!outcome.success);
    assert!(
        matches!(outcome.final_phase, Phase::Search | Phase::Failed(_)),
        "{:?}",
        outcome.final_phase
    );
    assert!(
        outcome
            .timeline
            .iter()
            .all(|c| !matches!(c.phase, Phase::Grasp | Phase::Docked))
    );
    assert_eq!(outcome.frames, 80);
    // Searching turns the hull in place at r_ref,search.
    let turned = outcome.samples.last().unwrap().heading_rad - outcome.samples[0].heading_rad;
    assert!(
        turned.abs() > 1.0,
        "heading changed by {turned} rad in 8 s of search"
    );
}
