//! The tracking filter's estimator (thesis §2.5.6, eqs 2.10–2.13): a Kalman filter over
//! `x = [ê_x ê_y v_x v_y]ᵀ` in normalised upright image coordinates ([−1, 1], y down) with
//! the constant-velocity model `ẋ = [v_x v_y 0 0]ᵀ` and the measurement `y = [e_x e_y]ᵀ + r`,
//! `r ~ N(0, diag(ζ_x, ζ_y))`.
//!
//! The model is linear, so the EKF's Jacobians are the constant matrices `F` and `H` below
//! and its equations are the Kalman filter's, with the covariance corrected in Joseph form
//! (symmetric and positive semi-definite for any gain, unlike `(I − K H) P`):
//!
//! ```text
//! F = [1 0 Δt 0; 0 1 0 Δt; 0 0 1 0; 0 0 0 1]      H = [1 0 0 0; 0 1 0 0]
//! predict:  x ← F x,   P ← F P Fᵀ + Q(Δt)
//! update:   S = H P Hᵀ + R,  K = P Hᵀ S⁻¹,  x ← x + K (y − H x),
//!           P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ
//! ```
//!
//! `Q(Δt)` is the white-acceleration noise of spectral density `q` per axis:
//! `[Δt³/3 Δt²/2; Δt²/2 Δt] · q` on each (position, speed) pair. The algebra is nalgebra's
//! static matrices; `S⁻¹` is applied through its Cholesky factor.

use nalgebra::{Matrix2, Matrix2x4, Matrix4, Vector2, Vector4};

/// One measurement of the cap's position with its per-axis variance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// `[e_x, e_y]`: normalised upright image coordinates ([−1, 1], y down).
    pub e: [f64; 2],
    /// `[ζ_x, ζ_y]`: measurement variances (normalised units²), both > 0.
    pub variance: [f64; 2],
}

/// The estimator's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EkfParams {
    /// Spectral density `q` of the white acceleration noise per axis (units² s⁻³).
    /// Default 2000, chosen against SPEC §3's measurement variances (ζ_nn = 0.075, fused
    /// ≥ 0.0375): it gives a steady position gain of 0.96–0.98 per 10 Hz step, because the image track
    /// of a cap seen from a pitching, yawing aPad is not smooth at 10 Hz. With q = 0.5 the
    /// estimate trailed both sources by 0.02–0.07 units on rendered approaches.
    pub acceleration_psd: f64,
    /// Variance of the speeds when the filter starts (units² s⁻²). Default 0.25.
    pub initial_speed_variance: f64,
}

impl Default for EkfParams {
    fn default() -> Self {
        Self {
            acceleration_psd: 2000.0,
            initial_speed_variance: 0.25,
        }
    }
}

/// The constant-velocity Kalman filter.
#[derive(Clone, Debug, PartialEq)]
pub struct Ekf {
    params: EkfParams,
    /// State `[ê_x, ê_y, v_x, v_y]` (units, units/s).
    x: Vector4<f64>,
    /// State covariance (units², units² s⁻¹, units² s⁻²), in the state's order.
    p: Matrix4<f64>,
}

/// The measurement matrix `H`: the state's position.
const H: Matrix2x4<f64> = Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0);

impl Ekf {
    /// Starts at the measurement with zero speed: `P = diag(ζ_x, ζ_y, σ_v², σ_v²)`.
    pub fn new(params: EkfParams, first: &Measurement) -> Self {
        let sv = params.initial_speed_variance;
        Self {
            params,
            x: Vector4::new(first.e[0], first.e[1], 0.0, 0.0),
            p: Matrix4::from_diagonal(&Vector4::new(first.variance[0], first.variance[1], sv, sv)),
        }
    }

    /// The state `[ê_x, ê_y, v_x, v_y]`.
    pub fn state(&self) -> [f64; 4] {
        self.x.into()
    }

    /// The state covariance, indexed `(row, column)` in the state's order.
    pub fn covariance(&self) -> &Matrix4<f64> {
        &self.p
    }

    /// The position estimate `[ê_x, ê_y]`.
    pub fn position(&self) -> [f64; 2] {
        [self.x[0], self.x[1]]
    }

    /// Propagates the state by `dt_s` seconds (≥ 0) with the constant-velocity model.
    pub fn predict(&mut self, dt_s: f64) {
        let f = transition(dt_s);
        self.x = f * self.x;
        self.p = f * self.p * f.transpose() + process_noise(self.params.acceleration_psd, dt_s);
    }

    /// Corrects the state with a measurement of `[e_x, e_y]`. A measurement whose
    /// innovation covariance `S` is not positive definite (a variance ≤ 0) is ignored.
    pub fn update(&mut self, z: &Measurement) {
        let r = Matrix2::from_diagonal(&Vector2::from(z.variance));
        let ph = self.p * H.transpose();
        let Some(s) = (H * ph + r).cholesky() else {
            return;
        };
        // K = P Hᵀ S⁻¹ = (S⁻¹ H P)ᵀ, S and P symmetric.
        let k = s.solve(&ph.transpose()).transpose();
        self.x += k * (Vector2::from(z.e) - H * self.x);
        let ikh = Matrix4::identity() - k * H;
        self.p = ikh * self.p * ikh.transpose() + k * r * k.transpose();
    }
}

/// The transition matrix `F(Δt)` of the constant-velocity model.
pub fn transition(dt_s: f64) -> Matrix4<f64> {
    let mut f = Matrix4::identity();
    f[(0, 2)] = dt_s;
    f[(1, 3)] = dt_s;
    f
}

/// The process noise `Q(Δt)` of white acceleration with spectral density `q` per axis.
fn process_noise(q: f64, dt_s: f64) -> Matrix4<f64> {
    let (pp, pv, vv) = (q * dt_s.powi(3) / 3.0, q * dt_s.powi(2) / 2.0, q * dt_s);
    Matrix4::new(
        pp, 0.0, pv, 0.0, //
        0.0, pp, 0.0, pv, //
        pv, 0.0, vv, 0.0, //
        0.0, pv, 0.0, vv,
    )
}
