//! Issue 3, test 2: the PI speed controller (eq. 2.3) settles a surge-speed step with no
//! steady-state error in a 0.2 m/s cross-current, from the noisy navigation estimate.

mod common;

use lagoon_engine::current::Tide;
use lagoon_engine::waves::WaveSpec;
use lagoon_vessels::ApadId;
use lagoon_vessels::FaultSpec;
use lagoon_vessels::faults::{FaultKind, Sensor};
use lagoon_vessels::primitives::Primitive;
use lagoon_vessels::speed_log::SpeedLogSpec;
use lagoon_vessels::{ApadSpec, Fleet};

#[test]
fn surge_step_settles_without_steady_state_error_in_cross_current() {
    // Heading east, current north: a pure cross-current.
    let mut world = common::world(5.0, (0.0, 0.2), (0.0, 0.0), WaveSpec::Calm);
    let mut fleet = common::one_apad(&mut world, (0.0, 0.0));
    fleet
        .command(
            ApadId(0),
            Primitive::Velocity {
                nu: [0.5, 0.0, 0.0],
            },
        )
        .unwrap();
    let (mut t, mut sum, mut sway, mut n) = (0.0f32, [0.0f64; 3], 0.0f64, 0);
    let (mut z_min, mut z_max) = (f32::INFINITY, f32::NEG_INFINITY);
    common::run(&mut world, &mut fleet, 40.0, |w, f| {
        t += w.dt_s();
        let nu = f.apad(ApadId(0)).unwrap().true_nu(w).unwrap();
        if t > 30.0 {
            for k in 0..3 {
                sum[k] += f64::from(nu[k]);
            }
            sway = sway.max(f64::from(nu[1].abs()));
            n += 1;
            let z = f.apad(ApadId(0)).unwrap().pose(w).unwrap().translation.z;
            z_min = z_min.min(z);
            z_max = z_max.max(z);
        }
    });
    let mean: Vec<f64> = sum.iter().map(|s| s / f64::from(n)).collect();
    println!("mean true [u v r] over 30..40 s: {mean:?}, max |v| {sway}, z {z_min}..{z_max}");
    assert!(
        (mean[0] - 0.5).abs() < 0.01,
        "surge speed {} for 0.5",
        mean[0]
    );
    assert!(mean[1].abs() < 0.01, "sway {} over ground", mean[1]);
    assert!(mean[2].abs() < 0.01, "yaw rate {}", mean[2]);
    assert!(sway < 0.05, "sway reached {sway} m/s once settled");
    assert!(
        z_max - z_min < 0.01,
        "the hull heaves {} m in calm water",
        z_max - z_min
    );
}

#[test]
fn through_water_reference_rides_the_current() {
    // Heading east, current north-east at 0.2 m/s: asked for 0.3 m/s surge through the
    // water, the hull makes good 0.3 m/s east plus the current over ground.
    let current = (0.12, 0.16);
    let mut world = common::world(5.0, current, (0.0, 0.0), WaveSpec::Calm);
    let mut fleet = common::one_apad(&mut world, (0.0, 0.0));
    fleet
        .command(
            ApadId(0),
            Primitive::VelocityThroughWater {
                nu: [0.3, 0.0, 0.0],
            },
        )
        .unwrap();
    let (mut t, mut sum, mut n) = (0.0f32, [0.0f64; 2], 0);
    common::run(&mut world, &mut fleet, 40.0, |w, f| {
        t += w.dt_s();
        if t > 30.0 {
            // Over ground, body frame; the heading stays east, so u is east and v north.
            let nu = f.apad(ApadId(0)).unwrap().true_nu(w).unwrap();
            sum[0] += f64::from(nu[0]);
            sum[1] += f64::from(nu[1]);
            n += 1;
        }
    });
    let mean = sum.map(|s| s / f64::from(n));
    println!("mean velocity over ground over 30..40 s: {mean:?}");
    assert!(
        (mean[0] - f64::from(0.3 + current.0)).abs() < 0.01,
        "east {}",
        mean[0]
    );
    assert!(
        (mean[1] - f64::from(current.1)).abs() < 0.01,
        "north {}",
        mean[1]
    );
}

/// A biased water-speed log biases the through-water speed by exactly its bias: it reads
/// 0.02 m/s too much surge, so the hull makes 0.02 m/s less than asked (the speed control
/// knows the water only through the log).
#[test]
fn a_biased_speed_log_shifts_the_through_water_speed_by_its_bias() {
    let current = (0.12, 0.16);
    let mut world = common::world(5.0, current, (0.0, 0.0), WaveSpec::Calm);
    let spec = ApadSpec {
        speed_log: SpeedLogSpec {
            bias_m_s: (0.02, 0.0),
            ..SpeedLogSpec::default()
        },
        ..ApadSpec::new(ApadId(0), (0.0, 0.0))
    };
    let mut fleet = Fleet::spawn(&mut world, &[spec], &[], &[]).unwrap();
    fleet
        .command(
            ApadId(0),
            Primitive::VelocityThroughWater {
                nu: [0.3, 0.0, 0.0],
            },
        )
        .unwrap();
    let (mut t, mut east, mut n) = (0.0f32, 0.0f64, 0);
    common::run(&mut world, &mut fleet, 40.0, |w, f| {
        t += w.dt_s();
        if t > 30.0 {
            east += f64::from(f.apad(ApadId(0)).unwrap().true_nu(w).unwrap()[0]);
            n += 1;
        }
    });
    let east = east / f64::from(n);
    let expected = f64::from(0.3 - 0.02 + current.0);
    assert!(
        (east - expected).abs() < 0.008,
        "east {east} for {expected}"
    );
}

