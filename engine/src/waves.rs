//! The one wavefield: a superposition of linear (Airy) wave components.
//!
//! Physics and renderer share it: the renderer reads [`Wavefield::components`]
//! and [`WaveClock::temporal_phases`] and evaluates exactly the same sums.
//!
//! Component `i` contributes, at horizontal world position `(x, y)` (ENU, m) and time `t` (s),
//!
//! ```text
//! θ_i = k_i (x cos β_i + y sin β_i) − ψ_i(t),    ψ_i(t) = ω_i t − φ_i
//! η   = Σ a_i cos θ_i                                     (elevation, m)
//! u_h = Σ a_i ω_i F_h,i(z) cos θ_i (cos β_i, sin β_i)     (horizontal orbital velocity)
//! w   = Σ a_i ω_i F_v,i(z) sin θ_i                        (vertical orbital velocity)
//! ```
//!
//! with `F_h = cosh k(z+h) / sinh kh`, `F_v = sinh k(z+h) / sinh kh` over water depth `h`
//! (deep-water `e^{kz}` when `kh > 10`) and the dispersion relation `ω² = g k tanh kh`.

use lagoon_fields::FieldError;
use std::f64::consts::TAU;

use rand::Rng;
use serde::{Deserialize, Serialize};
use wide::f32x8;

use crate::rng::StreamRng;

/// Standard gravity (m/s²), used by the dispersion relation and hydrostatics.
pub const GRAVITY_M_S2: f32 = 9.81;

/// One linear wave component.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WaveComponent {
    /// Amplitude `a` (m): half the crest-to-trough height.
    pub amplitude_m: f32,
    /// Angular frequency `ω` (rad/s).
    pub omega_rad_s: f32,
    /// Wavenumber `k` (rad/m), from the dispersion relation at the scenario depth.
    pub wavenumber_rad_m: f32,
    /// Direction of travel `β` (rad), counter-clockwise from east (+x).
    pub direction_rad: f32,
    /// Phase `φ` (rad).
    pub phase_rad: f32,
}

/// Directional energy spectrum of an irregular sea.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Spectrum {
    /// Pierson–Moskowitz: a fully developed sea.
    PiersonMoskowitz,
    /// JONSWAP with peak enhancement `gamma` (1 = Pierson–Moskowitz, 3.3 typical fetch-limited).
    Jonswap { gamma: f32 },
}

/// What the sea looks like, as written in a scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub enum WaveSpec {
    /// Flat water.
    #[default]
    Calm,
    /// One regular Airy wave.
    Regular {
        /// Crest-to-trough height (m).
        height_m: f32,
        /// Period (s).
        period_s: f32,
        /// Direction of travel, degrees counter-clockwise from east.
        direction_deg: f32,
    },
    /// An irregular sea sampled from a spectrum with seeded phases and directions.
    Irregular {
        /// Significant wave height `Hs = 4 √m0` (m).
        hs_m: f32,
        /// Peak period `Tp` (s).
        tp_s: f32,
        /// Mean direction of travel, degrees counter-clockwise from east.
        direction_deg: f32,
        /// Directional spreading exponent `s` of `cos^{2s}((β − β̄)/2)`; 0 = long-crested.
        #[serde(default = "default_spreading")]
        spreading_s: f32,
        /// Number of components.
        #[serde(default = "default_components")]
        components: usize,
        /// Spectral shape.
        #[serde(default = "default_spectrum")]
        spectrum: Spectrum,
    },
}

impl WaveSpec {
    /// How many components the wavefield of this spec has (the renderer draws at most
    /// 64).
    pub fn component_count(&self) -> usize {
        match self {
            WaveSpec::Calm => 0,
            WaveSpec::Regular { .. } => 1,
            WaveSpec::Irregular { components, .. } => *components,
        }
    }
}

fn default_spreading() -> f32 {
    10.0
}
fn default_components() -> usize {
    32
}
fn default_spectrum() -> Spectrum {
    Spectrum::Jonswap { gamma: 3.3 }
}

