//! The aPad's water-speed sensor — a Doppler velocity log (DVL) measuring the hull's
//! velocity through the water in the body frame — and the current estimate built from it,
//! which the through-water speed control uses (`Primitive::VelocityThroughWater`).
//!
//! The estimate is what the aPad knows of the current: the navigation's velocity over
//! ground minus the log's velocity through the water, rotated to the world by the
//! estimated heading and low-pass filtered. While the log is out (a `SensorDropout` fault),
//! the estimate holds its last value: a current that changes then goes unnoticed, as it
//! would on the robot. Nothing here reads the world; the fleet hands the log the true
//! through-water velocity it measures.

use lagoon_fields::FieldError;
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use lagoon_engine::rng::StreamRng;

use crate::navigation::NavEstimate;

/// Noise, bias and rate of the log, and the time constant of the current estimate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeedLogSpec {
    /// White noise on each body axis (m/s, 1σ). Default 0.02 (a small DVL near the
    /// surface).
    pub noise_std_m_s: f32,
    /// Constant bias on surge and sway (m/s). Default none.
    pub bias_m_s: (f32, f32),
    /// Readings per second (Hz). Default 5.
    pub rate_hz: f32,
    /// Time constant of the current estimate's low-pass filter (s). Default 5.
    pub current_time_constant_s: f32,
}

impl Default for SpeedLogSpec {
    fn default() -> Self {
        Self {
            noise_std_m_s: 0.02,
            bias_m_s: (0.0, 0.0),
            rate_hz: 5.0,
            current_time_constant_s: 5.0,
        }
    }
}

impl SpeedLogSpec {
    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.noise_std_m_s.is_finite() && (0.0..=1.0).contains(&self.noise_std_m_s)) {
            return Err(FieldError::new(
                "noise_std_m_s",
                format!(
                    "a standard deviation in [0, 1] m/s, got {}",
                    self.noise_std_m_s
                ),
            ));
        }
        let (bu, bv) = self.bias_m_s;
        if !(bu.is_finite() && bv.is_finite() && bu.abs() <= 0.5 && bv.abs() <= 0.5) {
            return Err(FieldError::new(
                "bias_m_s",
                format!("biases within ±0.5 m/s, got ({bu}, {bv})"),
            ));
        }
        if !(self.rate_hz.is_finite() && (0.1..=100.0).contains(&self.rate_hz)) {
            return Err(FieldError::new(
                "rate_hz",
                format!("a rate in [0.1, 100] Hz, got {}", self.rate_hz),
            ));
        }
        let tau = self.current_time_constant_s;
        if !(tau.is_finite() && (0.1..=1000.0).contains(&tau)) {
            return Err(FieldError::new(
                "current_time_constant_s",
                format!("a time constant in [0.1, 1000] s, got {tau}"),
            ));
        }
        Ok(())
    }
}

/// The log and the current estimate of one aPad.
#[derive(Clone, Debug)]
pub struct SpeedLog {
    spec: SpeedLogSpec,
    rng: StreamRng,
    since_reading_s: f32,
    /// Estimated current (m/s, world east/north); `None` before the first reading.
    current_m_s: Option<[f32; 2]>,
}

impl SpeedLog {
    pub fn new(spec: SpeedLogSpec, rng: StreamRng) -> Self {
        Self {
            spec,
            rng,
            // The first reading is taken at the first update.
            since_reading_s: f32::INFINITY,
            current_m_s: None,
        }
    }

    /// Advances by `dt_s`. When a reading is due and the log `healthy`, it measures
    /// `through_water_m_s` (the hull's true velocity through the water, body frame
    /// `[u v]`, m/s) with bias and its noise times `noise_scale`, and the current estimate moves towards what the
    /// navigation estimate `nav` implies.
    pub fn update(
        &mut self,
        through_water_m_s: [f32; 2],
        nav: &NavEstimate,
        healthy: bool,
        noise_scale: f32,
        dt_s: f32,
    ) {
        self.since_reading_s += dt_s;
        let period_s = 1.0 / self.spec.rate_hz;
        if !healthy || self.since_reading_s < period_s - 1e-6 {
            return;
        }
        let elapsed_s = self.since_reading_s.min(period_s);
        self.since_reading_s = 0.0;
        let std = self.spec.noise_std_m_s * noise_scale;
        let noise: [f32; 2] = [
            self.rng.sample(StandardNormal),
            self.rng.sample(StandardNormal),
        ];
        let measured = [
            through_water_m_s[0] + self.spec.bias_m_s.0 + std * noise[0],
            through_water_m_s[1] + self.spec.bias_m_s.1 + std * noise[1],
        ];
        let (s, c) = nav.heading_rad.sin_cos();
        let sample = [
            nav.velocity_m_s[0] - (c * measured[0] - s * measured[1]),
            nav.velocity_m_s[1] - (s * measured[0] + c * measured[1]),
        ];
        self.current_m_s = Some(match self.current_m_s {
            None => sample,
            Some(old) => {
                let alpha = 1.0 - (-elapsed_s / self.spec.current_time_constant_s).exp();
                [
                    old[0] + alpha * (sample[0] - old[0]),
                    old[1] + alpha * (sample[1] - old[1]),
                ]
            }
        });
    }

