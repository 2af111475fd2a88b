//! Changes of the world's conditions during a run — sea state, wind, current, sun — each
//! ramped linearly from what it is when the change starts to its target over `ramp_s`.
//!
//! The sea stays one wavefield throughout: a sea-state change cross-fades the components
//! of the sea it starts from (amplitudes × `√(1 − α)`) with those of the target sea
//! (× `√α`, drawn from their own seeded stream), `α` rising from 0 to 1 over the ramp, so
//! `Hs² = (1 − α) Hs₀² + α Hs₁²` and no component's phase jumps. The renderer draws the
//! same components (both sets while the ramp lasts). Wind blends its mean velocity vector
//! and gust level, the current its velocity at every point, the sun its azimuth and
//! elevation (as numbers: 0° → 360° circles once).

use lagoon_fields::FieldError;
use serde::{Deserialize, Serialize};

use crate::config::SunSpec;
use crate::current::{Current, CurrentSpec};
use crate::waves::{WaveComponent, WaveSpec, Wavefield};
use crate::wind::WindSpec;

/// One change of the world's conditions (a scenario timeline's `set:`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum WorldChange {
    /// A new sea state (see [`WaveSpec`]).
    Sea(WaveSpec),
    /// New wind (see [`WindSpec`]).
    Wind(WindSpec),
    /// A new current (see [`CurrentSpec`]; grid files relative to the scenario file).
    Current(CurrentSpec),
    /// The sun moves to this azimuth and elevation (degrees; below 0 is night).
    Sun(SunSpec),
}

impl WorldChange {
    /// What the change sets, for logs and errors.
    pub fn name(&self) -> &'static str {
        match self {
            WorldChange::Sea(_) => "sea",
            WorldChange::Wind(_) => "wind",
            WorldChange::Current(_) => "current",
            WorldChange::Sun(_) => "sun",
        }
    }
}

/// A linear ramp in simulated time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ramp {
    /// When it starts (s).
    pub start_s: f64,
    /// How long it lasts (s); 0 = a step.
    pub duration_s: f64,
}

impl Ramp {
    /// How far along the ramp `t_s` is, 0 at the start to 1 at its end.
    pub fn fraction(&self, t_s: f64) -> f32 {
        if self.duration_s <= 0.0 {
            return if t_s >= self.start_s { 1.0 } else { 0.0 };
        }
        ((t_s - self.start_s) / self.duration_s).clamp(0.0, 1.0) as f32
    }

    /// Whether the ramp has ended at `t_s`.
    pub fn ended(&self, t_s: f64) -> bool {
        t_s >= self.start_s + self.duration_s
    }
}

/// A sea-state cross-fade in progress.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SeaFade {
    pub from: Vec<WaveComponent>,
    pub to: Vec<WaveComponent>,
    pub ramp: Ramp,
}

impl SeaFade {
    /// The wavefield at fraction `alpha` of the fade: both component sets, scaled so the
    /// variance blends linearly.
    pub fn field(&self, alpha: f32, water_depth_m: f32) -> Wavefield {
        let scaled = |set: &[WaveComponent], gain: f32| {
            set.iter()
                .map(|c| WaveComponent {
                    amplitude_m: c.amplitude_m * gain,
                    ..*c
                })
                .collect::<Vec<_>>()
        };
        let components = if alpha >= 1.0 {
            self.to.clone()
        } else {
            let mut all = scaled(&self.from, (1.0 - alpha).sqrt());
            all.extend(scaled(&self.to, alpha.sqrt()));
            all
        };
        Wavefield::from_components(components, water_depth_m)
    }
}

/// A wind change in progress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WindFade {
    pub from: WindSpec,
    pub to: WindSpec,
    pub ramp: Ramp,
}

impl WindFade {
    /// The wind at fraction `alpha`: mean velocity vectors, gust levels and times, and air
    /// densities blended linearly.
    pub fn spec(&self, alpha: f32) -> WindSpec {
        let lerp = |a: f32, b: f32| a + (b - a) * alpha;
        let vector = |w: &WindSpec| {
            let (s, c) = w.direction_deg.to_radians().sin_cos();
            [w.speed_m_s * c, w.speed_m_s * s]
        };
        let (a, b) = (vector(&self.from), vector(&self.to));
        let (x, y) = (lerp(a[0], b[0]), lerp(a[1], b[1]));
        let direction_deg = if x.hypot(y) > 1e-6 {
            y.atan2(x).to_degrees()
        } else {
            self.to.direction_deg
        };
        WindSpec {
            speed_m_s: x.hypot(y),
            direction_deg,
            gust_std_m_s: lerp(self.from.gust_std_m_s, self.to.gust_std_m_s),
            gust_time_s: lerp(self.from.gust_time_s, self.to.gust_time_s),
            air_density_kg_m3: lerp(self.from.air_density_kg_m3, self.to.air_density_kg_m3),
        }
    }
}

