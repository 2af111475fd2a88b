//! Issue 3, test 7: the buoyancy engine surfaces an aMussel from 3 m, floats it with the cap
//! above the water, sinks it back to the seabed, and hovers within ±0.1 m.

mod common;

use lagoon_engine::World;
use lagoon_engine::rapier3d::math::Vector;
use lagoon_vessels::AmusselId;
use lagoon_vessels::buoyancy_engine::BuoyancyMode;
use lagoon_vessels::geometry::{AMUSSEL_BODY_HEIGHT_M, AMUSSEL_TAPE_TOP_Z_M};
use lagoon_vessels::{AmusselSpec, Fleet};

fn cap_top_z(world: &World, fleet: &Fleet) -> f32 {
    fleet.amussels()[0]
        .pose(world)
        .unwrap()
        .transform_point(Vector::new(0.0, 0.0, AMUSSEL_TAPE_TOP_Z_M))
        .z
}

#[test]
fn surfaces_floats_sinks_and_hovers() {
    let mut world = common::calm(3.0);
    let mut fleet = Fleet::spawn(
        &mut world,
        &[],
        &[AmusselSpec::new(
            AmusselId(0),
            (0.0, 0.0),
            BuoyancyMode::Sink,
        )],
        &[],
    )
    .unwrap();
    common::run(&mut world, &mut fleet, 5.0, |_, _| {});
    let bottom = |w: &World, f: &Fleet| {
        f.amussels()[0].pose(w).unwrap().translation.z - AMUSSEL_BODY_HEIGHT_M
    };
    assert!(
        (bottom(&world, &fleet) + 3.0).abs() < 0.02,
        "not on the seabed: bottom at {}",
        bottom(&world, &fleet)
    );

    fleet
        .set_amussel_mode(AmusselId(0), BuoyancyMode::Surface)
        .unwrap();
    let (mut t, mut surfaced_at) = (0.0f32, None);
    common::run(&mut world, &mut fleet, 120.0, |w, f| {
        t += w.dt_s();
        if surfaced_at.is_none() && f.amussels()[0].surfaced() {
            surfaced_at = Some(t);
        }
    });
    let cap = cap_top_z(&world, &fleet);
    println!("surfaced after {surfaced_at:?} s, cap top {cap} m above still water");
    assert!(surfaced_at.is_some(), "never surfaced");
    assert!((cap - 0.10).abs() < 0.02, "cap top at {cap} m");

    fleet
        .set_amussel_mode(AmusselId(0), BuoyancyMode::Sink)
        .unwrap();
    common::run(&mut world, &mut fleet, 120.0, |_, _| {});
    let b = bottom(&world, &fleet);
    let m = &fleet.amussels()[0];
    println!(
        "sunk: bottom at {b} m, piston {} m³, motor energy {} J",
        m.engine().piston_m3(),
        m.engine().motor_energy_j()
    );
    assert!(
        (b + 3.0).abs() < 0.02,
        "not back on the seabed: bottom at {b}"
    );
    assert!(m.engine().motor_energy_j() > 0.0);

    fleet
        .set_amussel_mode(AmusselId(0), BuoyancyMode::Hover { depth_m: 1.5 })
        .unwrap();
    common::run(&mut world, &mut fleet, 120.0, |_, _| {});
    let mut worst = 0.0f32;
    common::run(&mut world, &mut fleet, 60.0, |_, f| {
        worst = worst.max((f.amussels()[0].depth_m() - 1.5).abs())
    });
    println!("hover: worst depth error {worst} m over 60 s");
    assert!(worst < 0.1, "hover error {worst} m");
}

#[test]
fn floating_nodes_drift_with_the_current_and_sunk_ones_stay() {
    let mut world = common::world(
        3.0,
        (0.2, 0.0),
        (0.0, 0.0),
        lagoon_engine::waves::WaveSpec::Calm,
    );
    let amussels = [
        AmusselSpec::new(AmusselId(0), (0.0, 0.0), BuoyancyMode::Surface),
        AmusselSpec::new(AmusselId(1), (0.0, 5.0), BuoyancyMode::Sink),
    ];
    let mut fleet = Fleet::spawn(&mut world, &[], &amussels, &[]).unwrap();
    common::run(&mut world, &mut fleet, 30.0, |_, _| {});
    let floating = fleet.amussels()[0].pose(&world).unwrap().translation;
    let sunk = fleet.amussels()[1].pose(&world).unwrap().translation;
    println!("floating node at {floating:?}, sunk node at {sunk:?}");
    assert!(
        floating.x > 0.2 * 30.0 * 0.8,
        "floating node moved only {} m",
        floating.x
    );
    assert!(sunk.x.abs() < 0.05, "sunk node slid {} m", sunk.x);
}

/// aMussels meeting eddies (U(−a, a) per axis, drawn each second) wander like the planner's
/// drift, a per-axis walk of σ = a √(t / 3), while they float (0.84 m against 0.82 m
/// measured: the hull follows the water within a second); on the bed they stay. Over 16
/// axes the RMS itself scatters by ≈ 18 %.
#[test]
fn eddies_walk_floating_nodes_and_leave_sunk_ones() {
    let mut world = common::calm(3.0);
    let (a, t) = (0.1f32, 200.0f32);
    let amussels: Vec<AmusselSpec> = (0..10)
        .map(|i| {
            let mode = if i < 8 {
                BuoyancyMode::Surface
            } else {
                BuoyancyMode::Sink
            };
            let mut spec = AmusselSpec::new(AmusselId(i), (10.0 * i as f32, 0.0), mode);
            spec.eddy_m_s = a;
            spec
        })
        .collect();
    let mut fleet = Fleet::spawn(&mut world, &[], &amussels, &[]).unwrap();
    common::run(&mut world, &mut fleet, t, |_, _| {});
    let moved: Vec<[f32; 2]> = fleet
        .amussels()
        .iter()
        .zip(&amussels)
        .map(|(m, spec)| {
            let p = m.pose(&world).unwrap().translation;
            [p.x - spec.position_m.0, p.y - spec.position_m.1]
        })
        .collect();
    let rms = (moved[..8].iter().flatten().map(|d| d * d).sum::<f32>() / 16.0).sqrt();
    let walk = a * (t / 3.0).sqrt();
    println!(
        "rms {rms} m per axis against the walk's {walk} m; sunk {:?}",
        &moved[8..]
    );
    assert!(
        (0.6 * walk..1.4 * walk).contains(&rms),
        "rms {rms} m, walk {walk} m"
    );
    for d in &moved[8..] {
        assert!(d[0].hypot(d[1]) < 0.02, "a sunk node slid {d:?}");
    }
}
