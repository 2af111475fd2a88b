//! The low-level speed controller (SPEC eq. 2.3): PI with model feedforward on surge, sway
//! and yaw rate,
//!
//! ```text
//! τ = K_P (ν* − ν̃) + K_I ∫ (ν* − ν̃) dt + τ_F,   τ_F = D(ν*) ν*
//! ```
//!
//! Pure: it knows nothing of the world; time enters only through `dt_s`.

use lagoon_fields::FieldError;
use serde::{Deserialize, Serialize};

/// Diagonal damping model `D(ν) = diag(d_l + d_q |ν|)` per axis u, v, r, used for the
/// feedforward (body frame; N·s/m, N·s²/m² for u, v; N·m·s/rad, N·m·s²/rad² for r).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingModel {
    /// Linear coefficients for u, v, r.
    pub linear: [f32; 3],
    /// Quadratic coefficients for u, v, r.
    pub quadratic: [f32; 3],
}

impl DampingModel {
    /// `D(ν) ν` per axis: the force needed to hold speed `nu` against the water.
    pub fn force(&self, nu: [f32; 3]) -> [f32; 3] {
        std::array::from_fn(|i| (self.linear[i] + self.quadratic[i] * nu[i].abs()) * nu[i])
    }
}

/// Gains of the PI speed controller (body frame u, v, r).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PiGains {
    /// Proportional gains: N/(m/s) for u, v; N·m/(rad/s) for r.
    pub kp: [f32; 3],
    /// Integral gains: N/m for u, v; N·m/rad for r.
    pub ki: [f32; 3],
    /// Bound on each integral term's contribution to τ (N, N, N·m), anti-windup.
    pub integral_limit: [f32; 3],
}

/// *assumed* (the thesis gives no gains). First tuned on hand-set added masses (surge and
/// sway 5 kg, yaw 0.5 kg·m²: 30 kg and 2.9 kg·m² with the hull). With the BEM's (35.4 kg,
/// 15.6 kg·m²: 60.4 kg and 18.0 kg·m²) the yaw gains are scaled by the inertia's ratio (×6),
/// which keeps that tuning's yaw poles. Surge and sway keep their gains: doubled, they rose
/// faster but chased the navigation filter's noise and held station worse (RMS 0.12 against
/// 0.09 m in the benchmark sea), without docking faster (BENCHMARKS.md). The integral limits
/// (what current and wind the integral may hold off) are not masses and stay.
impl Default for PiGains {
    fn default() -> Self {
        Self {
            kp: [60.0, 60.0, 72.0],
            ki: [30.0, 30.0, 36.0],
            integral_limit: [40.0, 40.0, 10.0],
        }
    }
}

impl PiGains {
    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        for (name, v) in [
            ("kp", self.kp),
            ("ki", self.ki),
            ("integral_limit", self.integral_limit),
        ] {
            if v.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(FieldError::new(
                    name,
                    format!("three finite, non-negative gains, got {v:?}"),
                ));
            }
        }
        Ok(())
    }
}

/// PI speed controller with feedforward.
#[derive(Clone, Debug, PartialEq)]
pub struct PiController {
    /// Gains.
    pub gains: PiGains,
    /// Damping model for the feedforward.
    pub model: DampingModel,
    /// Integral term per axis, as its contribution to τ.
    integral: [f32; 3],
}

impl PiController {
    /// A controller with zero integral state.
    pub fn new(gains: PiGains, model: DampingModel) -> Self {
        Self {
            gains,
            model,
            integral: [0.0; 3],
        }
    }

    /// Clears the integral state.
    pub fn reset(&mut self) {
        self.integral = [0.0; 3];
    }

    /// The integral terms' contribution to τ (N, N, N·m).
    pub fn integral(&self) -> [f32; 3] {
        self.integral
    }

    /// One control step: wrench τ (body frame) for reference `nu_ref` and estimate `nu_est`
    /// (`[u v r]`, m/s, m/s, rad/s). `saturated` (the allocator had to scale the last wrench
    /// down) freezes the integrators (conditional-integration anti-windup).
    pub fn update(
        &mut self,
        nu_ref: [f32; 3],
        nu_est: [f32; 3],
        dt_s: f32,
        saturated: bool,
    ) -> [f32; 3] {
        let ff = self.model.force(nu_ref);
        std::array::from_fn(|i| {
            let e = nu_ref[i] - nu_est[i];
            if !saturated {
                let lim = self.gains.integral_limit[i];
                self.integral[i] =
                    (self.integral[i] + self.gains.ki[i] * e * dt_s).clamp(-lim, lim);
            }
            self.gains.kp[i] * e + self.integral[i] + ff[i]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integral_removes_a_constant_disturbance_on_a_first_order_plant() {
        // m u̇ = −d u + τ + w, with a constant push w the feedforward does not know about.
        let model = DampingModel {
            linear: [10.0; 3],
            quadratic: [0.0; 3],
        };
        let mut pi = PiController::new(PiGains::default(), model);
        let (m, w, dt) = (30.0f32, -8.0f32, 0.01f32);
        let mut u = 0.0f32;
        for _ in 0..6000 {
            let tau = pi.update([0.5, 0.0, 0.0], [u, 0.0, 0.0], dt, false);
            u += dt * (-10.0 * u + tau[0] + w) / m;
        }
        assert!((u - 0.5).abs() < 1e-3, "{u}");
        assert!((pi.integral()[0] + w).abs() < 0.05);
    }
}