/// A current change in progress: the velocity blends from `from`'s to the world's current.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CurrentFade {
    pub from: Current,
    pub ramp: Ramp,
}

/// A sun move in progress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SunFade {
    pub from: SunSpec,
    pub to: SunSpec,
    pub ramp: Ramp,
}

impl SunFade {
    pub fn spec(&self, alpha: f32) -> SunSpec {
        let lerp = |a: f32, b: f32| a + (b - a) * alpha;
        SunSpec {
            azimuth_deg: lerp(self.from.azimuth_deg, self.to.azimuth_deg),
            elevation_deg: lerp(self.from.elevation_deg, self.to.elevation_deg),
        }
    }
}

/// Every change in progress.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Transitions {
    pub sea: Option<SeaFade>,
    pub wind: Option<WindFade>,
    pub current: Option<CurrentFade>,
    pub sun: Option<SunFade>,
}

/// Checks a change's own ranges before the world takes it; returns the field (from the
/// change) and what was expected.
pub fn validate_change(change: &WorldChange) -> Result<(), FieldError> {
    match change {
        WorldChange::Sea(spec) => spec.validate().map_err(|e| e.within("Sea")),
        WorldChange::Wind(spec) => spec.validate().map_err(|e| e.within("Wind")),
        WorldChange::Current(spec) => spec.validate().map_err(|e| e.within("Current")),
        WorldChange::Sun(sun) => {
            if sun.azimuth_deg.is_finite()
                && sun.elevation_deg.is_finite()
                && sun.elevation_deg.abs() <= 90.0
            {
                Ok(())
            } else {
                Err(FieldError::new(
                    "Sun",
                    "a finite azimuth and an elevation in [−90, 90] degrees",
                ))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn component(amplitude_m: f32, omega_rad_s: f32) -> WaveComponent {
        WaveComponent {
            amplitude_m,
            omega_rad_s,
            wavenumber_rad_m: omega_rad_s * omega_rad_s / 9.81,
            direction_rad: 0.3,
            phase_rad: 1.0,
        }
    }

    #[test]
    fn a_sea_fade_blends_the_variance_linearly_and_ends_on_the_target() {
        let fade = SeaFade {
            from: vec![component(0.1, 2.0), component(0.05, 3.0)],
            to: vec![component(0.4, 1.0)],
            ramp: Ramp {
                start_s: 10.0,
                duration_s: 100.0,
            },
        };
        let hs = |c: &[WaveComponent]| Wavefield::from_components(c.to_vec(), 5.0);
        let (hs0, hs1) = (
            hs(&fade.from).significant_height_m(),
            hs(&fade.to).significant_height_m(),
        );
        for alpha in [0.0, 0.25, 0.5, 0.9] {
            let blended = fade.field(alpha, 5.0).significant_height_m();
            let expected = ((1.0 - alpha) * hs0 * hs0 + alpha * hs1 * hs1).sqrt();
            assert!(
                (blended - expected).abs() < 1e-5,
                "α {alpha}: Hs {blended} vs {expected}"
            );
        }
        assert_eq!(fade.field(1.0, 5.0).components(), &fade.to[..]);
        assert_eq!(fade.ramp.fraction(60.0), 0.5);
        assert_eq!(fade.ramp.fraction(0.0), 0.0);
        assert_eq!(fade.ramp.fraction(500.0), 1.0);
    }

    #[test]
    fn wind_blends_its_vector_not_its_heading() {
        let east = WindSpec {
            speed_m_s: 10.0,
            direction_deg: 0.0,
            ..WindSpec::default()
        };
        let west = WindSpec {
            direction_deg: 180.0,
            ..east
        };
        let north = WindSpec {
            direction_deg: 90.0,
            ..east
        };
        let half = |from, to| {
            WindFade {
                from,
                to,
                ramp: Ramp {
                    start_s: 0.0,
                    duration_s: 1.0,
                },
            }
            .spec(0.5)
        };
        assert!(half(east, west).speed_m_s < 1e-4, "opposite winds cancel");
        let ne = half(east, north);
        assert!((ne.speed_m_s - 10.0 / 2f32.sqrt()).abs() < 1e-4);
        assert!((ne.direction_deg - 45.0).abs() < 1e-3);
    }

    #[test]
    fn the_sun_circles_through_its_azimuth_numbers() {
        let fade = SunFade {
            from: SunSpec {
                azimuth_deg: 0.0,
                elevation_deg: 20.0,
            },
            to: SunSpec {
                azimuth_deg: 360.0,
                elevation_deg: 12.0,
            },
            ramp: Ramp {
                start_s: 0.0,
                duration_s: 1.0,
            },
        };
        let half = fade.spec(0.5);
        assert_eq!((half.azimuth_deg, half.elevation_deg), (180.0, 16.0));
    }
}
