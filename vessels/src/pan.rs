//! The Kinect pan mechanism: a rate-limited servo turning the camera mount about the
//! vertical axis through [`crate::geometry::PAN_PIVOT`] to look over any dock.
//!
//! Angle 0 looks over dock 0 (the bow), `π/2` over dock 1, ... The cable-limited range is
//! `[0, 3π/2]`: there is no wrap, so dock 3 → dock 0 turns the long way.

use std::f32::consts::FRAC_PI_2;

use serde::{Deserialize, Serialize};

/// Pan servo parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PanParams {
    /// Rate limit (rad/s). *assumed*: 60°/s, a quarter turn in 1.5 s.
    pub rate_rad_s: f32,
    /// Angle below which the mount counts as arrived (rad).
    pub tolerance_rad: f32,
}

impl Default for PanParams {
    fn default() -> Self {
        Self {
            rate_rad_s: std::f32::consts::FRAC_PI_3,
            tolerance_rad: 0.005,
        }
    }
}

/// Range of the pan angle (rad).
pub const PAN_RANGE_RAD: [f32; 2] = [0.0, 3.0 * FRAC_PI_2];

/// The pan servo's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PanServo {
    /// Parameters.
    pub params: PanParams,
    angle_rad: f32,
    target_rad: f32,
}

impl PanServo {
    /// A mount looking over `dock`.
    pub fn new(params: PanParams, dock: usize) -> Self {
        let a = Self::dock_angle(dock);
        Self {
            params,
            angle_rad: a,
            target_rad: a,
        }
    }

    fn dock_angle(dock: usize) -> f32 {
        (dock.min(3) as f32 * FRAC_PI_2).clamp(PAN_RANGE_RAD[0], PAN_RANGE_RAD[1])
    }

    /// Starts turning to look over `dock` (0..3).
    pub fn pan_to_dock(&mut self, dock: usize) {
        self.target_rad = Self::dock_angle(dock);
    }

    /// Current angle (rad, body frame, from the bow counter-clockwise).
    pub fn angle_rad(&self) -> f32 {
        self.angle_rad
    }

    /// Target angle (rad).
    pub fn target_rad(&self) -> f32 {
        self.target_rad
    }

    /// Whether the mount is still turning (vision ignores frames while it is).
    pub fn moving(&self) -> bool {
        (self.target_rad - self.angle_rad).abs() > self.params.tolerance_rad
    }

    /// The dock the mount looks over, once arrived.
    pub fn dock(&self) -> Option<usize> {
        (!self.moving()).then(|| (self.angle_rad / FRAC_PI_2).round() as usize)
    }

    /// Advances by `dt_s`.
    pub fn step(&mut self, dt_s: f32) {
        let max = self.params.rate_rad_s * dt_s;
        self.angle_rad += (self.target_rad - self.angle_rad).clamp(-max, max);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pans_at_the_rate_limit_and_flags_motion() {
        let mut pan = PanServo::new(PanParams::default(), 0);
        pan.pan_to_dock(3);
        let mut steps = 0;
        while pan.moving() {
            assert!(pan.dock().is_none());
            pan.step(0.01);
            steps += 1;
        }
        // 270° at 60°/s: 4.5 s.
        assert!((445..=452).contains(&steps), "{steps}");
        assert_eq!(pan.dock(), Some(3));
    }
}