/// Limits outside which a wave specification is rejected.
pub mod limits {
    /// Largest accepted wave height (m): beyond it a 3-D lagoon model is meaningless.
    pub const MAX_HEIGHT_M: f32 = 15.0;
    /// Shortest accepted period (s).
    pub const MIN_PERIOD_S: f32 = 0.3;
    /// Longest accepted period (s).
    pub const MAX_PERIOD_S: f32 = 30.0;
    /// Most components accepted.
    pub const MAX_COMPONENTS: usize = 512;
    /// Steepest accepted sea, `Hs / L_p` (or `H / L` for a regular wave), with `L` the
    /// deep-water wavelength `g T² / 2π` of the peak (or only) period: the Stokes breaking
    /// limit. Steeper linear seas throw bodies out of the water (issue 17 measured an aPad
    /// at z = 2682 m under Hs 2 m, Tp 0.3 s).
    pub const MAX_STEEPNESS: f32 = 1.0 / 7.0;
    /// Fewest physics steps accepted per period of the shortest wave component:
    /// `dt ≤ T_min / 20`.
    pub const STEPS_PER_SHORTEST_PERIOD: f32 = 20.0;
    /// The band irregular components are drawn on, as multiples of the peak frequency
    /// `ωp = 2π / Tp`: every component's period lies in `(Tp / 3, 2 Tp]`.
    pub const IRREGULAR_BAND: (f64, f64) = (0.5, 3.0);
}

/// Deep-water wavelength `L = g T² / 2π` (m) of period `period_s` (s).
pub fn deep_water_wavelength_m(period_s: f32) -> f32 {
    GRAVITY_M_S2 * period_s * period_s / std::f32::consts::TAU
}

impl WaveSpec {
    /// The significant wave height the spec asks for, `4 √m0` (m): 0 in calm water, `√2 H`
    /// for a regular wave of height `H`, `hs_m` for an irregular sea.
    pub fn significant_height_m(&self) -> f32 {
        match self {
            Self::Calm => 0.0,
            Self::Regular { height_m, .. } => std::f32::consts::SQRT_2 * height_m,
            Self::Irregular { hs_m, .. } => *hs_m,
        }
    }

    /// Shortest period of the components the spec builds (s), `None` in calm water: the
    /// period of a regular wave, `Tp / 3` for an irregular sea (its components are drawn
    /// below `3 ωp`, [`limits::IRREGULAR_BAND`]).
    pub fn shortest_period_s(&self) -> Option<f32> {
        match *self {
            Self::Calm => None,
            Self::Regular { period_s, .. } => Some(period_s),
            Self::Irregular { tp_s, .. } => Some(tp_s / limits::IRREGULAR_BAND.1 as f32),
        }
    }

    /// Longest physics step that resolves this sea (s): `T_min / 20` with `T_min` from
    /// [`Self::shortest_period_s`]; `None` (no limit) in calm water.
    pub fn max_time_step_s(&self) -> Option<f32> {
        self.shortest_period_s()
            .map(|t| t / limits::STEPS_PER_SHORTEST_PERIOD)
    }

    /// Checks a physics step `dt_s` (s) against [`Self::max_time_step_s`]; the error says
    /// what is allowed.
    pub fn check_time_step(&self, dt_s: f32) -> Result<(), String> {
        match (self.shortest_period_s(), self.max_time_step_s()) {
            (Some(t_min), Some(max)) if dt_s > max => Err(format!(
                "a time step ≤ T_min / {} = {max} s, where T_min = {t_min} s is the shortest \
                 wave period of `world.waves` ({}), got {dt_s}",
                limits::STEPS_PER_SHORTEST_PERIOD,
                match self {
                    Self::Irregular { .. } => "Tp / 3: the irregular components reach 3 ωp",
                    _ => "the regular wave's period",
                }
            )),
            _ => Ok(()),
        }
    }

