//! Linear potential-flow hydrodynamics of a floating body from a boundary-element table
//! (`hydro/coefficients/<body>.json`, written by `hydro/bem.py`; see `hydro/CARD.md`).
//!
//! Frames and units follow the table: body axes x forward, y left, z up; every matrix,
//! force and moment about the centre of mass; DOF order surge, sway, heave, roll, pitch,
//! yaw; SI units. Complex amplitudes use `exp(−iωt)`: a wave whose elevation at the body is
//! `a cos(ωt)` exerts `a |X| cos(ωt − arg X)`.
//!
//! What the engine takes from the table, per body:
//! - **infinite-frequency added mass** `A∞` (6 × 6): its diagonal is carried by rapier as
//!   extra mass and inertia of the rigid body (so contacts and joints feel it too; see
//!   [`crate::World`]), its off-diagonal couplings act as `−A∞,ij ν̇_j`;
//! - **radiation memory** (Cummins): `μ_i = Σ_j y_ij`, each `y_ij` the output of the fitted
//!   state space of pair `(i, j)` driven by the velocity of DOF `j` (and, by reciprocity,
//!   `y_ji` from DOF `i` with the same fit), discretised exactly for a velocity held over
//!   the step (zero-order hold);
//! - **wave excitation** `X(ω, β)`: Froude–Krylov (on the engine's own hull mesh) plus
//!   diffraction, per wave component. The engine already integrates the incident wave's
//!   hydrostatic pressure exactly under the tangent plane of the surface at the centre of
//!   mass (the nonlinear clip of [`crate::hydrostatics`]), with the buoyancy vertical.
//!   Linearised, that clip's wave force is the waterplane's: `ρ g (A_wp η, I_x ∂η/∂y,
//!   −I_y ∂η/∂x)` in heave, roll and pitch per unit wave amplitude (not `C ξ_plane`: the
//!   `m g BG` part of `C` acts on the body's own tilt only, because the clip's buoyancy is
//!   vertical, where the wave's pressure gradient tilts it). The table adds only the
//!   **remainder** `X − X_clip`: nothing is counted twice, and the pressure decay,
//!   diffraction, horizontal forces and their moments the clip lacks are added.

use std::collections::BTreeMap;
use std::f64::consts::{PI, TAU};

use serde::Deserialize;

use crate::waves::{WaveComponent, wavenumber};

/// Number of degrees of freedom.
const DOF: usize = 6;
/// Sign of each DOF under the reflection y → −y (the xOz plane of symmetry every tabled
/// body has): sway, roll and yaw change sign.
const MIRROR_XOZ: [f64; DOF] = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0];

#[derive(Deserialize)]
struct ComplexTable {
    re: Vec<Vec<[f64; DOF]>>,
    im: Vec<Vec<[f64; DOF]>>,
}

#[derive(Deserialize)]
struct FitEntry {
    dof_pair: [usize; 2],
    #[serde(rename = "A", default)]
    a: Vec<Vec<f64>>,
    #[serde(rename = "B", default)]
    b: Vec<f64>,
    #[serde(rename = "C", default)]
    c: Vec<f64>,
}

#[derive(Deserialize)]
struct Environment {
    water_depth_m: f64,
    rho_kg_m3: f64,
    g_m_s2: f64,
}

#[derive(Deserialize)]
struct Mesh {
    waterplane_area_m2: f64,
    /// About body x (roll) and y (pitch) through the centre of mass (m⁴).
    waterplane_inertia_m4: [f64; 2],
}

/// The part of a `hydro/coefficients/<body>.json` file the engine reads.
#[derive(Deserialize)]
struct Table {
    omega_rad_s: Vec<f64>,
    heading_deg: Vec<f64>,
    added_mass_inf: [[f64; DOF]; DOF],
    hydrostatic_stiffness: [[f64; DOF]; DOF],
    excitation_froude_krylov: ComplexTable,
    excitation_froude_krylov_hull_only: Option<ComplexTable>,
    excitation_diffraction: ComplexTable,
    state_space: BTreeMap<String, FitEntry>,
    environment: Environment,
    mesh: Mesh,
}

