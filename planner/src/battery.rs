//! aMussel battery model (SPEC §1, thesis eq. 2.4/2.5): state of charge u ∈ [0, 1], rates per
//! simulated minute; simulated minutes = real seconds · θ / 60.

/// Discharge rate of eq. 2.4, per simulated minute.
pub const DISCHARGE_PER_MIN: f64 = 0.001_042_713_460;
/// Charge rate of eq. 2.5 below [`CHARGE_LOW_UNTIL`], per simulated minute.
pub const CHARGE_LOW_PER_MIN: f64 = 0.001_045_0;
/// Upper end of the slow first charging segment.
pub const CHARGE_LOW_UNTIL: f64 = 0.161_97;
/// Charge rate of eq. 2.5 in [`CHARGE_LOW_UNTIL`], [`CHARGE_MID_UNTIL`]), per simulated minute.
pub const CHARGE_MID_PER_MIN: f64 = 0.002_236_0;
/// Upper end of the middle charging segment.
pub const CHARGE_MID_UNTIL: f64 = 0.563_4;
/// Charge rate of eq. 2.5 from [`CHARGE_MID_UNTIL`] up, per simulated minute.
pub const CHARGE_HIGH_PER_MIN: f64 = 0.002_911_0;

/// Simulated minutes elapsed in `real_s` seconds at time scale `theta`.
pub fn simulated_minutes(real_s: f64, theta: f64) -> f64 {
    real_s * theta / 60.0
}

/// One step of eq. 2.4: `u` after discharging for `dt_min` simulated minutes.
pub fn discharge_step(u: f64, dt_min: f64) -> f64 {
    (u - DISCHARGE_PER_MIN * dt_min).clamp(0.0, 1.0)
}

/// One step of eq. 2.5: the rate is chosen by the state at the start of the step.
pub fn charge_step(u: f64, dt_min: f64) -> f64 {
    (u + charge_rate(u) * dt_min).clamp(0.0, 1.0)
}

fn charge_rate(u: f64) -> f64 {
    if u < CHARGE_LOW_UNTIL {
        CHARGE_LOW_PER_MIN
    } else if u < CHARGE_MID_UNTIL {
        CHARGE_MID_PER_MIN
    } else {
        CHARGE_HIGH_PER_MIN
    }
}

/// State after discharging from `u` for `dt_min` minutes (exact: eq. 2.4 is linear).
pub fn discharged(u: f64, dt_min: f64) -> f64 {
    discharge_step(u, dt_min)
}

/// Minutes for eq. 2.4 to take `u` down to 0.
pub fn minutes_to_empty(u: f64) -> f64 {
    u.max(0.0) / DISCHARGE_PER_MIN
}

/// Minutes for eq. 2.4 to take `u` down to `target` (0 when already at or below it).
pub fn minutes_to_discharge_to(u: f64, target: f64) -> f64 {
    (u - target).max(0.0) / DISCHARGE_PER_MIN
}

const SEGMENTS: [(f64, f64, f64); 3] = [
    (0.0, CHARGE_LOW_UNTIL, CHARGE_LOW_PER_MIN),
    (CHARGE_LOW_UNTIL, CHARGE_MID_UNTIL, CHARGE_MID_PER_MIN),
    (CHARGE_MID_UNTIL, 1.0, CHARGE_HIGH_PER_MIN),
];

/// State after charging from `u` for `dt_min` minutes: the continuous-time limit of eq. 2.5
/// (piecewise linear, segments crossed exactly), clamped at 1.
pub fn charged(u: f64, dt_min: f64) -> f64 {
    let (mut u, mut left) = (u.clamp(0.0, 1.0), dt_min.max(0.0));
    for (_, hi, rate) in SEGMENTS {
        if u >= hi {
            continue;
        }
        let need = (hi - u) / rate;
        if left <= need {
            return u + rate * left;
        }
        u = hi;
        left -= need;
    }
    1.0
}

/// Minutes for eq. 2.5 (continuous limit) to charge `u` up to `target` ≤ 1.
pub fn minutes_to_charge_to(u: f64, target: f64) -> f64 {
    SEGMENTS
        .iter()
        .map(|&(lo, hi, rate)| {
            let (a, b) = (u.max(lo), target.min(hi));
            if b > a { (b - a) / rate } else { 0.0 }
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steps of 1 s at θ = 30 (Δt = 0.5 simulated minutes) until `done`; minutes taken.
    fn stepped_minutes(mut u: f64, step: fn(f64, f64) -> f64, done: fn(f64) -> bool) -> f64 {
        let dt = simulated_minutes(1.0, 30.0);
        let mut minutes = 0.0;
        while !done(u) {
            u = step(u, dt);
            minutes += dt;
        }
        minutes
    }

    #[test]
    fn full_discharge_takes_about_959_minutes() {
        let m = stepped_minutes(1.0, discharge_step, |u| u <= 0.0);
        // 1 / 0.001042713460 = 959.04 min.
        assert!((m - 959.0).abs() < 1.0, "{m}");
        assert!((minutes_to_empty(1.0) - 959.04).abs() < 0.01);
    }

    #[test]
    fn full_charge_takes_about_484_minutes() {
        let m = stepped_minutes(0.0, charge_step, |u| u >= 1.0);
        // 155.00 + 179.53 + 149.98 = 484.51 min.
        assert!((m - 484.5).abs() < 1.0, "{m}");
        assert!((minutes_to_charge_to(0.0, 1.0) - 484.51).abs() < 0.01);
    }

    #[test]
    fn analytic_charge_matches_the_stepped_model() {
        let dt = simulated_minutes(1.0, 30.0);
        let mut u = 0.1;
        for _ in 0..400 {
            u = charge_step(u, dt);
        }
        assert!((charged(0.1, 200.0) - u).abs() < 0.003, "{u}");
        let m = minutes_to_charge_to(0.1, 0.99);
        assert!((charged(0.1, m) - 0.99).abs() < 1e-12);
    }

    #[test]
    fn time_scale_converts_real_seconds_to_simulated_minutes() {
        assert_eq!(simulated_minutes(120.0, 30.0), 60.0);
        assert!((discharged(0.5, 100.0) - (0.5 - 0.104_271_346)).abs() < 1e-12);
        assert_eq!(discharged(0.5, 1000.0), 0.0);
    }
}