/// The speed control knows the current only through its water-speed log: with the log
/// failed, a tidal current that slackens from 0.25 m/s to nothing goes unnoticed. Asked to
/// drift with the water (zero speed through it), the hull keeps making good the current it
/// last estimated; a controller reading the true current would slow down with the tide.
#[test]
fn with_the_speed_log_failed_a_changing_current_goes_unnoticed() {
    let mut config = common::config(5.0, (0.25, 0.0), (0.0, 0.0), WaveSpec::Calm);
    config.current.tide = Some(Tide {
        period_s: 120.0,
        phase_deg: 0.0,
    });
    let mut world = common::build(&config);
    let fault = FaultSpec {
        at_s: 10.0,
        kind: FaultKind::SensorDropout {
            apad: ApadId(0),
            sensor: Sensor::SpeedLog,
            duration_s: 40.0,
        },
    };
    let mut fleet = Fleet::spawn(
        &mut world,
        &[ApadSpec::new(ApadId(0), (0.0, 0.0))],
        &[],
        &[fault],
    )
    .unwrap();
    fleet
        .command(ApadId(0), Primitive::VelocityThroughWater { nu: [0.0; 3] })
        .unwrap();
    let mut t = 0.0f32;
    let (mut at_failure, mut late, mut n, mut recovered) = ([0.0f32; 2], 0.0f64, 0, [0.0f32; 2]);
    let true_current = |t: f32| 0.25 * (std::f32::consts::TAU * t / 120.0).cos();
    common::run(&mut world, &mut fleet, 80.0, |w, f| {
        t += w.dt_s();
        let apad = f.apad(ApadId(0)).unwrap();
        // Just after the failure: what the aPad last knew.
        if (t - 10.5).abs() < 0.005 {
            at_failure = apad.current_estimate_m_s();
        }
        if (25.0..30.0).contains(&t) {
            late += f64::from(apad.true_nu(w).unwrap()[0]);
            n += 1;
            assert_eq!(apad.current_estimate_m_s(), at_failure, "held at {t} s");
        }
        if (t - 80.0).abs() < 0.005 {
            recovered = apad.current_estimate_m_s();
        }
    });
    let late = late / f64::from(n);
    println!(
        "estimate at the failure {at_failure:?}; east over ground 25..30 s {late:.3} (true current {:.3} .. {:.3}); estimate after recovery {recovered:?} (true {:.3})",
        true_current(25.0),
        true_current(30.0),
        true_current(80.0)
    );
    assert!(
        (at_failure[0] - 0.25).abs() < 0.04,
        "estimate {at_failure:?} before the failure"
    );
    assert!(
        (late - f64::from(at_failure[0])).abs() < 0.03,
        "the hull makes good {late:.3} m/s, not the {:.3} it believes in",
        at_failure[0]
    );
    assert!(
        late - f64::from(true_current(25.0)) > 0.1,
        "the hull followed the true current ({late:.3} m/s)"
    );
    // Back from 50 s on, the estimate follows the tide again, a first-order lag of its
    // 5 s time constant behind it (the tide changes nearly linearly over that time).
    assert!(
        (recovered[0] - true_current(75.0)).abs() < 0.02,
        "after the log returns the estimate {recovered:?} follows the current again"
    );
}

/// Steps of the surge speed (0.3 m/s) and the yaw rate (0.3 rad/s) from rest in calm water:
/// the PI loop reaches 63 % within `t63_s` on the hull's added mass and inertia (A∞ from the
/// BEM: 60 kg in surge, 18 kg·m² in yaw). Yaw gains tuned for the hand-set inertia (6× less)
/// took 1.14 s and 12 s to settle the yaw rate. Surge keeps its gains (0.78 s here; doubling
/// them for the BEM's mass costs station keeping, `hold_in_the_benchmark_sea_...`).
#[test]
fn speed_steps_rise_as_fast_on_the_bem_added_mass() {
    for (axis, t63_s) in [(0, 0.85), (2, 0.6)] {
        let mut world = common::calm(3.0);
        let mut fleet = common::one_apad(&mut world, (0.0, 0.0));
        let mut nu = [0.0; 3];
        nu[axis] = 0.3;
        fleet
            .command(ApadId(0), Primitive::Velocity { nu })
            .unwrap();
        let (mut t, mut reached, mut late) = (0.0f32, None, 0.0f32);
        common::run(&mut world, &mut fleet, 6.0, |w, f| {
            t += w.dt_s();
            let v = f.apad(ApadId(0)).unwrap().true_nu(w).unwrap()[axis];
            if reached.is_none() && v >= 0.63 * 0.3 {
                reached = Some(t);
            }
            if t > 5.0 {
                late = late.max((v - 0.3).abs());
            }
        });
        let reached = reached.expect("never reached 63 %");
        assert!(
            reached <= t63_s,
            "axis {axis}: 63 % after {reached:.2} s (at most {t63_s} s)"
        );
        if axis == 2 {
            assert!(late < 0.03, "yaw rate still {late:.3} rad/s off after 5 s");
        }
    }
}