/// One block of a real-modal state space: a real pole, or a complex pair `σ ± iω`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Block {
    /// `ẋ = σ x + b u`, `y = c x`.
    Real { sigma: f64, b: f64, c: f64 },
    /// `ẋ = [[σ, ω], [−ω, σ]] x + b u`, `y = c · x`.
    Pair {
        sigma: f64,
        omega: f64,
        b: [f64; 2],
        c: [f64; 2],
    },
}

/// The radiation memory of one force DOF driven by one velocity DOF.
#[derive(Clone, Debug, PartialEq)]
struct Memory {
    force_dof: usize,
    velocity_dof: usize,
    blocks: Vec<Block>,
}

/// A body's linear potential-flow coefficients, as read from its BEM table.
#[derive(Clone, Debug, PartialEq)]
pub struct PotentialFlow {
    added_mass_inf: [[f64; DOF]; DOF],
    stiffness: [[f64; DOF]; DOF],
    omega_rad_s: Vec<f64>,
    /// Headings of the table (rad): 0 to π, uniformly spaced.
    heading_rad: Vec<f64>,
    /// Excitation (Froude–Krylov on the hull mesh + diffraction), `[ω][heading][dof]`,
    /// N (N·m) per m of amplitude.
    excitation: Vec<Vec<[(f64, f64); DOF]>>,
    memories: Vec<Memory>,
    table_depth_m: f64,
    table_density_kg_m3: f64,
    /// `ρ g (A_wp, I_x, I_y)`: the clip's heave, roll and pitch stiffness to the plane.
    waterplane: [f64; 3],
}

impl PotentialFlow {
    /// Reads a table written by `hydro/bem.py`; `source` names it in errors.
    pub fn from_json(text: &str, source: &str) -> Result<Self, String> {
        let t: Table = serde_json::from_str(text).map_err(|e| format!("{source}: {e}"))?;
        let n_w = t.omega_rad_s.len();
        if n_w < 2 || t.omega_rad_s.windows(2).any(|w| w[1] <= w[0]) {
            return Err(format!(
                "{source}: omega_rad_s must be ≥ 2 increasing values"
            ));
        }
        let n_h = t.heading_deg.len();
        let step = 180.0 / (n_h.max(2) - 1) as f64;
        let uniform = n_h >= 2
            && t.heading_deg
                .iter()
                .enumerate()
                .all(|(i, h)| (h - i as f64 * step).abs() < 1e-6);
        if !uniform {
            return Err(format!(
                "{source}: heading_deg must run uniformly from 0 to 180, got {:?}",
                t.heading_deg
            ));
        }
        let fk = t
            .excitation_froude_krylov_hull_only
            .as_ref()
            .unwrap_or(&t.excitation_froude_krylov);
        let shaped = |c: &ComplexTable| {
            c.re.len() == n_w
                && c.im.len() == n_w
                && c.re.iter().chain(&c.im).all(|row| row.len() == n_h)
        };
        if !shaped(fk) || !shaped(&t.excitation_diffraction) {
            return Err(format!(
                "{source}: excitation tables must be [{n_w} ω][{n_h} headings][6 DOF]"
            ));
        }
        let excitation = (0..n_w)
            .map(|w| {
                (0..n_h)
                    .map(|h| {
                        std::array::from_fn(|i| {
                            let d = &t.excitation_diffraction;
                            (
                                fk.re[w][h][i] + d.re[w][h][i],
                                fk.im[w][h][i] + d.im[w][h][i],
                            )
                        })
                    })
                    .collect()
            })
            .collect();
        let mut memories = Vec::new();
        for (name, fit) in &t.state_space {
            if fit.a.is_empty() {
                continue; // negligible radiation: not fitted
            }
            let blocks = modal_blocks(&fit.a, &fit.b, &fit.c)
                .map_err(|e| format!("{source}: state_space {name}: {e}"))?;
            let [i, j] = fit.dof_pair;
            if i >= DOF || j >= DOF {
                return Err(format!("{source}: state_space {name}: DOF out of range"));
            }
            memories.push(Memory {
                force_dof: i,
                velocity_dof: j,
                blocks: blocks.clone(),
            });
            if i != j {
                memories.push(Memory {
                    force_dof: j,
                    velocity_dof: i,
                    blocks,
                });
            }
        }
        Ok(Self {
            added_mass_inf: t.added_mass_inf,
            stiffness: t.hydrostatic_stiffness,
            omega_rad_s: t.omega_rad_s,
            heading_rad: t.heading_deg.iter().map(|h| h.to_radians()).collect(),
            excitation,
            memories,
            table_depth_m: t.environment.water_depth_m,
            table_density_kg_m3: t.environment.rho_kg_m3,
            waterplane: {
                let rho_g = t.environment.rho_kg_m3 * t.environment.g_m_s2;
                let [ix, iy] = t.mesh.waterplane_inertia_m4;
                [t.mesh.waterplane_area_m2, ix, iy].map(|x| rho_g * x)
            },
        })
    }

