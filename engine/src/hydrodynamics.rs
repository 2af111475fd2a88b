//! Hydrodynamic and aerodynamic coefficients of a body, and the forces they give.
//!
//! All coefficients are given in the body frame (x forward, y left, z up) for the
//! **fully submerged** body and are scaled by the submerged volume fraction `s`, so a
//! body out of the water feels no water drag and no added mass. Per degree of freedom
//! `i` (surge, sway, heave, roll, pitch, yaw) on the velocity relative to the water:
//!
//! ```text
//! F_i = −s · (D_lin,i · ν_i + D_quad,i · |ν_i| · ν_i)
//! ```
//!
//! Added mass `A_i` enters by scaling every non-contact force: a body of mass `m`
//! driven by `F` accelerates as `F / (m + s·A_i)` along axis `i` (and likewise for
//! inertia), which is unconditionally stable, unlike an explicit `−A·a` force.

use serde::{Deserialize, Serialize};

/// Damping and added-mass coefficients (body frame, fully submerged).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct HydroCoefficients {
    /// Linear damping per DOF: N·s/m (surge, sway, heave), N·m·s/rad (roll, pitch, yaw).
    pub linear: [f32; 6],
    /// Quadratic damping per DOF: N·s²/m², N·m·s²/rad².
    pub quadratic: [f32; 6],
    /// Added mass per DOF: kg (surge, sway, heave), kg·m² (roll, pitch, yaw).
    pub added_mass: [f32; 6],
}

/// Emerged areas exposed to the wind.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct WindExposure {
    /// Area seen by a wind along body x when the body is fully out of the water (m²).
    pub frontal_area_m2: f32,
    /// Area seen by a wind along body y (m²).
    pub lateral_area_m2: f32,
    /// Drag coefficient (dimensionless).
    pub drag_coefficient: f32,
}

impl HydroCoefficients {
    /// Damping wrench (body frame) for relative velocity `nu = [u v w p q r]` and
    /// submerged fraction `s`.
    pub fn damping(&self, nu: [f32; 6], s: f32) -> [f32; 6] {
        std::array::from_fn(|i| {
            -s * (self.linear[i] * nu[i] + self.quadratic[i] * nu[i].abs() * nu[i])
        })
    }

    /// Checks that every coefficient is finite and non-negative.
    pub fn validate(&self) -> Result<(), String> {
        let all = self
            .linear
            .iter()
            .chain(&self.quadratic)
            .chain(&self.added_mass);
        if all.clone().all(|c| c.is_finite() && *c >= 0.0) {
            Ok(())
        } else {
            Err(format!(
                "hydrodynamic coefficients must be finite and ≥ 0, got {self:?}"
            ))
        }
    }
}

impl WindExposure {
    /// Wind force (body frame x, y; N) for relative air velocity `air_b` (body frame, m/s),
    /// emerged fraction `e` and air density `rho`.
    pub fn force(&self, air_b: [f32; 2], e: f32, rho: f32) -> [f32; 2] {
        let k = 0.5 * rho * self.drag_coefficient * e;
        [
            k * self.frontal_area_m2 * air_b[0].abs() * air_b[0],
            k * self.lateral_area_m2 * air_b[1].abs() * air_b[1],
        ]
    }
}

/// Free decay of `m u̇ = −(d_l u + d_q |u| u)` from `u0 > 0`: the closed-form speed at `t_s`.
pub fn free_decay_speed(mass_kg: f64, d_l: f64, d_q: f64, u0: f64, t_s: f64) -> f64 {
    if d_l == 0.0 {
        return u0 / (1.0 + d_q * u0 * t_s / mass_kg);
    }
    let e = (-d_l * t_s / mass_kg).exp();
    d_l * u0 * e / (d_l + d_q * u0 * (1.0 - e))
}

impl HydroCoefficients {
    /// A documented first estimate for a bluff body whose bounding box has half extents
    /// `half_m` (body frame) in water of density `rho`:
    /// - quadratic drag `½ ρ C_d A_i` per axis with `C_d = 1` on the projected face area `A_i`;
    ///   rotational `½ ρ C_d b L⁴ / 32` (a plate of width `b`, length `L` spinning about its centre),
    ///   summed over the two faces that sweep the water;
    /// - linear damping equal to the quadratic term at 0.1 m/s (0.1 rad/s), so motion decays
    ///   exponentially near rest; in heave, roll and pitch, plus a wave-radiation estimate
    ///   `0.8 √(K · ρV·r²)` from the waterplane stiffness `K` (`ρ g A_wp`, `ρ g I_wp`), which
    ///   gives a damping ratio of about 0.2 to a body floating half submerged;
    /// - added mass `½ ρ V` per translation and a quarter of the displaced water's own
    ///   inertia per rotation.
    pub fn bluff_body(half_m: [f32; 3], rho: f32) -> Self {
        let [a, b, c] = half_m.map(|h| 2.0 * h);
        let area = [b * c, a * c, a * b];
        let lin_q = area.map(|area| 0.5 * rho * area);
        let plate = |width: f32, length: f32| 0.5 * rho * width * length.powi(4) / 32.0;
        let rot_q = [
            plate(a, b) + plate(a, c),
            plate(b, a) + plate(b, c),
            plate(c, a) + plate(c, b),
        ];
        let volume = a * b * c;
        let rot_inertia =
            [(b * b + c * c), (a * a + c * c), (a * a + b * b)].map(|s| rho * volume * s / 12.0);
        let quadratic = [lin_q[0], lin_q[1], lin_q[2], rot_q[0], rot_q[1], rot_q[2]];
        let g = crate::waves::GRAVITY_M_S2;
        let radiation = |stiffness: f32, inertia: f32| 0.8 * (stiffness * inertia).sqrt();
        let mut linear = quadratic.map(|q| 0.1 * q);
        linear[2] += radiation(rho * g * a * b, rho * volume);
        linear[3] += radiation(rho * g * a * b.powi(3) / 12.0, rot_inertia[0]);
        linear[4] += radiation(rho * g * b * a.powi(3) / 12.0, rot_inertia[1]);
        Self {
            linear,
            quadratic,
            added_mass: [
                0.5 * rho * volume,
                0.5 * rho * volume,
                0.5 * rho * volume,
                0.25 * rot_inertia[0],
                0.25 * rot_inertia[1],
                0.25 * rot_inertia[2],
            ],
        }
    }
}
