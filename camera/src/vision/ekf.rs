//! The tracking filter's estimator (thesis §2.5.6, eqs 2.10–2.13): a Kalman filter over
//! `x = [ê_x ê_y v_x v_y]ᵀ` in normalised upright image coordinates ([−1, 1], y down) with
//! the constant-velocity model `ẋ = [v_x v_y 0 0]ᵀ` and the measurement `y = [e_x e_y]ᵀ + r`,
//! `r ~ N(0, diag(ζ_x, ζ_y))`.
//!
//! The model is linear, so the EKF's Jacobians are the constant matrices `F` and `H` below
//! and its equations are the Kalman filter's:
//!
//! ```text
//! F = [1 0 Δt 0; 0 1 0 Δt; 0 0 1 0; 0 0 0 1]      H = [1 0 0 0; 0 1 0 0]
//! predict:  x ← F x,   P ← F P Fᵀ + Q(Δt)
//! update:   S = H P Hᵀ + R,  K = P Hᵀ S⁻¹,  x ← x + K (y − H x),  P ← (I − K H) P
//! ```
//!
//! `Q(Δt)` is the white-acceleration noise of spectral density `q` per axis:
//! `[Δt³/3 Δt²/2; Δt²/2 Δt] · q` on each (position, speed) pair.

/// A 4 × 4 matrix, row-major.
pub type Mat4 = [[f64; 4]; 4];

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
    x: [f64; 4],
    /// State covariance.
    p: Mat4,
}

impl Ekf {
    /// Starts at the measurement with zero speed: `P = diag(ζ_x, ζ_y, σ_v², σ_v²)`.
    pub fn new(params: EkfParams, first: &Measurement) -> Self {
        let sv = params.initial_speed_variance;
        let mut p = [[0.0; 4]; 4];
        for (i, d) in [first.variance[0], first.variance[1], sv, sv]
            .into_iter()
            .enumerate()
        {
            p[i][i] = d;
        }
        Self {
            params,
            x: [first.e[0], first.e[1], 0.0, 0.0],
            p,
        }
    }

    /// The state `[ê_x, ê_y, v_x, v_y]`.
    pub fn state(&self) -> [f64; 4] {
        self.x
    }

    /// The state covariance.
    pub fn covariance(&self) -> &Mat4 {
        &self.p
    }

    /// The position estimate `[ê_x, ê_y]`.
    pub fn position(&self) -> [f64; 2] {
        [self.x[0], self.x[1]]
    }

    /// Propagates the state by `dt_s` seconds (≥ 0) with the constant-velocity model.
    pub fn predict(&mut self, dt_s: f64) {
        let f = transition(dt_s);
        self.x = mul_vec(&f, &self.x);
        let mut p = mul(&mul(&f, &self.p), &transpose(&f));
        let q = self.params.acceleration_psd;
        let (qpp, qpv, qvv) = (q * dt_s.powi(3) / 3.0, q * dt_s.powi(2) / 2.0, q * dt_s);
        for axis in 0..2 {
            let (i, j) = (axis, axis + 2);
            p[i][i] += qpp;
            p[i][j] += qpv;
            p[j][i] += qpv;
            p[j][j] += qvv;
        }
        self.p = p;
    }

    /// Corrects the state with a measurement of `[e_x, e_y]`.
    pub fn update(&mut self, z: &Measurement) {
        // S = H P Hᵀ + R: the top-left 2 × 2 block of P plus R.
        let s = [
            [self.p[0][0] + z.variance[0], self.p[0][1]],
            [self.p[1][0], self.p[1][1] + z.variance[1]],
        ];
        let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
        let s_inv = [
            [s[1][1] / det, -s[0][1] / det],
            [-s[1][0] / det, s[0][0] / det],
        ];
        // K = P Hᵀ S⁻¹: P's first two columns times S⁻¹ (4 × 2).
        let mut k = [[0.0; 2]; 4];
        for (row, k_row) in k.iter_mut().enumerate() {
            for (col, k_rc) in k_row.iter_mut().enumerate() {
                *k_rc = self.p[row][0] * s_inv[0][col] + self.p[row][1] * s_inv[1][col];
            }
        }
        let innovation = [z.e[0] - self.x[0], z.e[1] - self.x[1]];
        for (row, k_row) in k.iter().enumerate() {
            self.x[row] += k_row[0] * innovation[0] + k_row[1] * innovation[1];
        }
        // P ← (I − K H) P; K H has K's two columns in its first two columns.
        let mut ikh = identity();
        for (row, k_row) in k.iter().enumerate() {
            ikh[row][0] -= k_row[0];
            ikh[row][1] -= k_row[1];
        }
        self.p = mul(&ikh, &self.p);
    }
}

/// The transition matrix `F(Δt)` of the constant-velocity model.
pub fn transition(dt_s: f64) -> Mat4 {
    let mut f = identity();
    f[0][2] = dt_s;
    f[1][3] = dt_s;
    f
}

fn identity() -> Mat4 {
    let mut m = [[0.0; 4]; 4];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    m
}

fn mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut m = [[0.0; 4]; 4];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

fn mul_vec(a: &Mat4, x: &[f64; 4]) -> [f64; 4] {
    let mut y = [0.0; 4];
    for (yi, row) in y.iter_mut().zip(a) {
        *yi = row.iter().zip(x).map(|(a, b)| a * b).sum();
    }
    y
}

fn transpose(a: &Mat4) -> Mat4 {
    let mut m = [[0.0; 4]; 4];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[j][i];
        }
    }
    m
}
