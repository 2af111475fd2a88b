//! Issue 3, test 6: the aMussel battery model (eqs. 2.4, 2.5) and its time scale θ, stepped
//! at 1 Hz as in the thesis, and through the fleet.

mod common;

use lagoon_vessels::battery::{
    AmusselBatteries, AmusselBatterySpec, CellUse, ChargeProfile, DischargeProfile,
};
use lagoon_vessels::buoyancy_engine::BuoyancyMode;
use lagoon_vessels::{AmusselId, ApadId};
use lagoon_vessels::{AmusselSpec, Fleet};

/// Levels after each 1 s step at time scale `theta`, until the level stops changing.
fn curve(theta: f32, start: f32, step: impl Fn(f32, f32) -> f32) -> Vec<f32> {
    let dt_min = theta / 60.0;
    let mut u = start;
    let mut out = vec![u];
    loop {
        let next = step(u, dt_min);
        out.push(next);
        if next == u || !(0.0..=1.0).contains(&next) || next == 0.0 || next == 1.0 {
            return out;
        }
        u = next;
    }
}

#[test]
fn full_discharge_takes_959_minutes_and_full_charge_484() {
    let discharge = curve(1.0, 1.0, |u, dt| DischargeProfile::Eq24.step(u, dt));
    let minutes = (discharge.len() - 1) as f32 / 60.0;
    println!("discharge {minutes} min");
    assert!(
        (minutes - 959.0).abs() <= 5.0,
        "discharge took {minutes} min"
    );
    let charge = curve(1.0, 0.0, |u, dt| ChargeProfile::Eq25.step(u, dt));
    let minutes = (charge.len() - 1) as f32 / 60.0;
    println!("charge {minutes} min");
    assert!((minutes - 484.0).abs() <= 5.0, "charge took {minutes} min");
}

#[test]
fn time_scale_thirty_gives_the_same_curve_in_a_thirtieth_of_the_steps() {
    for step in [
        |u: f32, dt: f32| DischargeProfile::Eq24.step(u, dt),
        |u: f32, dt: f32| 1.0 - ChargeProfile::Eq25.step(1.0 - u, dt),
    ] {
        let slow = curve(1.0, 1.0, step);
        let fast = curve(30.0, 1.0, step);
        let ratio = (slow.len() - 1) as f32 / (fast.len() - 1) as f32;
        assert!((ratio - 30.0).abs() < 0.1, "step ratio {ratio}");
        for (k, u) in fast.iter().enumerate().take(fast.len() - 1) {
            let reference = slow[(30 * k).min(slow.len() - 1)];
            assert!((u - reference).abs() < 2e-3, "step {k}: {u} vs {reference}");
        }
    }
}

#[test]
fn fleet_discharges_a_free_node_at_the_scaled_rate() {
    let mut world = common::calm(3.0);
    let mut spec = AmusselSpec::new(AmusselId(0), (0.0, 0.0), BuoyancyMode::Sink);
    spec.batteries = AmusselBatterySpec {
        time_scale: 30.0,
        ..Default::default()
    };
    let mut fleet = Fleet::spawn(&mut world, &[], &[spec], &[]).unwrap();
    common::run(&mut world, &mut fleet, 60.0, |_, _| {});
    // 60 s at θ = 30 is 30 model minutes of eq. (2.4).
    let mut reference = AmusselBatteries::new(AmusselBatterySpec::default());
    reference.step(30.0, CellUse::Discharging);
    let m = &fleet.amussels()[0];
    assert!(
        (m.batteries().primary - reference.primary).abs() < 1e-4,
        "{} vs {}",
        m.batteries().primary,
        reference.primary
    );
    assert!(m.active() && !m.charging());
}

#[test]
fn apad_pack_runs_from_16_to_10_5_volts_and_an_empty_pack_stops_the_thrusters() {
    use lagoon_vessels::ApadSpec;
    use lagoon_vessels::primitives::Primitive;
    let mut world = common::calm(3.0);
    let mut spec = ApadSpec::new(ApadId(0), (0.0, 0.0));
    assert_eq!(
        lagoon_vessels::battery::ApadBattery::new(spec.battery).voltage_v(),
        16.0
    );
    spec.battery.capacity_wh = 1.0; // 3600 J: some 20 s of computer, Kinect and thrusters.
    let mut fleet = Fleet::spawn(&mut world, &[spec], &[], &[]).unwrap();
    fleet
        .command(
            ApadId(0),
            Primitive::Velocity {
                nu: [0.5, 0.0, 0.0],
            },
        )
        .unwrap();
    common::run(&mut world, &mut fleet, 1.0, |_, _| {});
    let a = fleet.apad(ApadId(0)).unwrap();
    assert!(a.thrust_n().iter().any(|f| f.abs() > 1.0) && a.battery().voltage_v() < 16.0);
    common::run(&mut world, &mut fleet, 60.0, |_, _| {});
    let a = fleet.apad(ApadId(0)).unwrap();
    let log = a.battery().log();
    println!(
        "empty pack: {} V, thrust {:?}, log {log:?}",
        a.battery().voltage_v(),
        a.thrust_n()
    );
    assert!(a.battery().empty() && a.battery().voltage_v() == 10.5);
    assert!(
        a.thrust_n().iter().all(|f| f.abs() < 0.05),
        "{:?}",
        a.thrust_n()
    );
    assert!(log.thrusters_j > 0.0 && log.computer_j > 0.0);
    // Nothing is drawn once empty: the log adds up to the capacity (within one step's draw).
    assert!(
        (log.total_j() - 3600.0).abs() < 10.0,
        "logged {} J from a 3600 J pack",
        log.total_j()
    );
}