    /// Checks ranges and the steepness limit [`limits::MAX_STEEPNESS`]; returns the
    /// offending field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let check_height = |field: &'static str, h: f32| {
            if !(h.is_finite() && (0.0..=limits::MAX_HEIGHT_M).contains(&h)) {
                return Err(FieldError::new(
                    field,
                    format!("a wave height in [0, {}] m, got {h}", limits::MAX_HEIGHT_M),
                ));
            }
            Ok(())
        };
        let check_period = |field: &'static str, t: f32| {
            if !(t.is_finite() && (limits::MIN_PERIOD_S..=limits::MAX_PERIOD_S).contains(&t)) {
                return Err(FieldError::new(
                    field,
                    format!(
                        "a period in [{}, {}] s, got {t}",
                        limits::MIN_PERIOD_S,
                        limits::MAX_PERIOD_S
                    ),
                ));
            }
            Ok(())
        };
        let check_steepness = |field: &'static str, ratio: &str, h: f32, t: f32| {
            let wavelength = deep_water_wavelength_m(t);
            if h / wavelength > limits::MAX_STEEPNESS {
                return Err(FieldError::new(
                    field,
                    format!(
                        "a steepness {ratio} ≤ 1/7 (L = g T² / 2π = {wavelength} m at T = {t} s, \
                         so a height ≤ {} m), got {ratio} = {}",
                        wavelength * limits::MAX_STEEPNESS,
                        h / wavelength
                    ),
                ));
            }
            Ok(())
        };
        let check_finite = |field: &'static str, v: f32| {
            if !v.is_finite() {
                return Err(FieldError::new(field, format!("a finite number, got {v}")));
            }
            Ok(())
        };
        match *self {
            WaveSpec::Calm => Ok(()),
            WaveSpec::Regular {
                height_m,
                period_s,
                direction_deg,
            } => {
                check_height("height_m", height_m)?;
                check_period("period_s", period_s)?;
                check_steepness("height_m", "H / L", height_m, period_s)?;
                check_finite("direction_deg", direction_deg)
            }
            WaveSpec::Irregular {
                hs_m,
                tp_s,
                direction_deg,
                spreading_s,
                components,
                spectrum,
            } => {
                check_height("hs_m", hs_m)?;
                check_period("tp_s", tp_s)?;
                check_steepness("hs_m", "Hs / L_p", hs_m, tp_s)?;
                check_finite("direction_deg", direction_deg)?;
                if !(spreading_s.is_finite() && (0.0..=100.0).contains(&spreading_s)) {
                    return Err(FieldError::new(
                        "spreading_s",
                        format!("a spreading exponent in [0, 100], got {spreading_s}"),
                    ));
                }
                if !(1..=limits::MAX_COMPONENTS).contains(&components) {
                    return Err(FieldError::new(
                        "components",
                        format!(
                            "between 1 and {} components, got {components}",
                            limits::MAX_COMPONENTS
                        ),
                    ));
                }
                if let Spectrum::Jonswap { gamma } = spectrum
                    && !(gamma.is_finite() && (1.0..=10.0).contains(&gamma))
                {
                    return Err(FieldError::new(
                        "gamma",
                        format!("a JONSWAP gamma in [1, 10], got {gamma}"),
                    ));
                }
                Ok(())
            }
        }
    }
}

/// The sea surface: a set of wave components over water of a given depth.
#[derive(Clone, Debug, PartialEq)]
pub struct Wavefield {
    components: Vec<WaveComponent>,
    /// Constants of the point queries, derived from `components`.
    terms: Terms,
    water_depth_m: f32,
}

/// Width of the SIMD blocks the point queries evaluate components in.
const LANES: usize = 8;

/// Per-component constants of the point queries, in blocks of [`LANES`] components
/// (structure of arrays; padding components have zero amplitude).
#[derive(Clone, Debug, PartialEq)]
struct Terms {
    /// `k cos β`, `k sin β` (rad/m).
    kx: Vec<f32x8>,
    ky: Vec<f32x8>,
    /// `a` (m).
    amplitude: Vec<f32x8>,
    /// `a k cos β`, `a k sin β`: slope amplitudes.
    slope_x: Vec<f32x8>,
    slope_y: Vec<f32x8>,
    /// `a ω cos β`, `a ω sin β`, `a ω` (m/s): orbital speed amplitudes.
    orbital_x: Vec<f32x8>,
    orbital_y: Vec<f32x8>,
    orbital: Vec<f32x8>,
    /// `k` (rad/m), `e^{−2kh}` and `1 / (1 − e^{−2kh})` of the finite-depth profile.
    k: Vec<f32x8>,
    e_m2kh: Vec<f32x8>,
    inv_norm: Vec<f32x8>,
}

impl Terms {
    fn new(components: &[WaveComponent], h: f32) -> Self {
        let blocks = components.len().div_ceil(LANES);
        let lane = |f: &dyn Fn(&WaveComponent) -> f32| -> Vec<f32x8> {
            (0..blocks)
                .map(|b| {
                    f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| {
                        components.get(b * LANES + l).map_or(0.0, f)
                    }))
                })
                .collect()
        };
        let e_m2kh = |c: &WaveComponent| (-2.0 * c.wavenumber_rad_m * h).exp();
        Self {
            kx: lane(&|c| c.wavenumber_rad_m * c.direction_rad.cos()),
            ky: lane(&|c| c.wavenumber_rad_m * c.direction_rad.sin()),
            amplitude: lane(&|c| c.amplitude_m),
            slope_x: lane(&|c| c.amplitude_m * c.wavenumber_rad_m * c.direction_rad.cos()),
            slope_y: lane(&|c| c.amplitude_m * c.wavenumber_rad_m * c.direction_rad.sin()),
            orbital_x: lane(&|c| c.amplitude_m * c.omega_rad_s * c.direction_rad.cos()),
            orbital_y: lane(&|c| c.amplitude_m * c.omega_rad_s * c.direction_rad.sin()),
            orbital: lane(&|c| c.amplitude_m * c.omega_rad_s),
            k: lane(&|c| c.wavenumber_rad_m),
            e_m2kh: lane(&e_m2kh),
            inv_norm: lane(&|c| 1.0 / (1.0 - e_m2kh(c)).max(f32::MIN_POSITIVE)),
        }
    }
}

