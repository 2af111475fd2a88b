//! Issue 3, tests 3 and 4: GoTo in a cross-current, Hold in current plus wind, and GoTo with
//! a failed thruster.

mod common;

use lagoon_engine::waves::WaveSpec;
use lagoon_vessels::ApadId;
use lagoon_vessels::primitives::{Primitive, PrimitiveStatus};
use lagoon_vessels::scenario::{FaultKind, FaultSpec};
use lagoon_vessels::{ApadSpec, Fleet};

const GOAL: [f32; 2] = [20.0, 0.0];
const RADIUS_M: f32 = 0.5;

/// Time (s) to reach GOAL from the origin in a 0.2 m/s cross-current, and the final distance.
fn go_to(faults: &[FaultSpec]) -> (Option<f32>, f32, Fleet) {
    let mut world = common::world(5.0, (0.0, 0.2), (0.0, 0.0), WaveSpec::Calm);
    let mut fleet = Fleet::spawn(
        &mut world,
        &[ApadSpec::new(ApadId(0), (0.0, 0.0))],
        &[],
        faults,
    )
    .unwrap();
    fleet
        .command(
            ApadId(0),
            Primitive::GoTo {
                target_m: GOAL,
                speed_m_s: 0.9,
                victory_radius_m: RADIUS_M,
            },
        )
        .unwrap();
    let (mut t, mut arrived) = (0.0f32, None);
    common::run(&mut world, &mut fleet, 150.0, |w, f| {
        t += w.dt_s();
        if arrived.is_none() && f.apad(ApadId(0)).unwrap().status() == PrimitiveStatus::Arrived {
            arrived = Some(t);
        }
    });
    let [x, y] = common::apad_xy(&world, &fleet, ApadId(0));
    (arrived, (x - GOAL[0]).hypot(y - GOAL[1]), fleet)
}

#[test]
fn go_to_reaches_a_goal_twenty_metres_away_in_cross_current() {
    let (arrived, dist, _) = go_to(&[]);
    println!("healthy: arrived at {arrived:?} s, final distance {dist} m");
    assert!(arrived.is_some(), "never arrived");
    assert!(dist < RADIUS_M, "ended {dist} m from the goal");
}

#[test]
fn go_to_with_a_dead_thruster_still_arrives_more_slowly() {
    let (healthy, _, _) = go_to(&[]);
    let fault = FaultSpec {
        at_s: 2.0,
        kind: FaultKind::ThrusterLoss {
            apad: ApadId(0),
            thruster: 1,
            effectiveness: 0.0,
        },
    };
    let (failed, dist, fleet) = go_to(&[fault]);
    println!("healthy {healthy:?} s, one thruster dead {failed:?} s, final distance {dist} m");
    assert_eq!(
        fleet.apad(ApadId(0)).unwrap().health(),
        [1.0, 0.0, 1.0, 1.0]
    );
    let (Some(h), Some(f)) = (healthy, failed) else {
        panic!("did not arrive: {healthy:?} {failed:?}")
    };
    assert!(dist < RADIUS_M, "ended {dist} m from the goal");
    assert!(f > h * 1.05, "not slower: {f} s vs {h} s");
}

#[test]
fn hold_stays_within_half_a_metre_for_a_minute_in_current_and_wind() {
    let mut world = common::world(5.0, (0.2, 0.1), (-4.0, 5.0), WaveSpec::Calm);
    let mut fleet = common::one_apad(&mut world, (3.0, -2.0));
    fleet
        .command(
            ApadId(0),
            Primitive::Hold {
                target_m: [3.0, -2.0],
                heading_rad: 0.0,
            },
        )
        .unwrap();
    let mut worst = 0.0f32;
    common::run(&mut world, &mut fleet, 60.0, |w, f| {
        let [x, y] = common::apad_xy(w, f, ApadId(0));
        worst = worst.max((x - 3.0).hypot(y + 2.0));
    });
    let log = *fleet.apad(ApadId(0)).unwrap().battery().log();
    println!("hold: worst distance {worst} m; energy {log:?}");
    assert!(worst < 0.5, "strayed {worst} m");
    assert!(
        log.thrusters_j > 0.0 && (log.computer_j - 20.0 * 60.0).abs() < 1.0 && log.kinect_j > 0.0
    );
    assert!(fleet.apad(ApadId(0)).unwrap().battery().charge() < 1.0);
}