    /// The same body in water of density `rho_kg_m3`: every coefficient scaled by
    /// `ρ / ρ_table` (the BEM's forces are linear in the density; the draft's change with
    /// the density is not modelled).
    pub fn for_density(&self, rho_kg_m3: f64) -> Self {
        let r = rho_kg_m3 / self.table_density_kg_m3;
        let scale_matrix = |m: [[f64; DOF]; DOF]| m.map(|row| row.map(|x| x * r));
        let mut out = self.clone();
        out.added_mass_inf = scale_matrix(self.added_mass_inf);
        out.stiffness = scale_matrix(self.stiffness);
        out.waterplane = self.waterplane.map(|x| x * r);
        for row in out.excitation.iter_mut().flatten() {
            *row = row.map(|(re, im)| (re * r, im * r));
        }
        for memory in &mut out.memories {
            for block in &mut memory.blocks {
                match block {
                    Block::Real { c, .. } => *c *= r,
                    Block::Pair { c, .. } => *c = c.map(|x| x * r),
                }
            }
        }
        out.table_density_kg_m3 = rho_kg_m3;
        out
    }

    /// Infinite-frequency added mass, about the centre of mass (kg, kg·m, kg·m²).
    pub fn added_mass_inf(&self) -> [[f64; DOF]; DOF] {
        self.added_mass_inf
    }

    /// The hydrostatic stiffness the table was made with (N/m, N, N·m/rad).
    pub fn stiffness(&self) -> [[f64; DOF]; DOF] {
        self.stiffness
    }

    /// The radiation memory for a fixed step `dt_s`, at rest.
    pub fn memory(&self, dt_s: f64) -> RadiationMemory {
        let blocks: Vec<(usize, usize, Discrete)> = self
            .memories
            .iter()
            .flat_map(|m| {
                m.blocks
                    .iter()
                    .map(move |b| (m.force_dof, m.velocity_dof, Discrete::new(*b, dt_s)))
            })
            .collect();
        RadiationMemory {
            states: vec![[0.0; 2]; blocks.len()],
            blocks,
        }
    }

    /// The excitation the clip does not already give (body frame, per m of amplitude), for
    /// each wave component, at the table's headings extended to the full circle:
    /// `[component][heading k · Δβ, k = 0 .. 2(n−1)][dof]`.
    pub fn remainders(&self, components: &[WaveComponent]) -> Vec<Vec<[(f32, f32); DOF]>> {
        components
            .iter()
            .map(|c| self.remainder(f64::from(c.omega_rad_s), f64::from(c.wavenumber_rad_m)))
            .collect()
    }

