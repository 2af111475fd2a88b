//! Water currents: uniform, with a depth profile, or a gridded 2-D field, optionally
//! modulated by a tidal cycle.

use lagoon_fields::FieldError;
use std::f64::consts::TAU;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::grid::{Grid2, GridError};

/// Spatial shape of the current, as written in a scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub enum CurrentField {
    /// Still water.
    #[default]
    None,
    /// The same horizontal velocity everywhere (m/s, world east/north).
    Uniform { velocity_m_s: (f32, f32) },
    /// A surface velocity scaled by a piecewise-linear factor of depth: `profile` lists
    /// `(depth_m, factor)` pairs with increasing depth (m below the surface); the factor is
    /// held constant beyond the first and last pairs.
    Profile {
        surface_velocity_m_s: (f32, f32),
        profile: Vec<(f32, f32)>,
    },
    /// A gridded field: CSV with columns `x_m,y_m,u_m_s,v_m_s` (see [`crate::grid`]); the
    /// path is relative to the scenario file. Depth-uniform.
    Grid { file: String },
}

/// A tidal cycle: the current is multiplied by `cos(2π t / period_s + phase)`, so it
/// reverses every half period.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tide {
    /// Period of the cycle (s); 44 712 s for the semidiurnal M2 tide.
    pub period_s: f32,
    /// Phase at t = 0 (degrees).
    #[serde(default)]
    pub phase_deg: f32,
}

/// The current section of a scenario's world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CurrentSpec {
    #[serde(default)]
    pub field: CurrentField,
    #[serde(default)]
    pub tide: Option<Tide>,
}

/// Largest accepted current speed (m/s).
pub const MAX_CURRENT_M_S: f32 = 5.0;

impl CurrentSpec {
    /// Checks ranges; returns the offending field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let check = |field: &'static str, (x, y): (f32, f32)| {
            if !(x.is_finite() && y.is_finite() && x.hypot(y) <= MAX_CURRENT_M_S) {
                return Err(FieldError::new(
                    field,
                    format!("a velocity of at most {MAX_CURRENT_M_S} m/s, got ({x}, {y})"),
                ));
            }
            Ok(())
        };
        match &self.field {
            CurrentField::None | CurrentField::Grid { .. } => {}
            CurrentField::Uniform { velocity_m_s } => check("velocity_m_s", *velocity_m_s)?,
            CurrentField::Profile {
                surface_velocity_m_s,
                profile,
            } => {
                check("surface_velocity_m_s", *surface_velocity_m_s)?;
                let increasing = profile.windows(2).all(|w| w[0].0 < w[1].0);
                let finite = profile
                    .iter()
                    .all(|(d, f)| d.is_finite() && f.is_finite() && *d >= 0.0 && f.abs() <= 2.0);
                if profile.is_empty() || !increasing || !finite {
                    return Err(FieldError::new(
                        "profile",
                        "a non-empty list of (depth_m ≥ 0, factor in [−2, 2]) with increasing depth",
                    ));
                }
            }
        }
        if let Some(tide) = self.tide
            && !(tide.period_s.is_finite() && tide.period_s > 0.0 && tide.phase_deg.is_finite())
        {
            return Err(FieldError::new(
                "tide",
                format!("a positive period, got {} s", tide.period_s),
            ));
        }
        Ok(())
    }
}

/// The current, ready for queries.
#[derive(Clone, Debug, PartialEq)]
pub struct Current {
    shape: Shape,
    tide: Option<Tide>,
}

#[derive(Clone, Debug, PartialEq)]
enum Shape {
    None,
    Uniform([f32; 2]),
    Profile([f32; 2], Vec<(f32, f32)>),
    Grid(Grid2),
    /// `(1 − α)` of one current plus `α` of another (a change frozen part way).
    Blend(Box<Current>, Box<Current>, f32),
}