    /// The estimated current (m/s, world east/north); zero before the first reading.
    pub fn current_estimate_m_s(&self) -> [f32; 2] {
        self.current_m_s.unwrap_or([0.0; 2])
    }

    /// The estimated velocity through the water, body frame `[u v r]` (m/s, m/s, rad/s):
    /// the navigation's velocity over ground less the estimated current.
    pub fn through_water(&self, nav: &NavEstimate) -> [f32; 3] {
        let [cx, cy] = self.current_estimate_m_s();
        let (s, c) = nav.heading_rad.sin_cos();
        [
            nav.nu[0] - (c * cx + s * cy),
            nav.nu[1] - (-s * cx + c * cy),
            nav.nu[2],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lagoon_engine::rng::RngStreams;

    fn nav(velocity_m_s: [f32; 2], heading_rad: f32) -> NavEstimate {
        let (s, c) = heading_rad.sin_cos();
        let [vx, vy] = velocity_m_s;
        NavEstimate {
            position_m: [0.0; 2],
            velocity_m_s,
            heading_rad,
            nu: [c * vx + s * vy, -s * vx + c * vy, 0.0],
        }
    }

    #[test]
    fn the_estimate_converges_to_the_current_and_holds_through_a_dropout() {
        let spec = SpeedLogSpec {
            noise_std_m_s: 0.0,
            ..SpeedLogSpec::default()
        };
        let mut log = SpeedLog::new(spec, RngStreams::new(3).stream("log"));
        // Heading north-east at 0.3 m/s through a 0.2 m/s current to the east.
        let heading = std::f32::consts::FRAC_PI_4;
        let (s, c) = heading.sin_cos();
        let ground = [0.3 * c + 0.2, 0.3 * s];
        // Through the water in the body frame: (ground − current) rotated into the body.
        let through = [0.3, 0.0];
        for _ in 0..500 {
            log.update(through, &nav(ground, heading), true, 1.0, 0.01);
        }
        let [cx, cy] = log.current_estimate_m_s();
        assert!((cx - 0.2).abs() < 1e-4 && cy.abs() < 1e-4, "({cx}, {cy})");
        let est = log.through_water(&nav(ground, heading));
        assert!(
            (est[0] - 0.3).abs() < 1e-4 && est[1].abs() < 1e-4,
            "{est:?}"
        );
        // The log fails and the hull now reads a different water speed: nothing changes.
        for _ in 0..500 {
            log.update([0.0, 0.5], &nav(ground, heading), false, 1.0, 0.01);
        }
        assert_eq!(log.current_estimate_m_s(), [cx, cy]);
    }

    #[test]
    fn a_bias_shifts_the_current_estimate_by_the_rotated_bias() {
        let spec = SpeedLogSpec {
            noise_std_m_s: 0.0,
            bias_m_s: (0.05, 0.0),
            ..SpeedLogSpec::default()
        };
        let mut log = SpeedLog::new(spec, RngStreams::new(3).stream("log"));
        // Heading north, at rest in still water.
        for _ in 0..500 {
            log.update(
                [0.0, 0.0],
                &nav([0.0; 2], std::f32::consts::FRAC_PI_2),
                true,
                1.0,
                0.01,
            );
        }
        let [cx, cy] = log.current_estimate_m_s();
        // The log reads 0.05 m/s forward (north): the water seems to flow south.
        assert!(cx.abs() < 1e-5 && (cy + 0.05).abs() < 1e-5, "({cx}, {cy})");
    }
}