    fn remainder(&self, omega: f64, k: f64) -> Vec<[(f32, f32); DOF]> {
        let w = &self.omega_rad_s;
        let (lo, hi) = (w[0], w[w.len() - 1]);
        // Below the grid the remainder is held at its value at the lowest frequency; above
        // it the table's excitation is held (the clip's excess is still taken off).
        let at = omega.clamp(lo, hi);
        let i = w.partition_point(|x| *x <= at).clamp(1, w.len() - 1) - 1;
        let f = (at - w[i]) / (w[i + 1] - w[i]);
        let k_at = if omega < lo {
            wavenumber(lo, self.table_depth_m)
        } else {
            k
        };
        let half = self.heading_rad.len();
        (0..2 * (half - 1))
            .map(|h| {
                let (src, sign) = if h < half {
                    (h, [1.0; DOF])
                } else {
                    (2 * (half - 1) - h, MIRROR_XOZ)
                };
                let beta = h as f64 * PI / (half - 1) as f64;
                let clip = self.clip(k_at, beta);
                std::array::from_fn(|d| {
                    let a = self.excitation[i][src][d];
                    let b = self.excitation[i + 1][src][d];
                    let re = sign[d] * (a.0 + f * (b.0 - a.0)) - clip[d].0;
                    let im = sign[d] * (a.1 + f * (b.1 - a.1)) - clip[d].1;
                    (re as f32, im as f32)
                })
            })
            .collect()
    }

    /// The linearised clip's force per unit wave amplitude at heading `beta` (rad, body
    /// frame) and wavenumber `k`: the waterplane stiffness times the tangent plane's heave
    /// 1, roll `∂η/∂y = ik sin β` and pitch `−∂η/∂x = −ik cos β`.
    fn clip(&self, k: f64, beta: f64) -> [(f64, f64); DOF] {
        let [area, ix, iy] = self.waterplane;
        [
            (0.0, 0.0),
            (0.0, 0.0),
            (area, 0.0),
            (0.0, ix * k * beta.sin()),
            (0.0, -iy * k * beta.cos()),
            (0.0, 0.0),
        ]
    }
}

/// Splits a real-modal matrix into its 1 × 1 and 2 × 2 blocks.
fn modal_blocks(a: &[Vec<f64>], b: &[f64], c: &[f64]) -> Result<Vec<Block>, String> {
    let n = a.len();
    if b.len() != n || c.len() != n || a.iter().any(|row| row.len() != n) {
        return Err(format!("A, B, C of sizes {n}×{n}, {n}, {n}"));
    }
    let mut blocks = Vec::new();
    let mut i = 0;
    while i < n {
        let sigma = a[i][i];
        if sigma >= 0.0 {
            return Err(format!("an unstable pole (real part {sigma})"));
        }
        if i + 1 < n && a[i][i + 1] != 0.0 {
            let omega = a[i][i + 1];
            if (a[i + 1][i] + omega).abs() > 1e-9 * omega.abs() || a[i + 1][i + 1] != sigma {
                return Err(format!("rows {i}, {} are not a modal pair", i + 1));
            }
            blocks.push(Block::Pair {
                sigma,
                omega,
                b: [b[i], b[i + 1]],
                c: [c[i], c[i + 1]],
            });
            i += 2;
        } else {
            blocks.push(Block::Real {
                sigma,
                b: b[i],
                c: c[i],
            });
            i += 1;
        }
    }
    Ok(blocks)
}

/// A block discretised for a step: `x ← Φ x + Γ u`, `y = c · x`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Discrete {
    phi: [[f64; 2]; 2],
    gamma: [f64; 2],
    c: [f64; 2],
}

