//! The aPad's navigation estimate from noisy GPS and IMU, as the controllers see it.
//!
//! Per world axis (east, north) a two-state Kalman filter `[p, v]` is driven by the IMU's
//! measured acceleration and corrected by GPS position fixes. Heading comes from the IMU's
//! attitude solution and yaw rate from its gyro, both with white noise. Speeds in the body
//! frame follow as `[u v]ᵀ = R(ψ̃)ᵀ v̂`, `r̃` = gyro. Sensor faults scale the noise or drop
//! a sensor for a while (no GPS: dead reckoning; no IMU: last heading, zero acceleration).

use lagoon_fields::FieldError;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use lagoon_engine::rapier3d::math::{Rotation, Vector};
use lagoon_engine::rng::StreamRng;

/// Heading of a rotation: angle of body x projected on the horizontal, from east,
/// counter-clockwise (rad).
pub fn heading_rad(rotation: Rotation) -> f32 {
    let x = rotation * Vector::X;
    x.y.atan2(x.x)
}

/// Noise and rates of the aPad's navigation sensors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NavNoise {
    /// GPS position noise, standard deviation per axis (m). *assumed*: RTK-grade 0.03 m.
    pub gps_std_m: f32,
    /// GPS fix rate (Hz). *assumed*
    pub gps_rate_hz: f32,
    /// Accelerometer noise per horizontal axis (m/s²). *assumed*
    pub accel_std_m_s2: f32,
    /// Heading noise (rad). *assumed* (≈ 0.6°)
    pub heading_std_rad: f32,
    /// Gyro yaw-rate noise (rad/s). *assumed*
    pub gyro_std_rad_s: f32,
}

impl Default for NavNoise {
    fn default() -> Self {
        Self {
            gps_std_m: 0.03,
            gps_rate_hz: 10.0,
            accel_std_m_s2: 0.05,
            heading_std_rad: 0.01,
            gyro_std_rad_s: 0.005,
        }
    }
}

impl NavNoise {
    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let non_negative = [
            ("gps_std_m", self.gps_std_m),
            ("accel_std_m_s2", self.accel_std_m_s2),
            ("heading_std_rad", self.heading_std_rad),
            ("gyro_std_rad_s", self.gyro_std_rad_s),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(FieldError::new(
                    name,
                    format!("a finite standard deviation ≥ 0, got {v}"),
                ));
            }
        }
        if !(self.gps_rate_hz.is_finite() && (0.1..=100.0).contains(&self.gps_rate_hz)) {
            return Err(FieldError::new(
                "gps_rate_hz",
                format!("a rate in [0.1, 100] Hz, got {}", self.gps_rate_hz),
            ));
        }
        Ok(())
    }
}

/// What the sensors see this step (ground truth, world frame), fed to [`Navigation::update`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrueMotion {
    /// Horizontal position (m).
    pub position_m: [f32; 2],
    /// Horizontal velocity over ground (m/s).
    pub velocity_m_s: [f32; 2],
    /// Heading: angle of body x from east, counter-clockwise (rad).
    pub heading_rad: f32,
    /// Yaw rate about the body z axis (rad/s).
    pub yaw_rate_rad_s: f32,
}

/// The navigation estimate.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NavEstimate {
    /// Position (m, world).
    pub position_m: [f32; 2],
    /// Velocity over ground (m/s, world).
    pub velocity_m_s: [f32; 2],
    /// Heading (rad).
    pub heading_rad: f32,
    /// Body-frame speeds `[u v r]` (m/s, m/s, rad/s).
    pub nu: [f32; 3],
}

/// Sensor faults in force (see [`crate::faults`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorHealth {
    /// GPS delivers no fixes until this time (s).
    pub gps_dropout_until_s: f64,
    /// IMU delivers nothing until this time (s).
    pub imu_dropout_until_s: f64,
    /// Multiplier on GPS noise.
    pub gps_noise_scale: f32,
    /// Multiplier on IMU noise.
    pub imu_noise_scale: f32,
    /// The water-speed log delivers nothing until this time (s).
    pub speed_log_dropout_until_s: f64,
    /// Multiplier on the water-speed log's noise.
    pub speed_log_noise_scale: f32,
    /// The docking camera's frames are black until this time (s).
    pub camera_dropout_until_s: f64,
}

impl Default for SensorHealth {
    fn default() -> Self {
        Self {
            gps_dropout_until_s: f64::NEG_INFINITY,
            imu_dropout_until_s: f64::NEG_INFINITY,
            gps_noise_scale: 1.0,
            imu_noise_scale: 1.0,
            speed_log_dropout_until_s: f64::NEG_INFINITY,
            speed_log_noise_scale: 1.0,
            camera_dropout_until_s: f64::NEG_INFINITY,
        }
    }
}

/// Kalman filter of one axis, state `[p, v]`, covariance `[[p00 p01] [p01 p11]]`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct AxisFilter {
    p: f32,
    v: f32,
    cov: [f32; 3],
}

impl AxisFilter {
    fn new(p: f32) -> Self {
        Self {
            p,
            v: 0.0,
            cov: [1.0, 0.0, 0.25],
        }
    }

    fn predict(&mut self, a: f32, dt: f32, accel_var: f32) {
        self.p += self.v * dt + 0.5 * a * dt * dt;
        self.v += a * dt;
        let [p00, p01, p11] = self.cov;
        let (dt2, dt3, dt4) = (dt * dt, dt * dt * dt, dt * dt * dt * dt);
        self.cov = [
            p00 + 2.0 * dt * p01 + dt2 * p11 + accel_var * dt4 / 4.0,
            p01 + dt * p11 + accel_var * dt3 / 2.0,
            p11 + accel_var * dt2,
        ];
    }

