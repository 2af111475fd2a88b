//! What a scenario file says about the vessels: `apads: [...]`, `amussels: [...]`,
//! `faults: [...]` entries, as typed serde structs with defaults and validation.
//!
//! Positions are world ENU (m); angles in degrees where written by people.

use lagoon_fields::FieldError;
use serde::{Deserialize, Serialize};

use crate::battery::{AmusselBatterySpec, ApadBatterySpec};
use crate::buoyancy_engine::{BuoyancyEngineParams, BuoyancyMode};
use crate::controller::PiGains;
use crate::docks::DockParams;
pub use crate::faults::{FaultKind, FaultSpec, Sensor};
use crate::geometry::AMUSSEL_PISTON_MAX_M3;
use crate::gps::GpsParams;
use crate::ids::{AmusselId, ApadId};
use crate::navigation::NavNoise;
use crate::pan::PanParams;
use crate::primitives::GuidanceParams;
use crate::speed_log::SpeedLogSpec;
use crate::thrusters::ThrusterParams;

/// One aPad.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApadSpec {
    /// Unique aPad id.
    pub id: ApadId,
    /// Start position (m, world east/north).
    pub position_m: (f32, f32),
    /// Start heading, degrees counter-clockwise from east.
    #[serde(default)]
    pub heading_deg: f32,
    /// Battery and constant loads.
    #[serde(default)]
    pub battery: ApadBatterySpec,
    /// Speed controller gains.
    #[serde(default)]
    pub gains: PiGains,
    /// Mission primitive tuning.
    #[serde(default)]
    pub guidance: GuidanceParams,
    /// Navigation sensor noise.
    #[serde(default)]
    pub nav_noise: NavNoise,
    /// Water-speed log (DVL) and the current estimate taken from it.
    #[serde(default)]
    pub speed_log: SpeedLogSpec,
    /// Thruster characteristics.
    #[serde(default)]
    pub thrusters: ThrusterParams,
    /// Pan servo.
    #[serde(default)]
    pub pan: PanParams,
    /// Shutter servos.
    #[serde(default)]
    pub docks: DockParams,
}

impl ApadSpec {
    /// An aPad with every default, at `position_m`.
    pub fn new(id: ApadId, position_m: (f32, f32)) -> Self {
        Self {
            id,
            position_m,
            heading_deg: 0.0,
            battery: ApadBatterySpec::default(),
            gains: PiGains::default(),
            guidance: GuidanceParams::default(),
            nav_noise: NavNoise::default(),
            speed_log: SpeedLogSpec::default(),
            thrusters: ThrusterParams::default(),
            pan: PanParams::default(),
            docks: DockParams::default(),
        }
    }

    /// Checks ranges; returns the field path (from this entry) and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let (x, y) = self.position_m;
        if !(x.is_finite() && y.is_finite()) {
            return Err(FieldError::new("position_m", "a finite (x_m, y_m)"));
        }
        if !self.heading_deg.is_finite() {
            return Err(FieldError::new("heading_deg", "a finite angle in degrees"));
        }
        self.battery.validate().map_err(|e| e.within("battery"))?;
        self.gains.validate().map_err(|e| e.within("gains"))?;
        self.guidance.validate().map_err(|e| e.within("guidance"))?;
        self.nav_noise
            .validate()
            .map_err(|e| e.within("nav_noise"))?;
        self.speed_log
            .validate()
            .map_err(|e| e.within("speed_log"))?;
        self.thrusters
            .validate()
            .map_err(|e| e.within("thrusters"))?;
        self.docks.validate().map_err(|e| e.within("docks"))?;
        if !(self.pan.rate_rad_s.is_finite()
            && self.pan.rate_rad_s > 0.0
            && self.pan.tolerance_rad > 0.0)
        {
            return Err(FieldError::new(
                "pan",
                "a positive rate (rad/s) and tolerance (rad)",
            ));
        }
        Ok(())
    }
}

/// One aMussel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmusselSpec {
    /// Unique aMussel id.
    pub id: AmusselId,
    /// Start position (m, world east/north); also its deployment position.
    pub position_m: (f32, f32),
    /// Start depth of the frame origin (m below still water). Default: floating at its
    /// waterline in Surface mode, resting on the seabed otherwise.
    #[serde(default)]
    pub depth_m: Option<f32>,
    /// Buoyancy engine mode at the start.
    #[serde(default = "default_mode")]
    pub mode: BuoyancyMode,
    /// Batteries.
    #[serde(default)]
    pub batteries: AmusselBatterySpec,
    /// Buoyancy engine.
    #[serde(default)]
    pub engine: BuoyancyEngineParams,
    /// GPS error model.
    #[serde(default)]
    pub gps: GpsParams,
    /// Eddies it meets (m/s): the water around it moves at U(−a, a) per horizontal axis on
    /// top of the current, drawn anew every second, so it drifts while it floats, rises or
    /// sinks, and friction holds it on the bed (thesis §4.4.1: U(−0.5, 0.5) cm/s, for
    /// aMussels drifting while sinking or rising). 0: none.
    #[serde(default)]
    pub eddy_m_s: f32,
}

/// Largest eddy an aMussel may meet (m/s).
pub const MAX_EDDY_M_S: f32 = 0.5;

fn default_mode() -> BuoyancyMode {
    BuoyancyMode::Sink
}

