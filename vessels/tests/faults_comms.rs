//! Faults (sensor dropout and noise, drifting aMussel), comms (Wi-Fi on the surface,
//! acoustic time slots underwater, range), the aMussel GPS in the fleet, and determinism.

mod common;

use lagoon_engine::waves::{Spectrum, WaveSpec};
use lagoon_vessels::buoyancy_engine::BuoyancyMode;
use lagoon_vessels::comms::Link;
use lagoon_vessels::primitives::Primitive;
use lagoon_vessels::scenario::{FaultKind, FaultSpec, Sensor};
use lagoon_vessels::{AmusselId, ApadId};
use lagoon_vessels::{AmusselSpec, ApadSpec, Fleet};

#[test]
fn gps_dropout_degrades_the_estimate_and_hold_recovers() {
    let mut world = common::world(5.0, (0.15, 0.0), (0.0, 0.0), WaveSpec::Calm);
    let faults = [
        FaultSpec {
            at_s: 10.0,
            kind: FaultKind::SensorDropout {
                apad: ApadId(0),
                sensor: Sensor::Gps,
                duration_s: 20.0,
            },
        },
        FaultSpec {
            at_s: 10.0,
            kind: FaultKind::SensorNoise {
                apad: ApadId(0),
                sensor: Sensor::Imu,
                scale: 3.0,
            },
        },
    ];
    let mut fleet = Fleet::spawn(
        &mut world,
        &[ApadSpec::new(ApadId(0), (0.0, 0.0))],
        &[],
        &faults,
    )
    .unwrap();
    fleet
        .command(
            ApadId(0),
            Primitive::Hold {
                target_m: [0.0, 0.0],
                heading_rad: 0.0,
            },
        )
        .unwrap();
    let (mut t, mut err_before, mut err_during, mut after) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
    common::run(&mut world, &mut fleet, 60.0, |w, f| {
        t += w.dt_s();
        let truth = common::apad_xy(w, f, ApadId(0));
        let est = f.apad(ApadId(0)).unwrap().estimate().position_m;
        let e = (truth[0] - est[0]).hypot(truth[1] - est[1]);
        if t < 10.0 {
            err_before = err_before.max(e);
        } else if t < 30.0 {
            err_during = err_during.max(e);
        } else if t > 50.0 {
            after = after.max(truth[0].hypot(truth[1]));
        }
    });
    println!(
        "estimate error before {err_before} m, during dropout {err_during} m; distance after {after} m"
    );
    assert!(
        err_during > 2.0 * err_before,
        "dropout did not show: {err_during} vs {err_before}"
    );
    assert!(after < 0.5, "did not recover the hold: {after} m");
}

#[test]
fn a_drifting_amussel_moves_away_at_its_drift_velocity() {
    let mut world = common::calm(3.0);
    let fault = FaultSpec {
        at_s: 5.0,
        kind: FaultKind::AmusselDrift {
            amussel: AmusselId(0),
            velocity_m_s: (0.05, 0.0),
        },
    };
    let mut fleet = Fleet::spawn(
        &mut world,
        &[],
        &[AmusselSpec::new(
            AmusselId(0),
            (0.0, 0.0),
            BuoyancyMode::Surface,
        )],
        &[fault],
    )
    .unwrap();
    common::run(&mut world, &mut fleet, 65.0, |_, _| {});
    let p = fleet.amussels()[0].pose(&world).unwrap().translation;
    println!("drifted to {p:?}");
    assert!((p.x - 3.0).abs() < 0.3 && p.y.abs() < 0.2, "{p:?}");
}

#[test]
fn reports_use_wifi_on_the_surface_acoustic_slots_underwater_and_respect_range() {
    let mut world = common::calm(3.0);
    let amussels = [
        AmusselSpec::new(AmusselId(0), (5.0, 0.0), BuoyancyMode::Surface),
        AmusselSpec::new(AmusselId(1), (6.0, 0.0), BuoyancyMode::Sink),
        AmusselSpec::new(AmusselId(2), (600.0, 0.0), BuoyancyMode::Sink),
    ];
    let mut fleet = Fleet::spawn(
        &mut world,
        &[ApadSpec::new(ApadId(7), (0.0, 0.0))],
        &amussels,
        &[],
    )
    .unwrap();
    common::run(&mut world, &mut fleet, 30.0, |_, _| {});
    let reports = fleet.take_reports();
    let of = |id: u32| reports.iter().filter(move |r| r.amussel == AmusselId(id));
    let wifi = of(0).filter(|r| r.link == Link::WiFi).count();
    let acoustic = of(1).filter(|r| r.link == Link::Acoustic).count();
    // 30 s: Wi-Fi every second; acoustic once per 3 × 2 s cycle.
    assert!((29..=31).contains(&wifi), "{wifi} Wi-Fi reports");
    assert_eq!(acoustic, 5);
    assert_eq!(of(2).count(), 0, "out of acoustic range but heard");
    assert!(of(0).all(|r| r.apad == ApadId(7) && r.surfaced && !r.charging_request));
    // The surfaced node's own GPS fix is still coarse after 30 s.
    let last = of(0).next_back().and_then(|r| r.position_m).unwrap();
    let err = (last[0] - 5.0).hypot(last[1]);
    assert!(err > 15.0, "GPS error only {err} m after 30 s");
    assert!(
        of(1).all(|r| r.position_m.is_none()),
        "a node that never surfaced has no fix"
    );
}

#[test]
fn the_same_seed_gives_bit_identical_runs() {
    let run = || {
        let waves = WaveSpec::Irregular {
            hs_m: 0.3,
            tp_s: 3.0,
            direction_deg: 10.0,
            spreading_s: 10.0,
            components: 32,
            spectrum: Spectrum::PiersonMoskowitz,
        };
        let mut world = common::world(4.0, (0.1, 0.1), (3.0, 2.0), waves);
        let amussels: Vec<AmusselSpec> = (0..6)
            .map(|k| {
                AmusselSpec::new(
                    AmusselId(k),
                    (3.0 * k as f32, 4.0),
                    if k % 2 == 0 {
                        BuoyancyMode::Surface
                    } else {
                        BuoyancyMode::Sink
                    },
                )
            })
            .collect();
        let mut fleet = Fleet::spawn(
            &mut world,
            &[ApadSpec::new(ApadId(0), (0.0, 0.0))],
            &amussels,
            &[],
        )
        .unwrap();
        fleet
            .command(
                ApadId(0),
                Primitive::GoTo {
                    target_m: [5.0, 2.0],
                    speed_m_s: 0.5,
                    victory_radius_m: 0.3,
                },
            )
            .unwrap();
        common::run(&mut world, &mut fleet, 5.0, |_, _| {});
        world
            .physics()
            .bodies
            .iter()
            .flat_map(|(_, b)| {
                let p = b.translation();
                [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
            })
            .collect::<Vec<u32>>()
    };
    assert_eq!(run(), run());
}