impl Current {
    /// Builds the current of `spec`; grid files are resolved against `base_dir`.
    pub fn from_spec(spec: &CurrentSpec, base_dir: &Path) -> Result<Self, GridError> {
        let shape = match &spec.field {
            CurrentField::None => Shape::None,
            CurrentField::Uniform {
                velocity_m_s: (x, y),
            } => Shape::Uniform([*x, *y]),
            CurrentField::Profile {
                surface_velocity_m_s: (x, y),
                profile,
            } => Shape::Profile([*x, *y], profile.clone()),
            CurrentField::Grid { file } => {
                Shape::Grid(Grid2::from_csv(&base_dir.join(file), &["u_m_s", "v_m_s"])?)
            }
        };
        Ok(Self {
            shape,
            tide: spec.tide,
        })
    }

    /// Still water.
    pub fn none() -> Self {
        Self {
            shape: Shape::None,
            tide: None,
        }
    }

    /// `(1 − alpha)` of `from` plus `alpha` of `to`, at every point and time.
    pub fn blend(from: Current, to: Current, alpha: f32) -> Self {
        Self {
            shape: Shape::Blend(Box::new(from), Box::new(to), alpha),
            tide: None,
        }
    }

    /// Horizontal water velocity (m/s, world frame) at `(x, y)`, depth `z` (m, ≤ 0) and time `t_s`.
    pub fn velocity_m_s(&self, x: f32, y: f32, z: f32, t_s: f64) -> [f32; 2] {
        let [u, v] = match &self.shape {
            Shape::None => return [0.0, 0.0],
            Shape::Blend(from, to, alpha) => {
                let (a, b) = (
                    from.velocity_m_s(x, y, z, t_s),
                    to.velocity_m_s(x, y, z, t_s),
                );
                [a[0] + (b[0] - a[0]) * alpha, a[1] + (b[1] - a[1]) * alpha]
            }
            Shape::Uniform(v) => *v,
            Shape::Profile(v, profile) => {
                let f = profile_factor(profile, -z.min(0.0));
                [v[0] * f, v[1] * f]
            }
            Shape::Grid(grid) => [grid.sample(0, x, y), grid.sample(1, x, y)],
        };
        let tide = self.tide.map_or(1.0, |tide| {
            (TAU * t_s / f64::from(tide.period_s) + f64::from(tide.phase_deg).to_radians()).cos()
                as f32
        });
        [u * tide, v * tide]
    }
}

fn profile_factor(profile: &[(f32, f32)], depth: f32) -> f32 {
    match profile.iter().position(|(d, _)| *d > depth) {
        Some(0) => profile[0].1,
        None => profile[profile.len() - 1].1,
        Some(i) => {
            let ((d0, f0), (d1, f1)) = (profile[i - 1], profile[i]);
            f0 + (f1 - f0) * (depth - d0) / (d1 - d0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_and_tide() {
        let spec = CurrentSpec {
            field: CurrentField::Profile {
                surface_velocity_m_s: (0.4, 0.0),
                profile: vec![(0.0, 1.0), (2.0, 0.5)],
            },
            tide: Some(Tide {
                period_s: 100.0,
                phase_deg: 0.0,
            }),
        };
        spec.validate().unwrap();
        let c = Current::from_spec(&spec, Path::new(".")).unwrap();
        assert!((c.velocity_m_s(0.0, 0.0, -1.0, 0.0)[0] - 0.3).abs() < 1e-6);
        assert!((c.velocity_m_s(0.0, 0.0, -5.0, 0.0)[0] - 0.2).abs() < 1e-6);
        assert!((c.velocity_m_s(0.0, 0.0, 0.0, 50.0)[0] + 0.4).abs() < 1e-5);
    }

    #[test]
    fn rejects_bad_profiles_and_speeds() {
        let fast = CurrentSpec {
            field: CurrentField::Uniform {
                velocity_m_s: (9.0, 0.0),
            },
            tide: None,
        };
        assert_eq!(fast.validate().unwrap_err().path, "velocity_m_s");
        let unordered = CurrentSpec {
            field: CurrentField::Profile {
                surface_velocity_m_s: (0.1, 0.0),
                profile: vec![(2.0, 1.0), (1.0, 0.5)],
            },
            tide: None,
        };
        assert_eq!(unordered.validate().unwrap_err().path, "profile");
    }
}
