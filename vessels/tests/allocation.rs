//! Issue 3, test 1: allocation reproduces an unsaturated wrench, and a pure sway command
//! moves the physical hull sideways without turning.

mod common;

use lagoon_vessels::ApadId;
use lagoon_vessels::primitives::Primitive;

#[test]
fn produced_wrench_matches_an_unsaturated_command_within_one_percent() {
    let mut world = common::calm(5.0);
    let mut fleet = common::one_apad(&mut world, (0.0, 0.0));
    let tau = [18.0, -11.0, 4.0];
    fleet.command(ApadId(0), Primitive::Wrench { tau }).unwrap();
    common::run(&mut world, &mut fleet, 1.5, |_, _| {});
    let produced = fleet.apad(ApadId(0)).unwrap().thruster_wrench();
    for k in 0..3 {
        let rel = (produced[k] - tau[k]).abs() / tau[k].abs();
        assert!(rel < 0.01, "axis {k}: produced {produced:?} for {tau:?}");
    }
}

#[test]
fn pure_sway_moves_the_hull_sideways_without_turning() {
    let mut world = common::calm(5.0);
    let mut fleet = common::one_apad(&mut world, (0.0, 0.0));
    fleet
        .command(
            ApadId(0),
            Primitive::Wrench {
                tau: [0.0, 20.0, 0.0],
            },
        )
        .unwrap();
    let mut max_turn = 0.0f32;
    common::run(&mut world, &mut fleet, 12.0, |w, f| {
        max_turn = max_turn.max(common::apad_heading(w, f, ApadId(0)).abs())
    });
    let [x, y] = common::apad_xy(&world, &fleet, ApadId(0));
    // Heading 0: body y is world north.
    assert!(y > 2.0, "moved only {y} m sideways");
    assert!(x.abs() < 0.05 * y, "drifted {x} m along surge");
    assert!(
        max_turn < 1f32.to_radians(),
        "turned {} deg",
        max_turn.to_degrees()
    );
}