impl AmusselSpec {
    /// An aMussel with every default, at `position_m`, in `mode`.
    pub fn new(id: AmusselId, position_m: (f32, f32), mode: BuoyancyMode) -> Self {
        Self {
            id,
            position_m,
            depth_m: None,
            mode,
            batteries: AmusselBatterySpec::default(),
            engine: BuoyancyEngineParams::default(),
            gps: GpsParams::default(),
            eddy_m_s: 0.0,
        }
    }

    /// Checks ranges; returns the field path (from this entry) and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let (x, y) = self.position_m;
        if !(x.is_finite() && y.is_finite()) {
            return Err(FieldError::new("position_m", "a finite (x_m, y_m)"));
        }
        if let Some(d) = self.depth_m
            && !(d.is_finite() && (-0.2..=200.0).contains(&d))
        {
            return Err(FieldError::new(
                "depth_m",
                format!("a depth in [−0.2, 200] m, got {d}"),
            ));
        }
        if !(self.eddy_m_s.is_finite() && (0.0..=MAX_EDDY_M_S).contains(&self.eddy_m_s)) {
            return Err(FieldError::new(
                "eddy_m_s",
                format!("an eddy in [0, {MAX_EDDY_M_S}] m/s, got {}", self.eddy_m_s),
            ));
        }
        if let BuoyancyMode::Hover { depth_m } = self.mode
            && !(depth_m.is_finite() && (0.3..=200.0).contains(&depth_m))
        {
            return Err(FieldError::new(
                "mode.Hover.depth_m",
                format!("a hover depth in [0.3, 200] m, got {depth_m}"),
            ));
        }
        self.batteries
            .validate()
            .map_err(|e| e.within("batteries"))?;
        let e = &self.engine;
        let positive = [("rate_m3_s", e.rate_m3_s), ("motor_w", e.motor_w)];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(FieldError::new(
                    format!("engine.{name}"),
                    format!("a positive, finite number, got {v}"),
                ));
            }
        }
        let gains = [
            ("kp_m3_per_m", e.kp_m3_per_m),
            ("kd_m3_s_per_m", e.kd_m3_s_per_m),
            ("ki_m3_per_m_s", e.ki_m3_per_m_s),
        ];
        for (name, v) in gains {
            if !(v.is_finite() && v >= 0.0) {
                return Err(FieldError::new(
                    format!("engine.{name}"),
                    format!("a finite gain ≥ 0, got {v}"),
                ));
            }
        }
        if e.neutral_m3.is_nan() || e.neutral_m3.abs() > AMUSSEL_PISTON_MAX_M3 {
            return Err(FieldError::new(
                "engine.neutral_m3",
                format!("a volume within ±{AMUSSEL_PISTON_MAX_M3} m³"),
            ));
        }
        let g = &self.gps;
        let gps = [
            ("initial_error_m", g.initial_error_m),
            ("final_error_m", g.final_error_m),
            ("time_constant_s", g.time_constant_s),
        ];
        for (name, v) in gps {
            if !(v.is_finite() && v > 0.0) {
                return Err(FieldError::new(
                    format!("gps.{name}"),
                    format!("a positive, finite number, got {v}"),
                ));
            }
        }
        if !(g.jitter_std_m >= 0.0 && g.direction_walk_rad >= 0.0) {
            return Err(FieldError::new(
                "gps",
                "non-negative jitter and direction walk",
            ));
        }
        Ok(())
    }
}

/// Validates whole lists: every entry, unique ids, and faults naming existing vessels.
/// Field paths start at the list: `apads[2].gains.kp`, `faults[0].kind.apad`.
pub fn validate_fleet(
    apads: &[ApadSpec],
    amussels: &[AmusselSpec],
    faults: &[FaultSpec],
) -> Result<(), FieldError> {
    for (i, a) in apads.iter().enumerate() {
        a.validate().map_err(|e| e.at("apads", i))?;
        if apads[..i].iter().any(|b| b.id == a.id) {
            return Err(FieldError::new(
                format!("apads[{i}].id"),
                format!("a unique aPad id, {} is used twice", a.id),
            ));
        }
    }
    for (i, m) in amussels.iter().enumerate() {
        m.validate().map_err(|e| e.at("amussels", i))?;
        if amussels[..i].iter().any(|b| b.id == m.id) {
            return Err(FieldError::new(
                format!("amussels[{i}].id"),
                format!("a unique aMussel id, {} is used twice", m.id),
            ));
        }
    }
    for (i, f) in faults.iter().enumerate() {
        f.validate().map_err(|e| e.at("faults", i))?;
        let (field, id, known) = match &f.kind {
            FaultKind::ThrusterLoss { apad, .. }
            | FaultKind::SensorDropout { apad, .. }
            | FaultKind::SensorNoise { apad, .. } => {
                ("apad", apad.0, apads.iter().any(|a| a.id == *apad))
            }
            FaultKind::AmusselDrift { amussel, .. } | FaultKind::AmusselSink { amussel } => (
                "amussel",
                amussel.0,
                amussels.iter().any(|m| m.id == *amussel),
            ),
            FaultKind::CommLoss { .. } => continue,
        };
        if !known {
            return Err(FieldError::new(
                format!("faults[{i}].kind.{field}"),
                format!("the id of a listed {field}, got {id}"),
            ));
        }
    }
    Ok(())
}
