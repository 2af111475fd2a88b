//! The aMussel's variable buoyancy engine: a piston that changes the displaced volume by up
//! to ±[`AMUSSEL_PISTON_MAX_M3`], moved by a rate-limited motor, with modes Sink, Surface and
//! Hover(depth) (a PID depth controller on the piston). Pure: the fleet feeds it the depth and
//! hands the piston volume to the world as ballast.

use serde::{Deserialize, Serialize};

use crate::geometry::AMUSSEL_PISTON_MAX_M3;

/// What the buoyancy engine is asked to do.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum BuoyancyMode {
    /// Piston fully in: negatively buoyant, sinks to and rests on the seabed.
    Sink,
    /// Piston fully out: floats with the cap above the water.
    Surface,
    /// Hold the depth (m below the still-water surface, of the aMussel frame origin).
    Hover {
        /// Depth set point (m, positive down).
        depth_m: f32,
    },
}

/// Buoyancy engine parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BuoyancyEngineParams {
    /// Piston rate limit (m³/s). *assumed*: 20 mL/s, 35 s for a full stroke.
    pub rate_m3_s: f32,
    /// Motor power while the piston moves (W). *assumed*
    pub motor_w: f32,
    /// Depth controller: piston volume per metre of depth error (m³/m). *assumed*
    pub kp_m3_per_m: f32,
    /// Piston volume per m/s of depth rate (m³·s/m). *assumed*
    pub kd_m3_s_per_m: f32,
    /// Piston volume per m·s of integrated depth error (m³/(m·s)). *assumed*
    pub ki_m3_per_m_s: f32,
    /// Piston volume that makes the node neutral when submerged (m³), the hover feedforward.
    pub neutral_m3: f32,
}

impl Default for BuoyancyEngineParams {
    fn default() -> Self {
        Self {
            rate_m3_s: 20e-6,
            motor_w: 2.0,
            kp_m3_per_m: 0.25e-3,
            kd_m3_s_per_m: 0.6e-3,
            ki_m3_per_m_s: 0.01e-3,
            neutral_m3: crate::hulls::amussel_neutral_piston_m3(1025.0),
        }
    }
}

/// The buoyancy engine's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuoyancyEngine {
    /// Parameters.
    pub params: BuoyancyEngineParams,
    /// Current mode.
    pub mode: BuoyancyMode,
    piston_m3: f32,
    integral_m3: f32,
    moving: bool,
    motor_energy_j: f64,
}

impl BuoyancyEngine {
    /// An engine in `mode` with the piston at the mode's end stop (or neutral for Hover).
    pub fn new(params: BuoyancyEngineParams, mode: BuoyancyMode) -> Self {
        let piston_m3 = match mode {
            BuoyancyMode::Sink => -AMUSSEL_PISTON_MAX_M3,
            BuoyancyMode::Surface => AMUSSEL_PISTON_MAX_M3,
            BuoyancyMode::Hover { .. } => params.neutral_m3,
        };
        Self {
            params,
            mode,
            piston_m3,
            integral_m3: 0.0,
            moving: false,
            motor_energy_j: 0.0,
        }
    }

    /// Changes the mode (the hover integrator restarts).
    pub fn set_mode(&mut self, mode: BuoyancyMode) {
        if mode != self.mode {
            self.integral_m3 = 0.0;
        }
        self.mode = mode;
    }

    /// Piston displaced volume (m³), in ±[`AMUSSEL_PISTON_MAX_M3`].
    pub fn piston_m3(&self) -> f32 {
        self.piston_m3
    }

    /// Whether the piston moved in the last step.
    pub fn moving(&self) -> bool {
        self.moving
    }

    /// Motor energy used so far (J, simulated time).
    pub fn motor_energy_j(&self) -> f64 {
        self.motor_energy_j
    }

    /// Advances by `dt_s` given the measured depth (m, positive down) and depth rate (m/s,
    /// positive sinking). Returns the motor energy used in this step (J).
    pub fn step(&mut self, depth_m: f32, depth_rate_m_s: f32, dt_s: f32) -> f32 {
        let p = &self.params;
        let target = match self.mode {
            BuoyancyMode::Sink => -AMUSSEL_PISTON_MAX_M3,
            BuoyancyMode::Surface => AMUSSEL_PISTON_MAX_M3,
            BuoyancyMode::Hover { depth_m: set } => {
                let e = depth_m - set;
                let room = AMUSSEL_PISTON_MAX_M3;
                self.integral_m3 =
                    (self.integral_m3 + p.ki_m3_per_m_s * e * dt_s).clamp(-room, room);
                p.neutral_m3
                    + p.kp_m3_per_m * e
                    + p.kd_m3_s_per_m * depth_rate_m_s
                    + self.integral_m3
            }
        }
        .clamp(-AMUSSEL_PISTON_MAX_M3, AMUSSEL_PISTON_MAX_M3);
        let max_step = p.rate_m3_s * dt_s;
        let delta = (target - self.piston_m3).clamp(-max_step, max_step);
        self.piston_m3 += delta;
        self.moving = delta.abs() > 1e-12;
        let energy = if self.moving {
            p.motor_w * dt_s * delta.abs() / max_step
        } else {
            0.0
        };
        self.motor_energy_j += f64::from(energy);
        energy
    }
}
