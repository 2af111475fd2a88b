//! Fast, deterministic `sin`/`cos` for the wave sums evaluated every step.
//!
//! Quadrant reduction in f64 followed by Taylor polynomials (f32) on
//! `[−π/4, π/4]`; absolute error below 1e-6 for |x| ≤ 1e4 rad. Pure arithmetic, so the
//! result is the same on every run on the same machine.

use std::f64::consts::{FRAC_2_PI, FRAC_PI_2};

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f32) -> (f32, f32) {
    let x = f64::from(x);
    let q = (x * FRAC_2_PI).round();
    let r = (x - q * FRAC_PI_2) as f32;
    let r2 = r * r;
    let s = r * (1.0 + r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0))));
    let c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40320.0))));
    match (q as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `e^x` for `x ≤ 0` (the orbital-velocity depth decay); relative error below 1e-6,
/// returns 0 below −80.
#[inline]
pub fn exp_neg(x: f32) -> f32 {
    if x < -80.0 {
        return 0.0;
    }
    let y = f64::from(x) * std::f64::consts::LOG2_E;
    let n = y.floor();
    let f = (y - n) as f32 * std::f32::consts::LN_2;
    // e^f for f ∈ [0, ln 2): Taylor to degree 7.
    let p = 1.0
        + f * (1.0
            + f * (0.5
                + f * (1.0 / 6.0
                    + f * (1.0 / 24.0 + f * (1.0 / 120.0 + f * (1.0 / 720.0 + f / 5040.0))))));
    p * f32::from_bits((((n as i32) + 127) as u32) << 23)
}

#[cfg(test)]
mod tests {
    use super::{exp_neg, sin_cos};

    #[test]
    fn exp_agrees_with_std() {
        for i in 0..100_000 {
            let x = -(i as f32) * 0.0007;
            let rel = (f64::from(exp_neg(x)) - f64::from(x).exp()).abs() / f64::from(x).exp();
            assert!(rel < 2e-6, "x {x} rel {rel}");
        }
    }

    #[test]
    fn agrees_with_std_over_a_wide_range() {
        let mut worst = 0.0f64;
        for i in -200_000..200_000 {
            let x = i as f32 * 0.0173;
            let (s, c) = sin_cos(x);
            let (es, ec) = f64::from(x).sin_cos();
            worst = worst
                .max((f64::from(s) - es).abs())
                .max((f64::from(c) - ec).abs());
        }
        assert!(worst < 2e-6, "worst error {worst}");
    }
}