impl Wavefield {
    /// Flat water over `water_depth_m`.
    pub fn calm(water_depth_m: f32) -> Self {
        Self::from_components(Vec::new(), water_depth_m)
    }

    /// Builds the wavefield a specification describes; random phases and directions come
    /// from `rng` (the `"waves"` stream). The spec must have passed [`WaveSpec::validate`].
    pub fn from_spec(spec: &WaveSpec, water_depth_m: f32, rng: &mut StreamRng) -> Self {
        let components = match *spec {
            WaveSpec::Calm => Vec::new(),
            WaveSpec::Regular {
                height_m,
                period_s,
                direction_deg,
            } => {
                let omega = TAU / f64::from(period_s);
                vec![WaveComponent {
                    amplitude_m: height_m / 2.0,
                    omega_rad_s: omega as f32,
                    wavenumber_rad_m: wavenumber(omega, f64::from(water_depth_m)) as f32,
                    direction_rad: direction_deg.to_radians(),
                    phase_rad: 0.0,
                }]
            }
            WaveSpec::Irregular {
                hs_m,
                tp_s,
                direction_deg,
                spreading_s,
                components,
                spectrum,
            } => irregular_components(
                hs_m,
                tp_s,
                direction_deg,
                spreading_s,
                components,
                spectrum,
                water_depth_m,
                rng,
            ),
        };
        Self::from_components(components, water_depth_m)
    }

    /// Builds a wavefield from explicit components (e.g. loaded from a log).
    pub fn from_components(components: Vec<WaveComponent>, water_depth_m: f32) -> Self {
        let terms = Terms::new(&components, water_depth_m);
        Self {
            components,
            terms,
            water_depth_m,
        }
    }

    /// The components, for the renderer and for logs.
    pub fn components(&self) -> &[WaveComponent] {
        &self.components
    }

    /// Water depth `h` used by the dispersion relation and orbital velocity profile (m).
    pub fn water_depth_m(&self) -> f32 {
        self.water_depth_m
    }

    /// Significant wave height of the components, `4 √(Σ a²/2)` (m); +0 in calm water.
    pub fn significant_height_m(&self) -> f32 {
        let m0 = (self.components.iter())
            .map(|c| c.amplitude_m * c.amplitude_m / 2.0)
            .fold(0.0, |a, b| a + b);
        4.0 * m0.sqrt()
    }

    /// The temporal phases at time `t_s`, evaluated once per step and shared by all queries.
    pub fn at_time(&self, t_s: f64) -> WaveClock<'_> {
        let temporal: Vec<(f32, f32)> = self
            .components
            .iter()
            .map(|c| {
                let psi = (f64::from(c.omega_rad_s) * t_s - f64::from(c.phase_rad)).rem_euclid(TAU);
                let (s, c) = psi.sin_cos();
                (c as f32, s as f32)
            })
            .collect();
        let block = |part: fn(&(f32, f32)) -> f32| -> Vec<f32x8> {
            temporal
                .chunks(LANES)
                .map(|chunk| {
                    f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| {
                        chunk.get(l).map_or(0.0, part)
                    }))
                })
                .collect()
        };
        let (cos_psi, sin_psi) = (block(|p| p.0), block(|p| p.1));
        WaveClock {
            field: self,
            temporal,
            cos_psi,
            sin_psi,
        }
    }
}

/// The wavefield frozen at one instant: cheap point queries.
#[derive(Clone, Debug)]
pub struct WaveClock<'a> {
    field: &'a Wavefield,
    /// `(cos ψ_i, sin ψ_i)` per component.
    temporal: Vec<(f32, f32)>,
    /// The same, in SIMD blocks.
    cos_psi: Vec<f32x8>,
    sin_psi: Vec<f32x8>,
}

/// The sea at one point: elevation, surface slope and orbital velocity.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct WaveSample {
    /// Surface elevation `η` above the still-water level (m).
    pub elevation_m: f32,
    /// Surface slope `(∂η/∂x, ∂η/∂y)` (dimensionless).
    pub slope: [f32; 2],
    /// Orbital water velocity at the query depth, world frame (m/s).
    pub orbital_velocity_m_s: [f32; 3],
}

