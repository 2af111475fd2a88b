//! The aPad's four thrusters: configuration matrix, thrust allocation with saturation
//! handling, per-thruster first-order dynamics, an asymmetric thrust curve, electrical power,
//! and the thruster health matrix.
//!
//! Wrench `τ = [X Y N]ᵀ` (N, N, N·m) is body frame, horizontal plane. Thrust `f_i` (N) is
//! along thruster `i`'s forward direction; `τ = B f`.

use lagoon_fields::FieldError;
use nalgebra::{Matrix3x4, Matrix4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::geometry::{APAD_THRUSTERS, ThrusterMount};

/// Number of thrusters on an aPad.
pub const THRUSTER_COUNT: usize = 4;

/// Thruster characteristics, equal for all four.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThrusterParams {
    /// Largest forward thrust at full command (N). *assumed* (small ROV thruster class, 14.8 V).
    pub max_forward_n: f32,
    /// Largest reverse thrust at full reverse command (N). *assumed*; propellers are less
    /// efficient in reverse.
    pub max_reverse_n: f32,
    /// Time constant of the command → thrust lag (motor and ESC) (s). *assumed*
    pub time_constant_s: f32,
    /// Electrical power at thrust `F`: `k |F|^1.5` (W per N^1.5), momentum theory. *assumed*:
    /// 20 N for ≈ 130 W.
    pub power_w_per_n1_5: f32,
}

impl Default for ThrusterParams {
    fn default() -> Self {
        Self {
            max_forward_n: 20.0,
            max_reverse_n: 15.0,
            time_constant_s: 0.1,
            power_w_per_n1_5: 1.45,
        }
    }
}

impl ThrusterParams {
    /// Thrust (N) for a normalised command `c ∈ [−1, 1]`: quadratic in `c`, with the forward
    /// or reverse maximum.
    pub fn thrust_n(&self, c: f32) -> f32 {
        let c = c.clamp(-1.0, 1.0);
        if c >= 0.0 {
            self.max_forward_n * c * c
        } else {
            -self.max_reverse_n * c * c
        }
    }

