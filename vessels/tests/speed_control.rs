//! Issue 3, test 2: the PI speed controller (eq. 2.3) settles a surge-speed step with no
//! steady-state error in a 0.2 m/s cross-current, from the noisy navigation estimate.

mod common;

use lagoon_engine::waves::WaveSpec;
use lagoon_vessels::primitives::Primitive;
use lagoon_vessels::{ApadSpec, Fleet};

#[test]
fn surge_step_settles_without_steady_state_error_in_cross_current() {
    // Heading east, current north: a pure cross-current.
    let mut world = common::world(5.0, (0.0, 0.2), (0.0, 0.0), WaveSpec::Calm);
    let mut fleet = Fleet::spawn(&mut world, &[ApadSpec::new(0, (0.0, 0.0))], &[], &[]).unwrap();
    fleet
        .command(
            0,
            Primitive::Velocity {
                nu: [0.5, 0.0, 0.0],
            },
        )
        .unwrap();
    let (mut t, mut sum, mut sway, mut n) = (0.0f32, [0.0f64; 3], 0.0f64, 0);
    let mut z = 0.0f32;
    common::run(&mut world, &mut fleet, 40.0, |w, f| {
        t += w.dt_s();
        let nu = f.apad(0).unwrap().true_nu(w).unwrap();
        if t > 30.0 {
            for k in 0..3 {
                sum[k] += f64::from(nu[k]);
            }
            sway = sway.max(f64::from(nu[1].abs()));
            n += 1;
        }
        z = f.apad(0).unwrap().pose(w).unwrap().translation.z;
    });
    let mean: Vec<f64> = sum.iter().map(|s| s / f64::from(n)).collect();
    println!("mean true [u v r] over 30..40 s: {mean:?}, max |v| {sway}, z {z}");
    assert!(
        (mean[0] - 0.5).abs() < 0.01,
        "surge speed {} for 0.5",
        mean[0]
    );
    assert!(mean[1].abs() < 0.01, "sway {} over ground", mean[1]);
    assert!(mean[2].abs() < 0.01, "yaw rate {}", mean[2]);
}

#[test]
fn through_water_reference_rides_the_current() {
    // Heading east, current north-east at 0.2 m/s: asked for 0.3 m/s surge through the
    // water, the hull makes good 0.3 m/s east plus the current over ground.
    let current = (0.12, 0.16);
    let mut world = common::world(5.0, current, (0.0, 0.0), WaveSpec::Calm);
    let mut fleet = Fleet::spawn(&mut world, &[ApadSpec::new(0, (0.0, 0.0))], &[], &[]).unwrap();
    fleet
        .command(
            0,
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
            let nu = f.apad(0).unwrap().true_nu(w).unwrap();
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