impl WaveSample {
    /// Unit upward normal of the surface, world frame.
    pub fn normal(&self) -> [f32; 3] {
        let [sx, sy] = self.slope;
        let inv = 1.0 / (1.0 + sx * sx + sy * sy).sqrt();
        [-sx * inv, -sy * inv, inv]
    }
}

impl WaveClock<'_> {
    /// `(cos ψ_i, sin ψ_i)` per component, for renderers evaluating the same sum.
    pub fn temporal_phases(&self) -> &[(f32, f32)] {
        &self.temporal
    }

    /// `(cos θ, sin θ)` of block `i` at `(x, y)`, `θ = k·x − ψ`.
    #[inline]
    fn phase(&self, i: usize, x: f32x8, y: f32x8) -> (f32x8, f32x8) {
        let t = &self.field.terms;
        let (sin_kx, cos_kx) = (t.kx[i] * x + t.ky[i] * y).sin_cos();
        let (cos_psi, sin_psi) = (self.cos_psi[i], self.sin_psi[i]);
        (
            cos_kx * cos_psi + sin_kx * sin_psi,
            sin_kx * cos_psi - cos_kx * sin_psi,
        )
    }

    /// `(cos θ_i, sin θ_i)` of every component at `(x, y)` into `out` (cleared first),
    /// `θ = k·x − ψ`: the phases the sums of [`WaveClock::sample`] weigh, for forces
    /// taken per component.
    pub fn phases_at(&self, x: f32, y: f32, out: &mut Vec<(f32, f32)>) {
        out.clear();
        let n = self.temporal.len();
        let (x, y) = (f32x8::splat(x), f32x8::splat(y));
        for i in 0..self.field.terms.k.len() {
            let (cos_t, sin_t) = self.phase(i, x, y);
            let lanes = cos_t.to_array().into_iter().zip(sin_t.to_array());
            out.extend(lanes.take(n - out.len()));
        }
    }

    /// Elevation only (m) at `(x, y)`.
    pub fn elevation_m(&self, x: f32, y: f32) -> f32 {
        let (x, y) = (f32x8::splat(x), f32x8::splat(y));
        let t = &self.field.terms;
        (0..t.k.len())
            .fold(f32x8::ZERO, |acc, i| {
                acc + t.amplitude[i] * self.phase(i, x, y).0
            })
            .reduce_add()
    }

    /// Elevation, slope and orbital velocity at `(x, y)` and depth `z` (m, world z; clamped
    /// to `[−h, 0]`). The depth factors use `cosh k(z+h)/sinh kh = e^{kz} (1 + e^{−2k(z+h)}) /
    /// (1 − e^{−2kh})` (and the sinh analogue) with `e^{−2k(z+h)} = e^{−2kh} / (e^{kz})²`,
    /// which is exact in deep water too.
    pub fn sample(&self, x: f32, y: f32, z: f32) -> WaveSample {
        let h = self.field.water_depth_m;
        let z = f32x8::splat(z.clamp(-h, 0.0));
        let (x, y) = (f32x8::splat(x), f32x8::splat(y));
        let t = &self.field.terms;
        let one = f32x8::splat(1.0);
        let mut acc = [f32x8::ZERO; 6];
        for i in 0..t.k.len() {
            let (cos_t, sin_t) = self.phase(i, x, y);
            let e = (t.k[i] * z).exp();
            let tail = (t.e_m2kh[i] / (e * e).max(f32x8::splat(1e-30))).min(one);
            let norm = e * t.inv_norm[i];
            let horizontal = norm * (one + tail) * cos_t;
            acc[0] += t.amplitude[i] * cos_t;
            acc[1] -= t.slope_x[i] * sin_t;
            acc[2] -= t.slope_y[i] * sin_t;
            acc[3] += t.orbital_x[i] * horizontal;
            acc[4] += t.orbital_y[i] * horizontal;
            acc[5] += t.orbital[i] * norm * (one - tail) * sin_t;
        }
        let [eta, sx, sy, u, v, w] = acc.map(f32x8::reduce_add);
        WaveSample {
            elevation_m: eta,
            slope: [sx, sy],
            orbital_velocity_m_s: [u, v, w],
        }
    }
}

/// Solves the dispersion relation `ω² = g k tanh(k h)` for `k` (rad/m) by Newton's method.
pub fn wavenumber(omega_rad_s: f64, depth_m: f64) -> f64 {
    let g = f64::from(GRAVITY_M_S2);
    let deep = omega_rad_s * omega_rad_s / g;
    // Eckart's approximation as the starting point.
    let mut k = deep / (deep * depth_m).tanh().sqrt();
    for _ in 0..50 {
        let t = (k * depth_m).tanh();
        let f = g * k * t - omega_rad_s * omega_rad_s;
        let df = g * t + g * k * depth_m * (1.0 - t * t);
        let step = f / df;
        k -= step;
        if step.abs() < 1e-12 * k {
            break;
        }
    }
    k
}

