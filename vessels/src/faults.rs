//! Scripted faults: what goes wrong and when (scenario entries), and the schedule that
//! hands them to the fleet as simulated time passes.

use lagoon_fields::FieldError;
use serde::{Deserialize, Serialize};

use crate::ids::{AmusselId, ApadId};
use crate::thrusters::THRUSTER_COUNT;

/// A navigation sensor of an aPad.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Sensor {
    /// The GPS receiver.
    Gps,
    /// The IMU (accelerometers, gyro, attitude).
    Imu,
    /// The water-speed log (Doppler velocity log) the current estimate comes from.
    SpeedLog,
    /// The docking Kinect: a dropout blacks its frames out (its noise is the scenario's
    /// camera conditions, not a fault).
    Camera,
}

/// What goes wrong.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum FaultKind {
    /// Thruster `thruster` (0..3: front-left, front-right, rear-left, rear-right) of aPad
    /// `apad` keeps `effectiveness` (0 dead … 1 healthy) of its thrust.
    ThrusterLoss {
        apad: ApadId,
        thruster: usize,
        effectiveness: f32,
    },
    /// `sensor` of aPad `apad` delivers nothing for `duration_s`.
    SensorDropout {
        apad: ApadId,
        sensor: Sensor,
        duration_s: f32,
    },
    /// `sensor` of aPad `apad` becomes noisier: its standard deviations are multiplied by `scale`.
    SensorNoise {
        apad: ApadId,
        sensor: Sensor,
        scale: f32,
    },
    /// aMussel `amussel` is carried away at `velocity_m_s` (m/s, world east/north) by an
    /// unmodelled local flow (or a lost anchor), from then on.
    AmusselDrift {
        amussel: AmusselId,
        velocity_m_s: (f32, f32),
    },
    /// aMussel `amussel` floods: its buoyancy engine sinks it to the bed and obeys no
    /// further command.
    AmusselSink { amussel: AmusselId },
    /// Every acoustic and Wi-Fi link is down for `duration_s`: no report reaches an aPad and
    /// no command reaches an aMussel (the sender cannot tell).
    CommLoss { duration_s: f32 },
}

/// A fault and when it strikes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// Simulated time of the fault (s).
    pub at_s: f64,
    /// What goes wrong.
    pub kind: FaultKind,
}

impl FaultSpec {
    /// Checks ranges; returns the field path (from this entry) and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.at_s.is_finite() && self.at_s >= 0.0) {
            return Err(FieldError::new(
                "at_s",
                format!("a time ≥ 0 s, got {}", self.at_s),
            ));
        }
        match &self.kind {
            FaultKind::ThrusterLoss {
                thruster,
                effectiveness,
                ..
            } => {
                if *thruster >= THRUSTER_COUNT {
                    return Err(FieldError::new(
                        "kind.thruster",
                        format!("a thruster index 0..{}, got {thruster}", THRUSTER_COUNT - 1),
                    ));
                }
                if !(0.0..=1.0).contains(effectiveness) {
                    return Err(FieldError::new(
                        "kind.effectiveness",
                        format!("an effectiveness in [0, 1], got {effectiveness}"),
                    ));
                }
            }
            FaultKind::SensorDropout { duration_s, .. } | FaultKind::CommLoss { duration_s } => {
                if !(duration_s.is_finite() && *duration_s > 0.0) {
                    return Err(FieldError::new(
                        "kind.duration_s",
                        format!("a positive duration (s), got {duration_s}"),
                    ));
                }
            }
            FaultKind::SensorNoise {
                sensor: Sensor::Camera,
                ..
            } => {
                return Err(FieldError::new(
                    "kind.sensor",
                    "Gps, Imu or SpeedLog (the camera's noise is the scenario's `camera` \
                     conditions)",
                ));
            }
            FaultKind::SensorNoise { scale, .. } => {
                if !(scale.is_finite() && (0.0..=1000.0).contains(scale)) {
                    return Err(FieldError::new(
                        "kind.scale",
                        format!("a noise multiplier in [0, 1000], got {scale}"),
                    ));
                }
            }
            FaultKind::AmusselDrift {
                velocity_m_s: (u, v),
                ..
            } => {
                if !(u.is_finite() && v.is_finite() && u.hypot(*v) <= 2.0) {
                    return Err(FieldError::new(
                        "kind.velocity_m_s",
                        "a drift velocity of at most 2 m/s",
                    ));
                }
            }
            FaultKind::AmusselSink { .. } => {}
        }
        Ok(())
    }
}

