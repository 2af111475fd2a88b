//! Wind: a mean velocity plus seeded gusts, and the drag it exerts on emerged areas.

use lagoon_fields::FieldError;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::rng::StreamRng;

/// The wind section of a scenario's world.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindSpec {
    /// Mean speed at the water surface (m/s).
    pub speed_m_s: f32,
    /// Direction the wind blows towards, degrees counter-clockwise from east.
    pub direction_deg: f32,
    /// Standard deviation of each horizontal gust component (m/s).
    pub gust_std_m_s: f32,
    /// Correlation time of the gusts (s).
    pub gust_time_s: f32,
    /// Air density (kg/m³).
    pub air_density_kg_m3: f32,
}

impl Default for WindSpec {
    fn default() -> Self {
        Self {
            speed_m_s: 0.0,
            direction_deg: 0.0,
            gust_std_m_s: 0.0,
            gust_time_s: 5.0,
            air_density_kg_m3: 1.225,
        }
    }
}

/// Largest accepted mean wind speed (m/s).
pub const MAX_WIND_M_S: f32 = 40.0;

impl WindSpec {
    /// Checks ranges; returns the offending field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.speed_m_s.is_finite() && (0.0..=MAX_WIND_M_S).contains(&self.speed_m_s)) {
            return Err(FieldError::new(
                "speed_m_s",
                format!("a speed in [0, {MAX_WIND_M_S}] m/s, got {}", self.speed_m_s),
            ));
        }
        if !self.direction_deg.is_finite() {
            return Err(FieldError::new(
                "direction_deg",
                format!("a finite angle, got {}", self.direction_deg),
            ));
        }
        if !(self.gust_std_m_s.is_finite()
            && (0.0..=MAX_WIND_M_S / 2.0).contains(&self.gust_std_m_s))
        {
            return Err(FieldError::new(
                "gust_std_m_s",
                format!(
                    "a gust level in [0, {}] m/s, got {}",
                    MAX_WIND_M_S / 2.0,
                    self.gust_std_m_s
                ),
            ));
        }
        if !(self.gust_time_s.is_finite() && self.gust_time_s > 0.0) {
            return Err(FieldError::new(
                "gust_time_s",
                format!("a positive time, got {}", self.gust_time_s),
            ));
        }
        if !(self.air_density_kg_m3.is_finite() && (0.5..=2.0).contains(&self.air_density_kg_m3)) {
            return Err(FieldError::new(
                "air_density_kg_m3",
                format!(
                    "a density in [0.5, 2] kg/m³, got {}",
                    self.air_density_kg_m3
                ),
            ));
        }
        Ok(())
    }
}

/// The wind state: mean plus an Ornstein–Uhlenbeck gust per horizontal axis.
#[derive(Clone, Debug)]
pub struct Wind {
    spec: WindSpec,
    gust_m_s: [f32; 2],
    rng: StreamRng,
}

impl Wind {
    /// The wind of `spec`, gusts drawn from `rng` (the `"wind"` stream).
    pub fn new(spec: WindSpec, rng: StreamRng) -> Self {
        Self {
            spec,
            gust_m_s: [0.0; 2],
            rng,
        }
    }

    /// Advances the gusts by `dt_s` (exact OU discretisation, stationary std `gust_std_m_s`).
    pub fn advance(&mut self, dt_s: f32) {
        if self.spec.gust_std_m_s == 0.0 && self.gust_m_s == [0.0; 2] {
            return;
        }
        let decay = (-dt_s / self.spec.gust_time_s).exp();
        let noise = self.spec.gust_std_m_s * (1.0 - decay * decay).sqrt();
        for g in &mut self.gust_m_s {
            let n: f32 = StandardNormal.sample(&mut self.rng);
            *g = *g * decay + noise * n;
        }
    }

    /// The wind's parameters now.
    pub fn spec(&self) -> WindSpec {
        self.spec
    }

    /// New parameters from now on; the gusts keep their state and relax to the new level.
    pub fn set_spec(&mut self, spec: WindSpec) {
        self.spec = spec;
    }

    /// Air velocity over the water now (m/s, world east/north).
    pub fn velocity_m_s(&self) -> [f32; 2] {
        let (s, c) = self.spec.direction_deg.to_radians().sin_cos();
        [
            self.spec.speed_m_s * c + self.gust_m_s[0],
            self.spec.speed_m_s * s + self.gust_m_s[1],
        ]
    }

    /// Air density (kg/m³).
    pub fn air_density_kg_m3(&self) -> f32 {
        self.spec.air_density_kg_m3
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::RngStreams;

    #[test]
    fn gusts_have_the_requested_spread_around_the_mean() {
        let spec = WindSpec {
            speed_m_s: 8.0,
            direction_deg: 90.0,
            gust_std_m_s: 1.5,
            gust_time_s: 2.0,
            ..WindSpec::default()
        };
        spec.validate().unwrap();
        let mut wind = Wind::new(spec, RngStreams::new(3).stream("wind"));
        let (mut sum, mut sum_sq, n) = (0.0f64, 0.0f64, 200_000);
        for _ in 0..n {
            wind.advance(0.05);
            let v = f64::from(wind.velocity_m_s()[1]);
            sum += v;
            sum_sq += v * v;
        }
        let mean = sum / f64::from(n);
        let std = (sum_sq / f64::from(n) - mean * mean).sqrt();
        assert!((mean - 8.0).abs() < 0.15, "mean {mean}");
        assert!((std - 1.5).abs() < 0.15, "std {std}");
    }
}