    fn correct(&mut self, z: f32, var: f32) {
        let [p00, p01, p11] = self.cov;
        let s = p00 + var;
        let (k0, k1) = (p00 / s, p01 / s);
        let innovation = z - self.p;
        self.p += k0 * innovation;
        self.v += k1 * innovation;
        self.cov = [(1.0 - k0) * p00, (1.0 - k0) * p01, p11 - k1 * p01];
    }
}

/// The navigation filter of one aPad.
#[derive(Clone, Debug)]
pub struct Navigation {
    noise: NavNoise,
    rng: StreamRng,
    axes: [AxisFilter; 2],
    last_velocity: Option<[f32; 2]>,
    heading_rad: f32,
    yaw_rate_rad_s: f32,
    since_fix_s: f32,
    estimate: NavEstimate,
}

impl Navigation {
    /// A filter initialised at `start` (taken as a first, exact fix).
    pub fn new(noise: NavNoise, rng: StreamRng, start: &TrueMotion) -> Self {
        let axes = [
            AxisFilter::new(start.position_m[0]),
            AxisFilter::new(start.position_m[1]),
        ];
        let estimate = NavEstimate {
            position_m: start.position_m,
            heading_rad: start.heading_rad,
            ..Default::default()
        };
        Self {
            noise,
            rng,
            axes,
            last_velocity: None,
            heading_rad: start.heading_rad,
            yaw_rate_rad_s: 0.0,
            since_fix_s: 0.0,
            estimate,
        }
    }

    /// The latest estimate.
    pub fn estimate(&self) -> &NavEstimate {
        &self.estimate
    }

    fn gauss(&mut self) -> f32 {
        StandardNormal.sample(&mut self.rng)
    }

    /// Advances the filter by `dt_s` at time `t_s` with the sensors reading `truth`.
    pub fn update(
        &mut self,
        truth: &TrueMotion,
        health: &SensorHealth,
        t_s: f64,
        dt_s: f32,
    ) -> NavEstimate {
        let imu_ok = t_s >= health.imu_dropout_until_s;
        let gps_ok = t_s >= health.gps_dropout_until_s;
        let imu_scale = health.imu_noise_scale;
        let accel_std = (self.noise.accel_std_m_s2 * imu_scale).max(1e-4);
        let true_accel = match self.last_velocity {
            Some(v0) => [
                (truth.velocity_m_s[0] - v0[0]) / dt_s,
                (truth.velocity_m_s[1] - v0[1]) / dt_s,
            ],
            None => [0.0; 2],
        };
        self.last_velocity = Some(truth.velocity_m_s);
        let accel = if imu_ok {
            let n = [self.gauss(), self.gauss()];
            [
                true_accel[0] + accel_std * n[0],
                true_accel[1] + accel_std * n[1],
            ]
        } else {
            [0.0; 2]
        };
        // Without an IMU the acceleration is unknown: model it as large process noise.
        let accel_var = if imu_ok { accel_std * accel_std } else { 0.5 };
        for (axis, a) in self.axes.iter_mut().zip(accel) {
            axis.predict(a, dt_s, accel_var);
        }
        if imu_ok {
            let (nh, nr) = (self.gauss(), self.gauss());
            self.heading_rad = truth.heading_rad + self.noise.heading_std_rad * imu_scale * nh;
            self.yaw_rate_rad_s = truth.yaw_rate_rad_s + self.noise.gyro_std_rad_s * imu_scale * nr;
        }
        self.since_fix_s += dt_s;
        if gps_ok && self.since_fix_s >= 1.0 / self.noise.gps_rate_hz - 1e-6 {
            self.since_fix_s = 0.0;
            let std = (self.noise.gps_std_m * health.gps_noise_scale).max(1e-3);
            for k in 0..2 {
                let z = truth.position_m[k] + std * self.gauss();
                self.axes[k].correct(z, std * std);
            }
        }
        let v = [self.axes[0].v, self.axes[1].v];
        let (s, c) = self.heading_rad.sin_cos();
        self.estimate = NavEstimate {
            position_m: [self.axes[0].p, self.axes[1].p],
            velocity_m_s: v,
            heading_rad: self.heading_rad,
            nu: [
                c * v[0] + s * v[1],
                -s * v[0] + c * v[1],
                self.yaw_rate_rad_s,
            ],
        };
        self.estimate
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lagoon_engine::rng::RngStreams;

    #[test]
    fn estimate_tracks_a_moving_point_with_small_speed_error() {
        let start = TrueMotion {
            position_m: [0.0, 0.0],
            velocity_m_s: [0.4, -0.2],
            heading_rad: 0.5,
            yaw_rate_rad_s: 0.0,
        };
        let mut nav = Navigation::new(
            NavNoise::default(),
            RngStreams::new(1).stream("nav"),
            &start,
        );
        let (mut err_v, mut n) = (0.0f32, 0);
        for k in 0..3000 {
            let t = k as f32 * 0.01;
            let truth = TrueMotion {
                position_m: [0.4 * t, -0.2 * t],
                ..start
            };
            let e = nav.update(&truth, &SensorHealth::default(), f64::from(t), 0.01);
            if k > 1000 {
                err_v += (e.velocity_m_s[0] - 0.4).abs() + (e.velocity_m_s[1] + 0.2).abs();
                n += 2;
                assert!((e.position_m[0] - 0.4 * t).abs() < 0.1);
            }
        }
        let mean = err_v / n as f32;
        assert!(mean > 0.0 && mean < 0.03, "{mean}");
    }
}