/// A plugged-in aPad's pack fills by the charger's power less its own loads, only while its
/// hull is within the charger's reach; unplugged, it drains again.
#[test]
fn a_shore_charger_charges_only_within_its_reach() {
    use lagoon_vessels::battery::ChargerSpec;
    let mut world = common::calm(3.0);
    let id = ApadId(0);
    let mut spec = lagoon_vessels::ApadSpec::new(id, (0.0, 0.0));
    spec.battery.charge = 0.5;
    let mut fleet = Fleet::spawn(&mut world, &[spec], &[], &[]).unwrap();
    let charge = |f: &Fleet| f.apad(id).unwrap().battery().charge();
    let received = |f: &Fleet| f.apad(id).unwrap().battery().received_j();
    let far = ChargerSpec {
        position_m: (10.0, 0.0),
        reach_m: 3.0,
        power_w: 500.0,
    };
    fleet.plug(&mut world, id, Some(far)).unwrap();
    let before = charge(&fleet);
    common::run(&mut world, &mut fleet, 10.0, |_, _| {});
    assert!(
        !fleet.apad(id).unwrap().on_charger(),
        "10 m off, out of reach"
    );
    assert_eq!(received(&fleet), 0.0);
    assert!(charge(&fleet) < before, "it drains");

    let near = ChargerSpec {
        position_m: (1.0, 0.0),
        ..far
    };
    fleet.plug(&mut world, id, Some(near)).unwrap();
    let before = charge(&fleet);
    common::run(&mut world, &mut fleet, 10.0, |_, _| {});
    assert!(fleet.apad(id).unwrap().on_charger());
    // 500 W for 10 s into 207 Wh, less the computer's and the Kinect's 32 W (within 2 %: the
    // state of charge is an f32, and each step adds only some ulps of it).
    let expected = (500.0 - 32.0) * 10.0 / (207.0 * 3600.0);
    let gained = charge(&fleet) - before;
    assert!(
        (gained / expected - 1.0).abs() < 0.02,
        "gained {gained}, expected {expected}"
    );
    assert!(
        (received(&fleet) - 5000.0).abs() < 1.0,
        "{} J",
        received(&fleet)
    );

    fleet.plug(&mut world, id, None).unwrap();
    let before = charge(&fleet);
    common::run(&mut world, &mut fleet, 10.0, |_, _| {});
    assert!(!fleet.apad(id).unwrap().on_charger());
    assert!(charge(&fleet) < before, "unplugged, it drains");
}

/// An aPad at the origin with its thrusters off, plugged into a 150 W charger with a 3 m
/// reach at `(charger_x_m, 0)`.
fn plugged_idle_apad(world: &mut lagoon_engine::World, charger_x_m: f32) -> (ApadId, Fleet) {
    let id = ApadId(0);
    let mut fleet = common::one_apad(world, (0.0, 0.0));
    fleet
        .command(id, lagoon_vessels::primitives::Primitive::Idle)
        .unwrap();
    let charger = lagoon_vessels::battery::ChargerSpec {
        position_m: (charger_x_m, 0.0),
        reach_m: 3.0,
        power_w: 150.0,
    };
    fleet.plug(world, id, Some(charger)).unwrap();
    (id, fleet)
}

/// Plugged in, the charger's mooring line holds an aPad whose thrusters are off within the
/// charger's reach in a 0.3 m/s current; unplugged, the current carries it away.
#[test]
fn the_charger_mooring_holds_an_idle_apad_in_reach() {
    let mut world = common::world(
        3.0,
        (0.3, 0.0),
        (0.0, 0.0),
        lagoon_engine::waves::WaveSpec::Calm,
    );
    let (id, mut fleet) = plugged_idle_apad(&mut world, 0.5);
    let mut farthest = 0.0f32;
    common::run(&mut world, &mut fleet, 120.0, |w, f| {
        let [x, y] = common::apad_xy(w, f, id);
        farthest = farthest.max((x - 0.5).hypot(y));
    });
    assert!(
        farthest <= 3.0,
        "moored, it drifted {farthest:.2} m from the charger"
    );
    assert!(farthest > 1.5, "the line went taut ({farthest:.2} m)");
    assert!(fleet.apad(id).unwrap().on_charger());
    fleet.plug(&mut world, id, None).unwrap();
    common::run(&mut world, &mut fleet, 120.0, |_, _| {});
    let [x, y] = common::apad_xy(&world, &fleet, id);
    assert!(
        (x - 0.5).hypot(y) > 6.0,
        "unmoored, it stays at ({x:.1}, {y:.1})"
    );
    assert!(!fleet.apad(id).unwrap().on_charger());
}

/// A hull that plugs in beyond the line's usual length but within the reach gets a line as
/// long as its distance: the line holds it there and does not pull it in.
#[test]
fn the_charger_line_does_not_pull_in_a_hull_plugged_in_near_the_reach() {
    let mut world = common::calm(3.0);
    // 2.8 m off a 3 m reach: the usual line is 0.8 × 3 = 2.4 m.
    let (id, mut fleet) = plugged_idle_apad(&mut world, 2.8);
    assert!(fleet.apad(id).unwrap().moored());
    let mut nearest = f32::INFINITY;
    common::run(&mut world, &mut fleet, 10.0, |w, f| {
        let [x, y] = common::apad_xy(w, f, id);
        nearest = nearest.min((x - 2.8).hypot(y));
    });
    assert!(
        nearest > 2.75,
        "the line pulled the hull in to {nearest:.2} m from the charger"
    );
    assert!(fleet.apad(id).unwrap().on_charger());
}
