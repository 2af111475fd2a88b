//! Issue 3, test 5: the dock mechanism captures aMussels pushed into the funnel within the
//! mechanical tolerance (±130 mm lateral, ±50 mm vertical) and not outside it (±200 mm),
//! holds a captured one while the aPad drives at full speed in waves, and lets it float free
//! after undocking. Capture is contact with prongs, plate and the latched shutter only.

mod common;

use lagoon_engine::World;
use lagoon_engine::rapier3d::math::Vector;
use lagoon_engine::waves::{Spectrum, WaveSpec};
use lagoon_vessels::buoyancy_engine::BuoyancyMode;
use lagoon_vessels::docks::ShutterCommand;
use lagoon_vessels::geometry::{AMUSSEL_FLOAT_WATERLINE_Z_M, AMUSSEL_TAPE_TOP_Z_M};
use lagoon_vessels::primitives::Primitive;
use lagoon_vessels::{AmusselId, ApadId};
use lagoon_vessels::{AmusselSpec, ApadSpec, Fleet};

/// Holds aMussel 0's height `dz_m` off its floating height with a stiff vertical spring
/// (a hand on the node), leaving it free horizontally.
fn hold_height(world: &mut World, fleet: &Fleet, dz_m: f32) {
    let m = &fleet.amussels()[0];
    let Some(b) = world.physics().bodies.get(m.handle()) else {
        return;
    };
    let target = -AMUSSEL_FLOAT_WATERLINE_Z_M + dz_m;
    let (z, vz, com) = (b.translation().z, b.linvel().z, b.center_of_mass());
    let f = Vector::new(0.0, 0.0, 3000.0 * (target - z) - 150.0 * vz);
    world.apply_force_at_point(m.handle(), f, com).unwrap();
}

/// What [`approach`] leaves behind.
struct Approach {
    world: World,
    fleet: Fleet,
    /// Whether dock 0 ended captured and latched.
    captured: bool,
    /// Physics steps (0.01 s) after which aMussel 0 was charging.
    charging_steps: usize,
}

/// Drives an aPad at 0.15 m/s into a floating aMussel offset `lateral_m` across dock 0 and
/// `vertical_m` in height; closes the shutter when the slot sensor fires.
fn approach(waves: WaveSpec, lateral_m: f32, vertical_m: f32) -> Approach {
    let mut world = common::world(4.0, (0.0, 0.0), (0.0, 0.0), waves);
    let mut mussel = AmusselSpec::new(AmusselId(0), (1.3, lateral_m), BuoyancyMode::Surface);
    mussel.batteries.primary = 0.5;
    let mut fleet = Fleet::spawn(
        &mut world,
        &[ApadSpec::new(ApadId(0), (0.0, 0.0))],
        &[mussel],
        &[],
    )
    .unwrap();
    let mut charging_steps = 0;
    // Let the node settle at its height first.
    for _ in 0..300 {
        if vertical_m != 0.0 {
            hold_height(&mut world, &fleet, vertical_m);
        }
        fleet.update(&mut world).unwrap();
        world.step();
        charging_steps += usize::from(fleet.amussels()[0].charging());
    }
    fleet
        .command(
            ApadId(0),
            Primitive::Velocity {
                nu: [0.15, 0.0, 0.0],
            },
        )
        .unwrap();
    let mut closing = false;
    for _ in 0..1200 {
        if vertical_m != 0.0 {
            hold_height(&mut world, &fleet, vertical_m);
        }
        fleet.update(&mut world).unwrap();
        world.step();
        charging_steps += usize::from(fleet.amussels()[0].charging());
        let dock = fleet.apad(ApadId(0)).unwrap().docks()[0];
        if !closing && dock.slot.is_some() {
            closing = true;
            fleet
                .set_shutter(ApadId(0), 0, ShutterCommand::Close)
                .unwrap();
        }
        if dock.latched {
            break;
        }
    }
    fleet
        .command(ApadId(0), Primitive::Velocity { nu: [0.0; 3] })
        .unwrap();
    common::run(&mut world, &mut fleet, 2.0, |_, f| {
        charging_steps += usize::from(f.amussels()[0].charging());
    });
    let dock = fleet.apad(ApadId(0)).unwrap().docks()[0];
    println!("lateral {lateral_m} vertical {vertical_m}: {dock:?}");
    Approach {
        world,
        fleet,
        captured: dock.latched && dock.captured == Some(0),
        charging_steps,
    }
}

/// aMussel 0's primary level had it only discharged since it spawned at `start`: the fleet
/// steps its cells once per simulated second, on the step ending within half a step of it.
fn discharged_only(world: &World, fleet: &Fleet, start: f32) -> f32 {
    let spec = fleet.amussels()[0].batteries().spec;
    let ticks = (world.time_s() + 0.5 * f64::from(world.dt_s())).floor() as u32;
    (0..ticks).fold(start, |u, _| spec.discharge.step(u, spec.time_scale / 60.0))
}