/// Faults sorted by time, handed out once each as time passes.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultSchedule {
    faults: Vec<FaultSpec>,
    next: usize,
}

impl FaultSchedule {
    /// A schedule of `faults` (any order; equal times keep their order).
    pub fn new(faults: &[FaultSpec]) -> Self {
        let mut faults = faults.to_vec();
        faults.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        Self { faults, next: 0 }
    }

    /// The next fault due at or before `t_s`, if any (each is returned once).
    pub fn pop_due(&mut self, t_s: f64) -> Option<FaultKind> {
        let f = self.faults.get(self.next).filter(|f| f.at_s <= t_s)?;
        self.next += 1;
        Some(f.kind.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_come_out_once_in_time_order() {
        let at = |at_s: f64, thruster: usize| FaultSpec {
            at_s,
            kind: FaultKind::ThrusterLoss {
                apad: ApadId(0),
                thruster,
                effectiveness: 0.5,
            },
        };
        let mut s = FaultSchedule::new(&[at(5.0, 1), at(2.0, 0), at(5.0, 2)]);
        assert_eq!(s.pop_due(1.0), None);
        assert_eq!(s.pop_due(2.0), Some(at(2.0, 0).kind));
        assert_eq!(s.pop_due(4.0), None);
        assert_eq!(s.pop_due(6.0), Some(at(5.0, 1).kind));
        assert_eq!(s.pop_due(6.0), Some(at(5.0, 2).kind));
        assert_eq!(s.pop_due(100.0), None);
    }

    #[test]
    fn validate_refuses_each_out_of_range_value_by_its_field() {
        let spec = |at_s: f64, kind: FaultKind| FaultSpec { at_s, kind };
        let comm = |duration_s: f32| FaultKind::CommLoss { duration_s };
        let noise = |scale: f32| FaultKind::SensorNoise {
            apad: ApadId(0),
            sensor: Sensor::Imu,
            scale,
        };
        let drift = |u: f32, v: f32| FaultKind::AmusselDrift {
            amussel: AmusselId(0),
            velocity_m_s: (u, v),
        };
        let field = |f: FaultSpec| f.validate().map_err(|e| e.path);
        assert_eq!(field(spec(1.0, comm(2.0))), Ok(()));
        assert_eq!(field(spec(1.0, noise(1000.0))), Ok(()));
        assert_eq!(field(spec(1.0, drift(2.0, 0.0))), Ok(()));
        for at_s in [-1.0, f64::INFINITY, f64::NAN] {
            assert_eq!(field(spec(at_s, comm(2.0))), Err("at_s".into()), "{at_s}");
        }
        for d in [0.0, -1.0, f32::INFINITY, f32::NAN] {
            assert_eq!(
                field(spec(1.0, comm(d))),
                Err("kind.duration_s".into()),
                "{d}"
            );
        }
        for scale in [-1.0, 2000.0, f32::INFINITY, f32::NAN] {
            assert_eq!(
                field(spec(1.0, noise(scale))),
                Err("kind.scale".into()),
                "{scale}"
            );
        }
        for (u, v) in [
            (3.0, 0.0),
            (0.0, 3.0),
            (f32::INFINITY, 0.0),
            (0.0, f32::NAN),
        ] {
            assert_eq!(
                field(spec(1.0, drift(u, v))),
                Err("kind.velocity_m_s".into()),
                "({u}, {v})"
            );
        }
    }
}
