//! The live world seen by the renderer: the default scenario stepped with real physics,
//! turned into a `WorldSnapshot` by the adapter, rendered off-screen, labelled.

use lagoon::scenario::Scenario;
use lagoon_camera::render::capture::world_snapshot;
use lagoon_camera::render::snapshot::Environment;
use lagoon_camera::render::{KinectModel, Renderer, Sensor, label_frame};

#[test]
fn the_camera_sees_the_floating_amussel_ahead_and_not_the_sunk_one() {
    let scenario = Scenario::default_scenario().unwrap();
    let mut sim = scenario
        .build(std::path::Path::new("."), "default")
        .unwrap();
    sim.hold_station().unwrap();
    for _ in 0..200 {
        sim.step().unwrap();
    }
    let snapshot = world_snapshot(
        &sim.world,
        &sim.fleet,
        sim.fleet.apads()[0].id(),
        (&KinectModel::default(), Sensor::Rgb),
        Environment::default(),
        Vec::new(),
    )
    .unwrap();
    // The snapshot carries exactly the physics' sea.
    assert_eq!(
        snapshot.waves.components,
        sim.world.wavefield().components()
    );
    let mut renderer = Renderer::new(KinectModel::default()).unwrap();
    let frame = renderer.render(&snapshot, Sensor::Rgb, 1, true).unwrap();
    let labels = label_frame(&snapshot, &frame).unwrap();
    let floating = labels
        .caps
        .iter()
        .find(|c| c.mussel_id == 1)
        .expect("aMussel 1 is in view of dock 0");
    assert!(
        floating.visible && floating.bbox_px.is_some(),
        "{floating:?}"
    );
    let apad = sim.world.physics().bodies[sim.fleet.apads()[0].handle()].translation();
    let mussel = sim.world.physics().bodies[sim.fleet.amussels()[0].handle()].translation();
    let horizontal = (mussel.x - apad.x).hypot(mussel.y - apad.y);
    assert!(
        (floating.distance_m - horizontal).abs() < 0.6,
        "{} vs {horizontal}",
        floating.distance_m
    );
    assert!(
        labels.caps.iter().all(|c| c.mussel_id != 2 || !c.visible),
        "the sunk aMussel behind is not visible"
    );
}