#[test]
fn captures_within_tolerance_and_not_beyond() {
    for (lateral, vertical) in [
        (0.0, 0.0),
        (0.13, 0.0),
        (-0.13, 0.0),
        (0.0, 0.05),
        (0.0, -0.05),
        (0.13, 0.05),
        (-0.13, -0.05),
    ] {
        let Approach {
            fleet, captured, ..
        } = approach(WaveSpec::Calm, lateral, vertical);
        assert!(
            captured,
            "not captured at lateral {lateral} m, vertical {vertical} m"
        );
        assert!(fleet.amussels()[0].docked() == Some((ApadId(0), 0)));
        assert!(
            fleet.amussels()[0].charging(),
            "coils not aligned at lateral {lateral} m, vertical {vertical} m"
        );
    }
    for lateral in [0.2, -0.2] {
        let Approach {
            world,
            fleet,
            captured,
            charging_steps,
        } = approach(WaveSpec::Calm, lateral, 0.0);
        assert!(!captured, "captured at lateral {lateral} m");
        assert!(fleet.apad(ApadId(0)).unwrap().docks()[0].slot.is_none());
        // Strict: not one step of charging, and the level is exactly the discharge-only one
        // (a cell that charged for a while and discharged afterwards would still be < 0.5).
        assert_eq!(
            charging_steps, 0,
            "charging without a capture at lateral {lateral} m"
        );
        let (primary, expected) = (
            fleet.amussels()[0].batteries().primary,
            discharged_only(&world, &fleet, 0.5),
        );
        assert_eq!(
            primary, expected,
            "charged without docking at lateral {lateral} m: primary {primary}, \
             discharge alone {expected}"
        );
    }
}

#[test]
fn captured_amussel_rides_at_full_speed_in_waves_and_floats_free_after_undocking() {
    let waves = WaveSpec::Irregular {
        hs_m: 0.2,
        tp_s: 2.5,
        direction_deg: 20.0,
        spreading_s: 10.0,
        components: 32,
        spectrum: Spectrum::Jonswap { gamma: 3.3 },
    };
    let Approach {
        mut world,
        mut fleet,
        captured,
        ..
    } = approach(waves, 0.05, 0.0);
    assert!(captured, "not captured in waves");
    let (mut lost, mut top_speed, mut misaligned) = (0usize, 0.0f32, 0usize);
    for nu in [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 0.8, 0.0],
        [0.0, -0.8, 0.3],
    ] {
        fleet
            .command(ApadId(0), Primitive::Velocity { nu })
            .unwrap();
        common::run(&mut world, &mut fleet, 6.0, |w, f| {
            let a = f.apad(ApadId(0)).unwrap();
            let v = a.true_nu(w).unwrap();
            top_speed = top_speed.max(v[0].hypot(v[1]));
            lost += usize::from(a.docks()[0].captured != Some(0));
            // The slot's mechanical lock keeps the neck on the coil seat in the seaway.
            misaligned += usize::from(!f.amussels()[0].charging());
        });
    }
    println!("top speed while carrying {top_speed} m/s, steps not captured {lost}");
    assert!(top_speed > 0.7, "never reached full speed: {top_speed} m/s");
    assert_eq!(lost, 0, "lost the aMussel for {lost} steps");
    assert_eq!(
        misaligned, 0,
        "coils out of alignment for {misaligned} steps"
    );
    // Undock: open the shutter, back away.
    fleet
        .set_shutter(ApadId(0), 0, ShutterCommand::Open)
        .unwrap();
    common::run(&mut world, &mut fleet, 1.5, |_, _| {});
    fleet
        .command(
            ApadId(0),
            Primitive::Velocity {
                nu: [-0.3, 0.0, 0.0],
            },
        )
        .unwrap();
    common::run(&mut world, &mut fleet, 6.0, |_, _| {});
    let apad = fleet.apad(ApadId(0)).unwrap().pose(&world).unwrap();
    let m = fleet.amussels()[0].pose(&world).unwrap();
    let gap = (m.translation - apad.translation).truncate().length();
    let cap_top = m
        .transform_point(Vector::new(0.0, 0.0, AMUSSEL_TAPE_TOP_Z_M))
        .z;
    println!("after undocking: {gap} m from the aPad centre, cap top at {cap_top} m");
    assert!(fleet.amussels()[0].docked().is_none() && !fleet.amussels()[0].charging());
    assert!(gap > 1.2, "still at the aPad: {gap} m");
    assert!(cap_top > 0.0, "not floating: cap top {cap_top} m");
}