/// Spectral density `S(ω)` (m² s) with significant height `hs` and peak frequency `wp`,
/// in the Hs-normalised JONSWAP form (DNV-RP-C205 §3.5.5).
fn spectral_density(omega: f64, hs: f64, wp: f64, spectrum: Spectrum) -> f64 {
    let pm =
        5.0 / 16.0 * hs * hs * wp.powi(4) * omega.powi(-5) * (-1.25 * (omega / wp).powi(-4)).exp();
    match spectrum {
        Spectrum::PiersonMoskowitz => pm,
        Spectrum::Jonswap { gamma } => {
            let gamma = f64::from(gamma);
            let sigma = if omega <= wp { 0.07 } else { 0.09 };
            let r = (-(omega - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp();
            (1.0 - 0.287 * gamma.ln()) * pm * gamma.powf(r)
        }
    }
}

/// Samples `n` components of an irregular sea on `[0.5 ωp, 3 ωp]` ([`limits::IRREGULAR_BAND`]), one random frequency
/// per equal-width bin, one random direction per component from the spreading function,
/// uniform random phases; amplitudes are then scaled so that `4 √m0` equals `hs` exactly.
#[allow(clippy::too_many_arguments)]
fn irregular_components(
    hs: f32,
    tp: f32,
    direction_deg: f32,
    spreading_s: f32,
    n: usize,
    spectrum: Spectrum,
    depth: f32,
    rng: &mut StreamRng,
) -> Vec<WaveComponent> {
    let wp = TAU / f64::from(tp);
    let (lo, hi) = (limits::IRREGULAR_BAND.0 * wp, limits::IRREGULAR_BAND.1 * wp);
    let bin = (hi - lo) / n as f64;
    let mean_dir = f64::from(direction_deg).to_radians();
    let mut comps: Vec<WaveComponent> = (0..n)
        .map(|i| {
            let omega = lo + bin * (i as f64 + rng.random::<f64>());
            let amplitude =
                (2.0 * spectral_density(omega, f64::from(hs), wp, spectrum) * bin).sqrt();
            let direction = mean_dir + sample_spreading(f64::from(spreading_s), rng);
            WaveComponent {
                amplitude_m: amplitude as f32,
                omega_rad_s: omega as f32,
                wavenumber_rad_m: wavenumber(omega, f64::from(depth)) as f32,
                direction_rad: direction.rem_euclid(TAU) as f32,
                phase_rad: (rng.random::<f64>() * TAU) as f32,
            }
        })
        .collect();
    let m0: f64 = comps
        .iter()
        .map(|c| f64::from(c.amplitude_m).powi(2) / 2.0)
        .sum();
    if m0 > 0.0 {
        let scale = f64::from(hs) / (4.0 * m0.sqrt());
        for c in &mut comps {
            c.amplitude_m = (f64::from(c.amplitude_m) * scale) as f32;
        }
    }
    comps
}

/// Draws a direction offset (rad) from `cos^{2s}(Δ/2)` on `(−π, π]` by rejection.
fn sample_spreading(s: f64, rng: &mut StreamRng) -> f64 {
    if s <= 0.0 {
        return 0.0;
    }
    loop {
        let delta = (rng.random::<f64>() * 2.0 - 1.0) * std::f64::consts::PI;
        if rng.random::<f64>() <= (delta / 2.0).cos().powf(2.0 * s) {
            return delta;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::RngStreams;

    #[test]
    fn dispersion_matches_deep_and_shallow_limits() {
        let omega = TAU / 2.0;
        let deep = wavenumber(omega, 1000.0);
        assert!((deep - omega * omega / f64::from(GRAVITY_M_S2)).abs() / deep < 1e-9);
        let shallow = wavenumber(0.05, 1.0);
        assert!((shallow - 0.05 / f64::from(GRAVITY_M_S2).sqrt()).abs() / shallow < 1e-3);
    }

    #[test]
    fn irregular_sea_has_the_requested_hs_and_repeats_per_seed() {
        let spec = WaveSpec::Irregular {
            hs_m: 0.3,
            tp_s: 2.5,
            direction_deg: 30.0,
            spreading_s: 10.0,
            components: 32,
            spectrum: Spectrum::Jonswap { gamma: 3.3 },
        };
        spec.validate().unwrap();
        let a = Wavefield::from_spec(&spec, 5.0, &mut RngStreams::new(1).stream("waves"));
        let b = Wavefield::from_spec(&spec, 5.0, &mut RngStreams::new(1).stream("waves"));
        assert_eq!(a, b);
        assert!((a.significant_height_m() - 0.3).abs() < 1e-4);
        // Time series of elevation: 4·std ≈ Hs.
        let n = 20_000;
        let mean_sq: f64 = (0..n)
            .map(|i| f64::from(a.at_time(f64::from(i) * 0.05).elevation_m(1.0, 2.0)).powi(2))
            .sum::<f64>()
            / f64::from(n);
        let hs_measured = 4.0 * mean_sq.sqrt();
        assert!(
            (hs_measured - 0.3).abs() < 0.03,
            "Hs from time series {hs_measured}"
        );
    }

    #[test]
    fn regular_wave_sample_matches_closed_form() {
        let spec = WaveSpec::Regular {
            height_m: 0.2,
            period_s: 3.0,
            direction_deg: 0.0,
        };
        let field = Wavefield::from_spec(&spec, 100.0, &mut RngStreams::new(0).stream("waves"));
        let c = field.components()[0];
        let (t, x) = (1.3, 2.0f32);
        let s = field.at_time(t).sample(x, 0.0, -0.5);
        let theta = f64::from(c.wavenumber_rad_m * x) - f64::from(c.omega_rad_s) * t;
        assert!((f64::from(s.elevation_m) - 0.1 * theta.cos()).abs() < 1e-5);
        let slope = -0.1 * f64::from(c.wavenumber_rad_m) * theta.sin();
        assert!((f64::from(s.slope[0]) - slope).abs() < 1e-5);
        let decay = (f64::from(c.wavenumber_rad_m) * -0.5).exp() * 0.1 * f64::from(c.omega_rad_s);
        assert!((f64::from(s.orbital_velocity_m_s[0]) - decay * theta.cos()).abs() < 1e-5);
        assert!((f64::from(s.orbital_velocity_m_s[2]) - decay * theta.sin()).abs() < 1e-5);
        assert!(s.normal()[2] > 0.99);
    }

    #[test]
    fn finite_depth_orbital_velocity_matches_the_hyperbolic_form() {
        let h = 3.0f32;
        let omega = 1.5f32;
        let k = wavenumber(f64::from(omega), f64::from(h)) as f32;
        let c = WaveComponent {
            amplitude_m: 0.1,
            omega_rad_s: omega,
            wavenumber_rad_m: k,
            direction_rad: 0.3,
            phase_rad: 0.4,
        };
        let field = Wavefield::from_components(vec![c], h);
        let t = 2.7;
        let clock = field.at_time(t);
        for z in [0.0f32, -0.5, -1.5, -3.0] {
            let s = clock.sample(1.0, -2.0, z);
            let theta =
                f64::from(k) * (0.3f64.cos() - 2.0 * 0.3f64.sin()) - f64::from(omega) * t + 0.4;
            let (k, z, h) = (f64::from(k), f64::from(z), f64::from(h));
            let speed = 0.1 * f64::from(omega);
            let u = speed * (k * (z + h)).cosh() / (k * h).sinh() * theta.cos();
            let w = speed * (k * (z + h)).sinh() / (k * h).sinh() * theta.sin();
            assert!(
                (f64::from(s.orbital_velocity_m_s[0]) - u * 0.3f64.cos()).abs() < 1e-5,
                "z {z}"
            );
            assert!(
                (f64::from(s.orbital_velocity_m_s[1]) - u * 0.3f64.sin()).abs() < 1e-5,
                "z {z}"
            );
            assert!(
                (f64::from(s.orbital_velocity_m_s[2]) - w).abs() < 1e-5,
                "z {z}"
            );
            assert!((f64::from(s.elevation_m) - 0.1 * theta.cos()).abs() < 1e-5);
            assert!((s.elevation_m - clock.elevation_m(1.0, -2.0)).abs() < 1e-6);
        }
    }

    #[test]
    fn spec_significant_height_is_zero_calm_root_two_h_regular_and_hs_irregular() {
        assert_eq!(WaveSpec::Calm.significant_height_m(), 0.0);
        let regular = WaveSpec::Regular {
            height_m: 0.5,
            period_s: 3.0,
            direction_deg: 10.0,
        };
        assert!((regular.significant_height_m() - 0.5 * 2f32.sqrt()).abs() < 1e-6);
        let irregular = WaveSpec::Irregular {
            hs_m: 0.37,
            tp_s: 2.5,
            direction_deg: 0.0,
            spreading_s: 10.0,
            components: 32,
            spectrum: Spectrum::PiersonMoskowitz,
        };
        assert_eq!(irregular.significant_height_m(), 0.37);
        // The spec's figure is the one the wavefield it builds has (4 √m0).
        for spec in [WaveSpec::Calm, regular, irregular] {
            let field = Wavefield::from_spec(&spec, 5.0, &mut RngStreams::new(2).stream("waves"));
            assert!(
                (field.significant_height_m() - spec.significant_height_m()).abs() < 1e-5,
                "{spec:?}"
            );
        }
    }

    #[test]
    fn invalid_specs_are_rejected() {
        let bad = WaveSpec::Irregular {
            hs_m: 50.0,
            tp_s: 5.0,
            direction_deg: 0.0,
            spreading_s: 0.0,
            components: 32,
            spectrum: Spectrum::PiersonMoskowitz,
        };
        assert_eq!(bad.validate().unwrap_err().path, "hs_m");
        let nan = WaveSpec::Regular {
            height_m: f32::NAN,
            period_s: 2.0,
            direction_deg: 0.0,
        };
        assert_eq!(nan.validate().unwrap_err().path, "height_m");
    }

    fn irregular(hs_m: f32, tp_s: f32) -> WaveSpec {
        WaveSpec::Irregular {
            hs_m,
            tp_s,
            direction_deg: 0.0,
            spreading_s: 10.0,
            components: 32,
            spectrum: Spectrum::Jonswap { gamma: 3.3 },
        }
    }

    /// Issue 17's seas that blew the simulation up are refused on their height, and the
    /// limit sits at Hs / L_p = 1/7 of the deep-water peak wavelength.
    #[test]
    fn seas_steeper_than_one_seventh_are_refused() {
        for (hs, tp) in [(2.0, 0.3), (0.5, 0.3), (15.0, 2.2)] {
            let FieldError {
                path: field,
                expected,
            } = irregular(hs, tp).validate().unwrap_err();
            assert_eq!(field, "hs_m", "Hs {hs} Tp {tp}");
            assert!(expected.contains("Hs / L_p ≤ 1/7"), "{expected}");
        }
        let lp = deep_water_wavelength_m(2.2);
        assert!((lp - 7.5567).abs() < 1e-3, "{lp}");
        irregular(lp / 7.0 * 0.999, 2.2).validate().unwrap();
        assert!(irregular(lp / 7.0 * 1.001, 2.2).validate().is_err());
        let regular = |height_m| WaveSpec::Regular {
            height_m,
            period_s: 1.0,
            direction_deg: 0.0,
        };
        regular(0.2).validate().unwrap();
        let FieldError {
            path: field,
            expected,
        } = regular(0.3).validate().unwrap_err();
        assert_eq!(field, "height_m");
        assert!(expected.contains("H / L ≤ 1/7"), "{expected}");
    }

    /// The step limit is T_min / 20 of the components actually built: every irregular
    /// component's period is at least Tp / 3.
    #[test]
    fn the_time_step_must_resolve_the_shortest_wave_period() {
        let spec = irregular(0.15, 2.2);
        assert_eq!(spec.shortest_period_s(), Some(2.2 / 3.0));
        let max = spec.max_time_step_s().unwrap();
        assert!((max - 2.2 / 60.0).abs() < 1e-7, "{max}");
        for seed in 0..5 {
            let field =
                Wavefield::from_spec(&spec, 3.0, &mut RngStreams::new(seed).stream("waves"));
            let shortest = field
                .components()
                .iter()
                .map(|c| TAU as f32 / c.omega_rad_s)
                .fold(f32::INFINITY, f32::min);
            assert!(
                shortest >= spec.shortest_period_s().unwrap() * 0.9999,
                "{shortest}"
            );
        }
        spec.check_time_step(0.01).unwrap();
        spec.check_time_step(max).unwrap();
        let refused = spec.check_time_step(0.1).unwrap_err();
        assert!(
            refused.contains("T_min / 20") && refused.contains("got 0.1"),
            "{refused}"
        );
        let regular = WaveSpec::Regular {
            height_m: 0.1,
            period_s: 1.0,
            direction_deg: 0.0,
        };
        assert_eq!(regular.max_time_step_s(), Some(0.05));
        assert!(regular.check_time_step(0.06).is_err());
        assert_eq!(WaveSpec::Calm.max_time_step_s(), None);
        WaveSpec::Calm.check_time_step(0.1).unwrap();
    }
}
