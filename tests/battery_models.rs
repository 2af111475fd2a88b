//! The aMussel battery is modelled twice, as the crates it serves need it: in f32 by
//! `lagoon_vessels::battery` (the physics fleet's 1 Hz ticks) and in f64 by
//! `lagoon_planner::battery` (the planner's discrete-event model and its closed forms). Both
//! implement SPEC eqs. 2.4/2.5; this test runs them through the same charge/discharge
//! scenario and holds them together.
//!
//! Tolerance: the constants agree to f32 rounding (relative 1e-7); the trajectories within
//! [`LEVEL_TOLERANCE`] of the normalised level `u` at every tick, which covers f32 rounding
//! accumulated over ~5 000 ticks and one tick at the other segment's rate where f32 and f64
//! cross a breakpoint of eq. 2.5 one tick apart (0.5 min · 0.0019 ≈ 1e-3 at most); the times
//! to full and to empty within one tick.

use lagoon_planner::battery as planner;
use lagoon_vessels::battery::{
    AmusselBatteries, AmusselBatterySpec, CHARGE_BREAKS, CHARGE_PER_MIN, CellUse, ChargeProfile,
    DISCHARGE_PER_MIN, DischargeProfile,
};

/// Largest accepted difference in the normalised level `u` between the two models.
const LEVEL_TOLERANCE: f64 = 1e-3;
/// Time scale θ of the thesis benchmarks: one 1 s tick is 0.5 model minutes.
const THETA: f32 = 30.0;

fn close(a: f32, b: f64) -> bool {
    (f64::from(a) - b).abs() <= 1e-7 * b.abs()
}

#[test]
fn constants_agree_to_f32_rounding() {
    assert!(close(DISCHARGE_PER_MIN, planner::DISCHARGE_PER_MIN));
    assert!(close(CHARGE_PER_MIN[0], planner::CHARGE_LOW_PER_MIN));
    assert!(close(CHARGE_PER_MIN[1], planner::CHARGE_MID_PER_MIN));
    assert!(close(CHARGE_PER_MIN[2], planner::CHARGE_HIGH_PER_MIN));
    assert!(close(CHARGE_BREAKS[0], planner::CHARGE_LOW_UNTIL));
    assert!(close(CHARGE_BREAKS[1], planner::CHARGE_MID_UNTIL));
}

/// What the cell does for how many 1 s ticks.
const SCENARIO: [(CellUse, u32); 6] = [
    (CellUse::Discharging, 1000), // 0.9 → ≈ 0.379
    (CellUse::Charging, 300),     // across the 0.5634 breakpoint
    (CellUse::Charging, 400),     // to full, clamped at 1
    (CellUse::Discharging, 2000), // to empty (≈ 1918 ticks), clamped at 0
    (CellUse::Charging, 1000),    // from empty across both breakpoints to full (≈ 969 ticks)
    (CellUse::Discharging, 300),
];

#[test]
fn the_fleet_and_planner_models_agree_over_a_charge_discharge_scenario() {
    // The fleet's cell as the fleet steps it: `step(θ / 60, use)` once per simulated second.
    let mut cell = AmusselBatteries::new(AmusselBatterySpec {
        primary: 0.9,
        time_scale: THETA,
        discharge: DischargeProfile::Eq24,
        primary_charge: ChargeProfile::Eq25,
        ..AmusselBatterySpec::default()
    });
    let dt_min = planner::simulated_minutes(1.0, f64::from(THETA));
    assert_eq!(dt_min, f64::from(THETA / 60.0));
    let mut u = 0.9f64;
    let (mut worst, mut tick) = (0.0f64, 0u32);
    // First tick at which each model reads full (u = 1) and empty (u = 0).
    let mut full = [None::<u32>; 2];
    let mut empty = [None::<u32>; 2];
    for (use_, ticks) in SCENARIO {
        for _ in 0..ticks {
            tick += 1;
            cell.step(THETA / 60.0, use_);
            u = match use_ {
                CellUse::Charging => planner::charge_step(u, dt_min),
                CellUse::Discharging => planner::discharge_step(u, dt_min),
            };
            let diff = (f64::from(cell.primary) - u).abs();
            worst = worst.max(diff);
            assert!(
                diff <= LEVEL_TOLERANCE,
                "tick {tick} ({use_:?}): fleet {}, planner {u}",
                cell.primary
            );
            for (k, level) in [f64::from(cell.primary), u].into_iter().enumerate() {
                if level >= 1.0 && full[k].is_none() {
                    full[k] = Some(tick);
                }
                if level <= 0.0 && empty[k].is_none() {
                    empty[k] = Some(tick);
                }
            }
        }
    }
    println!("largest level difference {worst:.2e}; full at ticks {full:?}, empty at {empty:?}");
    for (what, [a, b]) in [("full", full), ("empty", empty)] {
        let (a, b) = (a.expect(what), b.expect(what));
        assert!(
            a.abs_diff(b) <= 1,
            "{what}: fleet at tick {a}, planner at tick {b}"
        );
    }
}

/// The planner's closed forms (continuous limit of eq. 2.5, exact eq. 2.4) against the
/// fleet's stepped cell: minutes to full from empty and to empty from full.
#[test]
fn planner_closed_forms_match_the_stepped_fleet_cell() {
    let dt_min = THETA / 60.0;
    let ticks_until = |mut u: f32, use_: CellUse, done: fn(f32) -> bool| {
        let mut n = 0u32;
        while !done(u) {
            u = match use_ {
                CellUse::Charging => ChargeProfile::Eq25.step(u, dt_min),
                CellUse::Discharging => DischargeProfile::Eq24.step(u, dt_min),
            };
            n += 1;
        }
        f64::from(n) * f64::from(dt_min)
    };
    let to_full = ticks_until(0.0, CellUse::Charging, |u| u >= 1.0);
    let to_empty = ticks_until(1.0, CellUse::Discharging, |u| u <= 0.0);
    println!(
        "fleet: full in {to_full} min, empty in {to_empty} min; planner: {:.2}, {:.2}",
        planner::minutes_to_charge_to(0.0, 1.0),
        planner::minutes_to_empty(1.0)
    );
    // Stepping overshoots each segment end by under one tick (three segments for charge).
    let tick = f64::from(dt_min);
    assert!((to_full - planner::minutes_to_charge_to(0.0, 1.0)).abs() <= 3.0 * tick);
    assert!((to_empty - planner::minutes_to_empty(1.0)).abs() <= tick);
    for minutes in [10.0f32, 100.0, 250.0, 400.0] {
        let mut u = 0.1f32;
        for _ in 0..(minutes / dt_min).round() as u32 {
            u = ChargeProfile::Eq25.step(u, dt_min);
        }
        let closed = planner::charged(0.1, f64::from(minutes));
        assert!(
            (f64::from(u) - closed).abs() <= 3.0 * tick * planner::CHARGE_HIGH_PER_MIN,
            "after {minutes} min from 0.1: fleet {u}, planner closed form {closed}"
        );
    }
}