    /// The command (in [−1, 1]) giving thrust `f_n`, saturated at the curve's ends.
    pub fn command_for(&self, f_n: f32) -> f32 {
        if f_n >= 0.0 {
            (f_n / self.max_forward_n).min(1.0).sqrt()
        } else {
            -(-f_n / self.max_reverse_n).min(1.0).sqrt()
        }
    }

    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let positive = [
            ("max_forward_n", self.max_forward_n),
            ("max_reverse_n", self.max_reverse_n),
            ("time_constant_s", self.time_constant_s),
            ("power_w_per_n1_5", self.power_w_per_n1_5),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(FieldError::new(
                    name,
                    format!("a positive, finite number, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// The configuration matrix `B` (3 × 4): column `i` is the wrench of 1 N on thruster `i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigurationMatrix {
    /// Rows X (N), Y (N), N (N·m) per N of thrust; columns thrusters.
    pub b: Matrix3x4<f32>,
}

impl ConfigurationMatrix {
    /// `B` of thrusters mounted at `mounts` (body frame).
    pub fn new(mounts: &[ThrusterMount; THRUSTER_COUNT]) -> Self {
        let columns = mounts.map(|m| {
            let (s, c) = m.direction_rad.sin_cos();
            Vector3::new(c, s, m.position.x * s - m.position.y * c)
        });
        Self {
            b: Matrix3x4::from_columns(&columns),
        }
    }

    /// `B` of the aPad's X configuration.
    pub fn apad() -> Self {
        Self::new(&APAD_THRUSTERS)
    }

    /// The wrench `B f` (body frame) of thrusts `f` (N).
    pub fn wrench(&self, f: &[f32; THRUSTER_COUNT]) -> [f32; 3] {
        (self.b * Vector4::from(*f)).into()
    }
}

/// Result of one allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocation {
    /// Thrust each thruster is asked for, as if it were healthy (N).
    pub thrust_n: [f32; THRUSTER_COUNT],
    /// Factor (0, 1] the whole wrench was scaled by to respect the thrust limits; 1 when
    /// unsaturated. Scaling all of `τ` keeps its direction.
    pub scale: f32,
}

/// Singular values of `B·diag(health)` below this count as zero (N per N of thrust): the
/// directions a dead thruster leaves without authority get no thrust.
const SINGULAR_EPS: f64 = 1e-9;

/// Allocates `tau` (body frame) to the thrusters by the minimum-norm pseudo-inverse of
/// `B·diag(health)`, so a weak thruster is asked for less and a dead one for nothing; if any
/// thruster would exceed its forward or reverse limit the whole wrench is scaled down.
pub fn allocate(
    matrix: &ConfigurationMatrix,
    params: &ThrusterParams,
    health: &[f32; THRUSTER_COUNT],
    tau: [f32; 3],
) -> Allocation {
    // Effective matrix Be = B diag(e); x = Be⁺ τ (SVD, f64) gives the per-thruster command
    // thrust, and thruster i then produces e_i x_i. With fewer than three useful thrusters
    // Be⁺ τ is the least-squares wrench of least thrust.
    let be = matrix.b.cast::<f64>() * Matrix4::from_diagonal(&Vector4::from(*health).cast());
    let x = be
        .pseudo_inverse(SINGULAR_EPS)
        .map_or(Vector4::zeros(), |pinv| pinv * Vector3::from(tau).cast());
    let mut thrust_n: [f32; THRUSTER_COUNT] = x.cast::<f32>().into();
    let mut scale = 1.0f32;
    for &x in &thrust_n {
        let limit = if x >= 0.0 {
            params.max_forward_n
        } else {
            params.max_reverse_n
        };
        if x.abs() > limit {
            scale = scale.min(limit / x.abs());
        }
    }
    if scale < 1.0 {
        thrust_n.iter_mut().for_each(|x| *x *= scale);
    }
    Allocation { thrust_n, scale }
}

/// The four thrusters' state: lagged commands and the health matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct ThrusterBank {
    /// Characteristics.
    pub params: ThrusterParams,
    /// Configuration matrix.
    pub matrix: ConfigurationMatrix,
    /// Health matrix: effectiveness 0 (dead) … 1 (healthy) per thruster.
    health: [f32; THRUSTER_COUNT],
    /// Lagged normalised command per thruster, [−1, 1].
    command: [f32; THRUSTER_COUNT],
    /// Thrust produced in the last step (N).
    thrust_n: [f32; THRUSTER_COUNT],
}

impl ThrusterBank {
    /// Healthy thrusters at rest.
    pub fn new(params: ThrusterParams) -> Self {
        Self {
            params,
            matrix: ConfigurationMatrix::apad(),
            health: [1.0; THRUSTER_COUNT],
            command: [0.0; THRUSTER_COUNT],
            thrust_n: [0.0; THRUSTER_COUNT],
        }
    }

    /// The health matrix (effectiveness per thruster, 0..1).
    pub fn health(&self) -> [f32; THRUSTER_COUNT] {
        self.health
    }

    /// Sets thruster `i`'s effectiveness (clamped to 0..1).
    pub fn set_health(&mut self, i: usize, effectiveness: f32) {
        if let Some(h) = self.health.get_mut(i) {
            *h = effectiveness.clamp(0.0, 1.0);
        }
    }

    /// Allocates `tau` with the current health matrix.
    pub fn allocate(&self, tau: [f32; 3]) -> Allocation {
        allocate(&self.matrix, &self.params, &self.health, tau)
    }

    /// Advances the thrusters by `dt_s` towards the thrusts `wanted_n` (as for healthy
    /// thrusters) and returns the thrust each now produces (N), health applied.
    pub fn step(&mut self, wanted_n: &[f32; THRUSTER_COUNT], dt_s: f32) -> [f32; THRUSTER_COUNT] {
        let k = (dt_s / self.params.time_constant_s).min(1.0);
        for (i, wanted) in wanted_n.iter().enumerate() {
            let target = self.params.command_for(*wanted);
            self.command[i] += k * (target - self.command[i]);
            self.thrust_n[i] = self.health[i] * self.params.thrust_n(self.command[i]);
        }
        self.thrust_n
    }

    /// Thrust produced in the last step (N).
    pub fn thrust_n(&self) -> [f32; THRUSTER_COUNT] {
        self.thrust_n
    }

    /// The wrench the thrusters produced in the last step (body frame).
    pub fn wrench(&self) -> [f32; 3] {
        self.matrix.wrench(&self.thrust_n)
    }

    /// Electrical power drawn now (W). A weakened thruster is taken to draw for the thrust
    /// it was commanded (a fouled propeller still loads the motor).
    pub fn power_w(&self) -> f32 {
        self.command
            .iter()
            .map(|&c| self.params.power_w_per_n1_5 * self.params.thrust_n(c).abs().powf(1.5))
            .sum()
    }

    /// Whether any thruster is running (|command| > 1 %), for the movement index (3.5).
    pub fn running(&self) -> bool {
        self.command.iter().any(|c| c.abs() > 0.01)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unsaturated_wrench_is_reproduced_and_saturation_keeps_direction() {
        let bank = ThrusterBank::new(ThrusterParams::default());
        let tau = [12.0, -7.0, 3.0];
        let a = bank.allocate(tau);
        assert_eq!(a.scale, 1.0);
        let w = bank.matrix.wrench(&a.thrust_n);
        for k in 0..3 {
            assert!((w[k] - tau[k]).abs() < 1e-3, "{w:?}");
        }
        let big = [200.0, 100.0, 10.0];
        let s = bank.allocate(big);
        assert!(s.scale < 1.0);
        let w = bank.matrix.wrench(&s.thrust_n);
        for k in 0..3 {
            assert!((w[k] / big[k] - s.scale).abs() < 1e-3, "{w:?} {}", s.scale);
        }
        assert!(
            s.thrust_n
                .iter()
                .all(|&f| (-15.0 - 1e-3..=20.0 + 1e-3).contains(&f))
        );
    }

    #[test]
    fn a_dead_thruster_gets_nothing_and_the_rest_still_make_the_wrench() {
        let mut bank = ThrusterBank::new(ThrusterParams::default());
        bank.set_health(0, 0.0);
        let tau = [10.0, 2.0, 1.0];
        let a = bank.allocate(tau);
        assert!(a.thrust_n[0].abs() < 1e-3);
        let produced: [f32; 4] = std::array::from_fn(|i| a.thrust_n[i] * bank.health()[i]);
        let w = bank.matrix.wrench(&produced);
        for k in 0..3 {
            assert!((w[k] - tau[k]).abs() < 1e-2, "{w:?}");
        }
    }

    /// `B n = 0` for `n = (1, 1, −1, −1)` (the X configuration's one null direction), so
    /// the minimum-norm allocation has no component along `n`.
    #[test]
    fn healthy_allocation_is_the_minimum_norm_one() {
        let bank = ThrusterBank::new(ThrusterParams::default());
        let n = [1.0, 1.0, -1.0, -1.0];
        let w = bank.matrix.wrench(&n);
        assert!(w.iter().all(|c| c.abs() < 1e-6), "B n = {w:?}");
        for tau in [[12.0, -7.0, 3.0], [0.0, 5.0, 0.0], [-3.0, 0.0, -2.5]] {
            let a = bank.allocate(tau);
            let along: f32 = a.thrust_n.iter().zip(n).map(|(x, n)| x * n).sum();
            assert!(
                along.abs() < 1e-4,
                "{tau:?}: {:?} has {along} along n",
                a.thrust_n
            );
        }
    }

    /// With both front thrusters dead `B·diag(e)` has rank 2: a wrench the rear pair can make
    /// is made exactly, and of any other the rear pair makes the least-squares part.
    #[test]
    fn two_dead_thrusters_leave_the_least_squares_wrench() {
        let mut bank = ThrusterBank::new(ThrusterParams::default());
        bank.set_health(0, 0.0);
        bank.set_health(1, 0.0);
        let reachable = bank.matrix.wrench(&[0.0, 0.0, 3.0, -2.0]);
        let a = bank.allocate(reachable);
        assert_eq!(a.scale, 1.0);
        for (got, want) in a.thrust_n.iter().zip([0.0, 0.0, 3.0, -2.0]) {
            assert!((got - want).abs() < 1e-4, "{:?}", a.thrust_n);
        }
        let tau = [10.0, 2.0, 1.0];
        let a = bank.allocate(tau);
        assert_eq!(a.scale, 1.0);
        assert!(
            a.thrust_n[..2].iter().all(|f| f.abs() < 1e-6),
            "{:?}",
            a.thrust_n
        );
        let w = bank.matrix.wrench(&a.thrust_n);
        let residual: [f32; 3] = std::array::from_fn(|k| tau[k] - w[k]);
        assert!(residual.iter().any(|r| r.abs() > 0.1), "{residual:?}");
        for i in [2, 3] {
            let column = bank.matrix.b.column(i);
            let dot: f32 = (0..3).map(|k| column[k] * residual[k]).sum();
            assert!(
                dot.abs() < 1e-4,
                "residual {residual:?} not orthogonal to thruster {i}"
            );
        }
    }

    /// Half-effective thruster 0: the produced wrench is still `τ`, and the weighting asks the
    /// weak thruster for more command thrust only as far as the minimum norm of `e·x` needs.
    #[test]
    fn a_weak_thruster_is_weighted_by_its_health() {
        let mut bank = ThrusterBank::new(ThrusterParams::default());
        bank.set_health(0, 0.5);
        let tau = [8.0, -3.0, 1.5];
        let a = bank.allocate(tau);
        let produced: [f32; 4] = std::array::from_fn(|i| a.thrust_n[i] * bank.health()[i]);
        let w = bank.matrix.wrench(&produced);
        for k in 0..3 {
            assert!((w[k] - tau[k]).abs() < 1e-3, "{w:?}");
        }
        let healthy = ThrusterBank::new(ThrusterParams::default()).allocate(tau);
        assert!(
            produced[0].abs() < healthy.thrust_n[0].abs(),
            "{produced:?} vs {:?}",
            healthy.thrust_n
        );
    }

    /// Pure surge beyond the thrusters saturates at the forward limit (20 N), pure reverse
    /// at the reverse one (15 N).
    #[test]
    fn saturation_uses_the_forward_and_reverse_limits() {
        let bank = ThrusterBank::new(ThrusterParams::default());
        let ahead = bank.allocate([500.0, 0.0, 0.0]);
        let astern = bank.allocate([-500.0, 0.0, 0.0]);
        for (a, limit) in [(ahead, 20.0), (astern, -15.0)] {
            assert!(a.scale < 1.0);
            for f in a.thrust_n {
                assert!((f - limit).abs() < 1e-3, "{:?}", a.thrust_n);
            }
        }
    }

    #[test]
    fn validate_wants_positive_finite_numbers() {
        assert_eq!(ThrusterParams::default().validate(), Ok(()));
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            let p = ThrusterParams {
                time_constant_s: bad,
                ..ThrusterParams::default()
            };
            let field = p.validate().expect_err("refused").path;
            assert_eq!(field, "time_constant_s", "{bad}");
        }
    }

    #[test]
    fn thrust_curve_is_asymmetric_and_invertible() {
        let p = ThrusterParams::default();
        assert_eq!(p.thrust_n(1.0), 20.0);
        assert_eq!(p.thrust_n(-1.0), -15.0);
        for f in [-12.0, -1.0, 0.0, 3.0, 19.0] {
            assert!((p.thrust_n(p.command_for(f)) - f).abs() < 1e-4);
        }
    }
}