impl Discrete {
    fn new(block: Block, dt: f64) -> Self {
        match block {
            Block::Real { sigma, b, c } => {
                let e = (sigma * dt).exp();
                Self {
                    phi: [[e, 0.0], [0.0, 0.0]],
                    gamma: [b * (e - 1.0) / sigma, 0.0],
                    c: [c, 0.0],
                }
            }
            Block::Pair { sigma, omega, b, c } => {
                let e = (sigma * dt).exp();
                let (s, co) = (omega * dt).sin_cos();
                let phi = [[e * co, e * s], [-e * s, e * co]];
                // Γ = M⁻¹ (Φ − I) b, M⁻¹ = (σ I − ω J) / (σ² + ω²), J = [[0, 1], [−1, 0]].
                let d = [
                    (phi[0][0] - 1.0) * b[0] + phi[0][1] * b[1],
                    phi[1][0] * b[0] + (phi[1][1] - 1.0) * b[1],
                ];
                let n = sigma * sigma + omega * omega;
                let gamma = [
                    (sigma * d[0] - omega * d[1]) / n,
                    (omega * d[0] + sigma * d[1]) / n,
                ];
                Self { phi, gamma, c }
            }
        }
    }
}

/// The state of a body's radiation memory.
#[derive(Clone, Debug, PartialEq)]
pub struct RadiationMemory {
    blocks: Vec<(usize, usize, Discrete)>,
    states: Vec<[f64; 2]>,
}

impl RadiationMemory {
    /// Advances every state by one step with the body-frame velocity `nu` (m/s, rad/s)
    /// held over it, and returns the memory force `−μ` at its end (N, N·m, body frame).
    /// With rapier's symplectic Euler, the velocity at the start of a step is the mean
    /// velocity of the step before, so this is the force at the step's start time.
    pub fn step(&mut self, nu: [f64; DOF]) -> [f64; DOF] {
        let mut force = [0.0; DOF];
        for ((i, j, d), x) in self.blocks.iter().zip(&mut self.states) {
            let u = nu[*j];
            *x = [
                d.phi[0][0] * x[0] + d.phi[0][1] * x[1] + d.gamma[0] * u,
                d.phi[1][0] * x[0] + d.phi[1][1] * x[1] + d.gamma[1] * u,
            ];
            force[*i] -= d.c[0] * x[0] + d.c[1] * x[1];
        }
        force
    }
}

/// The remainders of [`PotentialFlow::remainders`] interpolated (linearly, complex) to the
/// heading of each component in the body frame, `direction − yaw_rad` (rad), into `out`.
pub fn at_heading(
    components: &[WaveComponent],
    remainders: &[Vec<[(f32, f32); DOF]>],
    yaw_rad: f32,
    out: &mut Vec<[(f32, f32); DOF]>,
) {
    out.clear();
    out.extend(components.iter().zip(remainders).map(|(c, table)| {
        let n = table.len();
        let beta = f64::from(c.direction_rad - yaw_rad).rem_euclid(TAU);
        let pos = beta / TAU * n as f64;
        let k0 = (pos.floor() as usize) % n;
        let frac = (pos - pos.floor()) as f32;
        let (a, b) = (&table[k0], &table[(k0 + 1) % n]);
        std::array::from_fn(|d| {
            (
                a[d].0 + frac * (b[d].0 - a[d].0),
                a[d].1 + frac * (b[d].1 - a[d].1),
            )
        })
    }));
}

/// Excitation remainder on a body (body frame, N and N·m): per component of amplitude `a`,
/// `a Re(X e^{iθ})` with `X` from [`at_heading`] and `(cos θ, sin θ)` the component's phase
/// at the centre of mass ([`crate::waves::WaveClock::phases_at`]).
pub fn excitation(
    components: &[WaveComponent],
    at_heading: &[[(f32, f32); DOF]],
    phases: &[(f32, f32)],
) -> [f32; DOF] {
    let mut f = [0.0f32; DOF];
    for ((c, x), (cos_t, sin_t)) in components.iter().zip(at_heading).zip(phases) {
        for d in 0..DOF {
            f[d] += c.amplitude_m * (x[d].0 * cos_t - x[d].1 * sin_t);
        }
    }
    f
}