#[test]
fn line_following_keeps_close_to_the_line_in_cross_current_and_arrives() {
    let mut world = common::world(5.0, (0.0, 0.2), (0.0, 0.0), WaveSpec::Calm);
    let mut fleet = common::one_apad(&mut world, (0.0, 0.0));
    let (from, to) = ([0.0f32, 0.0f32], [15.0f32, -5.0f32]);
    fleet
        .command(
            ApadId(0),
            Primitive::LineFollow {
                from_m: from,
                to_m: to,
                speed_m_s: 0.5,
                victory_radius_m: 0.5,
            },
        )
        .unwrap();
    let len = (to[0] - from[0]).hypot(to[1] - from[1]);
    let n = [-(to[1] - from[1]) / len, (to[0] - from[0]) / len];
    let (mut worst, mut arrived) = (0.0f32, false);
    common::run(&mut world, &mut fleet, 60.0, |w, f| {
        let [x, y] = common::apad_xy(w, f, ApadId(0));
        worst = worst.max((x * n[0] + y * n[1]).abs());
        arrived |= f.apad(ApadId(0)).unwrap().status() == PrimitiveStatus::Arrived;
    });
    println!("line following: worst cross-track error {worst} m, arrived {arrived}");
    assert!(arrived, "never arrived");
    assert!(worst < 0.3, "cross-track error {worst} m");
}

/// Loiters (or idles) 300 s at the spawn point in current and wind; the worst distance from
/// it (m), the thrusters' time (s) and how many returns the loiter made.
fn keep_station(primitive: Primitive) -> (f32, f64, usize) {
    let mut world = common::world(5.0, (0.05, 0.0), (0.0, 4.0), WaveSpec::Calm);
    let mut fleet = common::one_apad(&mut world, (3.0, -2.0));
    fleet.command(ApadId(0), primitive).unwrap();
    let (mut worst, mut returns, mut was) = (0.0f32, 0, PrimitiveStatus::Holding);
    common::run(&mut world, &mut fleet, 300.0, |w, f| {
        let [x, y] = common::apad_xy(w, f, ApadId(0));
        worst = worst.max((x - 3.0).hypot(y + 2.0));
        let now = f.apad(ApadId(0)).unwrap().status();
        returns += usize::from(was == PrimitiveStatus::Holding && now == PrimitiveStatus::Running);
        was = now;
    });
    (worst, fleet.apad(ApadId(0)).unwrap().moving_s(), returns)
}

#[test]
fn loiter_keeps_a_watch_circle_in_current_and_wind_at_a_fraction_of_the_thrust() {
    let radius_m = 2.0;
    let (idle_worst, idle_moving, _) = keep_station(Primitive::Idle);
    let (worst, moving, returns) = keep_station(Primitive::Loiter {
        target_m: [3.0, -2.0],
        radius_m,
        speed_m_s: 0.3,
    });
    println!(
        "idle: drifted {idle_worst} m; loiter: worst {worst} m, {returns} returns, thrusters {moving} s of 300"
    );
    assert!(
        idle_worst > 5.0 * radius_m,
        "idle drifted only {idle_worst} m"
    );
    assert_eq!(idle_moving, 0.0);
    // The drift outruns the estimate's lag only a little: within half a metre of the circle.
    assert!(worst < radius_m + 0.5, "strayed {worst} m");
    assert!(returns >= 3, "{returns} returns");
    assert!(
        moving > 0.0 && moving < 0.6 * 300.0,
        "thrusters {moving} s of 300"
    );
}

/// Station keeping in the benchmark sea (JONSWAP Hs 0.3 m, Tp 3 s, 0.2 m/s current, gusty
/// 5 m/s wind): five aPads holding for 40 s after a 10 s settle keep an RMS distance from
/// their hold points under 0.1 m. The surge and sway gains doubled with the BEM's added mass
/// chased the navigation filter's noise and raised it to 0.12 m (0.09 m with these).
#[test]
fn hold_in_the_benchmark_sea_keeps_within_a_decimetre_rms() {
    let (mut world, mut fleet) = lagoon_vessels::bench::swarm_scene(1).unwrap();
    let targets: Vec<[f32; 2]> = fleet
        .apads()
        .iter()
        .map(|a| match a.primitive() {
            Primitive::Hold { target_m, .. } => target_m,
            other => panic!("{other:?}"),
        })
        .collect();
    let (mut t, mut sum_sq, mut n) = (0.0f32, 0.0f64, 0u32);
    common::run(&mut world, &mut fleet, 50.0, |w, f| {
        t += w.dt_s();
        if t < 10.0 {
            return;
        }
        for (a, target) in f.apads().iter().zip(&targets) {
            let p = a.pose(w).unwrap().translation;
            sum_sq += f64::from((p.x - target[0]).hypot(p.y - target[1])).powi(2);
            n += 1;
        }
    });
    let rms = (sum_sq / f64::from(n)).sqrt();
    println!("hold RMS {rms:.4} m over {n} samples");
    assert!(rms < 0.1, "hold RMS {rms:.3} m");
}
