//! The closed docking loop, headless: rendered frames → hue/CLAHE → tracker → docking
//! controller → vessels → physics.

use lagoon::closed_loop::{LoopParams, dock};
use lagoon::docking::{DockingParams, Phase};
use lagoon::scenario::Scenario;
use lagoon_camera::render::{KinectModel, Renderer};
use lagoon_camera::vision::{HueParams, TrackerParams};

fn calm_params() -> LoopParams {
    LoopParams {
        apad_id: 1,
        dock: 0,
        camera_period_s: 0.1,
        docking: DockingParams::calm(),
        tracker: TrackerParams::calm(),
        hue: HueParams::default(),
        noise_seed: 1,
    }
}

#[test]
fn with_no_amussel_the_controller_never_grasps() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/dock-calm.ron");
    let mut scenario = Scenario::load(&path).unwrap();
    scenario.amussels.clear();
    let mut sim = scenario.build(path.parent().unwrap(), "dock-calm").unwrap();
    let mut renderer = Renderer::new(KinectModel::default()).unwrap();
    let outcome = dock(&mut sim, &mut renderer, &calm_params(), 8.0).unwrap();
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
