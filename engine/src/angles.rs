//! Angle arithmetic shared by every crate above the engine.

use std::f32::consts::{PI, TAU};

/// `a` (rad) wrapped to `[−π, π)`: `(a + π) mod 2π − π` with the Euclidean remainder, in
/// f32 and in that order (outputs are bit-identical to the hand-written copies it replaced).
///
/// `π` itself maps to `−π`. Rounding of `a + π` can put a result a few ulps from its exact
/// value, and an input just below `−π` can come out as `π` (f32 `rem_euclid` rounds up to
/// `2π`), so callers may only rely on the closed range `[−π, π]`.
#[inline]
pub fn wrap_pi(a: f32) -> f32 {
    (a + PI).rem_euclid(TAU) - PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::FRAC_PI_2;

    #[test]
    fn boundaries_and_turns() {
        assert_eq!(wrap_pi(0.0), 0.0);
        assert_eq!(wrap_pi(PI), -PI, "π is the open end");
        assert_eq!(wrap_pi(-PI), -PI);
        // Whole turns come back within rounding of the f32 sum `a + π`.
        assert!(wrap_pi(TAU).abs() < 1e-6, "{}", wrap_pi(TAU));
        assert!(wrap_pi(-TAU).abs() < 1e-6, "{}", wrap_pi(-TAU));
        for (a, expected) in [
            (PI - 1e-3, PI - 1e-3),
            (-PI + 1e-3, -PI + 1e-3),
            (PI + 1e-3, -PI + 1e-3),
            (-PI - 1e-3, PI - 1e-3),
            (3.0 * FRAC_PI_2, -FRAC_PI_2),
            (-3.0 * FRAC_PI_2, FRAC_PI_2),
            (TAU + 0.5, 0.5),
            (-TAU - 0.5, -0.5),
            (5.0 * TAU + 1.0, 1.0),
            (-7.0 * TAU - 1.0, -1.0),
        ] {
            let got = wrap_pi(a);
            assert!(
                (got - expected).abs() < 1e-5,
                "wrap_pi({a}) = {got}, expected {expected}"
            );
        }
    }

    #[test]
    fn stays_in_range_and_keeps_the_angle() {
        for i in -2000..=2000 {
            let a = i as f32 * 0.01;
            let w = wrap_pi(a);
            assert!((-PI..=PI).contains(&w), "wrap_pi({a}) = {w}");
            // Same direction: the difference is a whole number of turns.
            let turns = (a - w) / TAU;
            assert!((turns - turns.round()).abs() < 1e-5, "wrap_pi({a}) = {w}");
        }
    }
}
