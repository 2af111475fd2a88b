//! Fast, deterministic, branch-free `sin`/`cos` and `exp` in f32 for the wave sums
//! evaluated every step.
//!
//! Quadrant reduction by three-constant Cody–Waite (exact for |x| ≤ 8192 rad),
//! Taylor polynomials on `[−π/4, π/4]`, quadrant selection without branches; absolute
//! error below 2e-6 over the wave phases Lagoon uses. Pure arithmetic, so the result
//! is the same on every run on the same machine.

/// `π/2` split into three parts (Cephes): `P1 + P2 + P3 ≈ π/2`, `P1` and `P2` short enough
/// that `q·P1`, `q·P2` are exact for |q| < 2^12.
const HALF_PI_1: f32 = 1.570_312_5;
const HALF_PI_2: f32 = 4.837_513e-4;
const HALF_PI_3: f32 = 7.549_79e-8;

/// Rounds to the nearest integer (ties to even) for |v| < 2^22 without a libm call:
/// adding and removing 1.5·2^23 leaves no fractional bits in the f32 sum.
#[inline]
fn round_to_integer(v: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0;
    (v + MAGIC) - MAGIC
}

/// `(sin x, cos x)` for |x| ≤ 8192.
#[inline]
pub fn sin_cos(x: f32) -> (f32, f32) {
    let q = round_to_integer(x * std::f32::consts::FRAC_2_PI);
    let r = ((x - q * HALF_PI_1) - q * HALF_PI_2) - q * HALF_PI_3;
    let r2 = r * r;
    let s = r * (1.0 + r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0))));
    let c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40320.0))));
    let quadrant = q as i32;
    let (s1, c1) = if quadrant & 1 == 0 { (s, c) } else { (c, s) };
    let sin_sign = f32::from_bits(((quadrant & 2) as u32) << 30);
    let cos_sign = f32::from_bits((((quadrant + 1) & 2) as u32) << 30);
    (copysign_xor(s1, sin_sign), copysign_xor(c1, cos_sign))
}

/// Flips the sign of `v` where `sign_bit` (0.0 or −0.0) has its sign bit set.
#[inline]
fn copysign_xor(v: f32, sign_bit: f32) -> f32 {
    f32::from_bits(v.to_bits() ^ sign_bit.to_bits())
}

/// `e^x` for `x ≤ 0` (the orbital-velocity depth decay); relative error below 1e-5,
/// flushed to 0 below −80.
#[inline]
pub fn exp_neg(x: f32) -> f32 {
    let x = x.max(-80.0);
    let y = x * std::f32::consts::LOG2_E;
    let n = round_to_integer(y);
    let f = (y - n) * std::f32::consts::LN_2;
    // e^f for f ∈ [−ln2/2, ln2/2]: Taylor to degree 7.
    let p = 1.0
        + f * (1.0
            + f * (0.5
                + f * (1.0 / 6.0
                    + f * (1.0 / 24.0 + f * (1.0 / 120.0 + f * (1.0 / 720.0 + f / 5040.0))))));
    let scaled = p * f32::from_bits((((n as i32) + 127) as u32) << 23);
    if x <= -80.0 { 0.0 } else { scaled }
}

#[cfg(test)]
mod tests {
    use super::{exp_neg, sin_cos};

    #[test]
    fn exp_agrees_with_std() {
        for i in 0..100_000 {
            let x = -(i as f32) * 0.0007;
            let exact = f64::from(x).exp();
            let rel = (f64::from(exp_neg(x)) - exact).abs() / exact;
            assert!(rel < 1e-5, "x {x} rel {rel}");
        }
        assert_eq!(exp_neg(-200.0), 0.0);
    }

    #[test]
    fn agrees_with_std_over_a_wide_range() {
        let mut worst = 0.0f64;
        for i in -400_000..400_000 {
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
