//! Battery models: the aMussel's two LiPo cells (SPEC eqs. 2.4, 2.5 and Table 2.1) and the
//! aPad's pack (16 V → 10.5 V) with an energy log per consumer.
//!
//! aMussel levels are normalised `u ∈ [0, 1]` (3600 mV → 4200 mV). Model time is in
//! **minutes**: one second of simulation advances a battery by `Δt = θ / 60` min, with the
//! scenario's time scale `θ`.

use lagoon_fields::FieldError;
use serde::{Deserialize, Serialize};

/// Discharge slope of eq. (2.4) (per minute).
pub const DISCHARGE_PER_MIN: f32 = 0.001_042_713_5;
/// Charge slopes of eq. (2.5) (per minute) and their breakpoints on `u`.
pub const CHARGE_PER_MIN: [f32; 3] = [0.001_045_0, 0.002_236_0, 0.002_911_0];
/// Breakpoints of eq. (2.5) on `u`.
pub const CHARGE_BREAKS: [f32; 2] = [0.161_97, 0.563_4];
/// Lower and upper cell voltages of the normalised range (mV).
pub const CELL_RANGE_MV: [f32; 2] = [3600.0, 4200.0];

/// How a cell is being discharged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DischargeProfile {
    /// Eq. (2.4): linear, empties in ≈ 959 min (≈ Table 2.1 row 1, board on but idle).
    Eq24,
    /// Table 2.1 row 2: board asleep, waking once an hour; linear over 14 057 min.
    AsleepHourlyWake,
}

/// How a cell is being charged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ChargeProfile {
    /// Eq. (2.5): piecewise linear, fills in ≈ 484 min (≈ Table 2.1 row 5, secondary battery).
    Eq25,
    /// Table 2.1 row 3: primary, board on but idle; linear over 575 min.
    PrimaryIdle,
    /// Table 2.1 row 4: primary, waking once an hour; linear over 398 min.
    PrimaryHourlyWake,
}

impl DischargeProfile {
    /// Level after `dt_min` minutes from `u`.
    pub fn step(self, u: f32, dt_min: f32) -> f32 {
        let rate = match self {
            DischargeProfile::Eq24 => DISCHARGE_PER_MIN,
            DischargeProfile::AsleepHourlyWake => 1.0 / 14_057.0,
        };
        (u - rate * dt_min).clamp(0.0, 1.0)
    }
}

impl ChargeProfile {
    /// Level after `dt_min` minutes from `u`.
    pub fn step(self, u: f32, dt_min: f32) -> f32 {
        let rate = match self {
            ChargeProfile::Eq25 => {
                if u < CHARGE_BREAKS[0] {
                    CHARGE_PER_MIN[0]
                } else if u < CHARGE_BREAKS[1] {
                    CHARGE_PER_MIN[1]
                } else {
                    CHARGE_PER_MIN[2]
                }
            }
            ChargeProfile::PrimaryIdle => 1.0 / 575.0,
            ChargeProfile::PrimaryHourlyWake => 1.0 / 398.0,
        };
        (u + rate * dt_min).clamp(0.0, 1.0)
    }
}

/// Cell voltage (mV) of level `u`.
pub fn cell_voltage_mv(u: f32) -> f32 {
    CELL_RANGE_MV[0] + (CELL_RANGE_MV[1] - CELL_RANGE_MV[0]) * u.clamp(0.0, 1.0)
}

/// Battery settings of an aMussel, as written in a scenario file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AmusselBatterySpec {
    /// Initial primary level, 0..1.
    pub primary: f32,
    /// Initial secondary level, 0..1.
    pub secondary: f32,
    /// Time scale θ: one simulated second advances the battery models by θ seconds.
    pub time_scale: f32,
    /// Primary discharge while active.
    pub discharge: DischargeProfile,
    /// Primary charging profile (two coils).
    pub primary_charge: ChargeProfile,
    /// Secondary charging profile (one coil).
    pub secondary_charge: ChargeProfile,
    /// Energy of a full secondary cell, which powers the buoyancy engine motor (J).
    /// *assumed*: 1 Ah at 3.7 V.
    pub secondary_capacity_j: f32,
}

impl Default for AmusselBatterySpec {
    fn default() -> Self {
        Self {
            primary: 1.0,
            secondary: 1.0,
            time_scale: 1.0,
            discharge: DischargeProfile::Eq24,
            primary_charge: ChargeProfile::PrimaryIdle,
            secondary_charge: ChargeProfile::Eq25,
            secondary_capacity_j: 13_320.0,
        }
    }
}

impl AmusselBatterySpec {
    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        for (name, v) in [("primary", self.primary), ("secondary", self.secondary)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(FieldError::new(name, format!("a level in [0, 1], got {v}")));
            }
        }
        if !(self.time_scale.is_finite() && (0.01..=10_000.0).contains(&self.time_scale)) {
            return Err(FieldError::new(
                "time_scale",
                format!("a time scale θ in [0.01, 10000], got {}", self.time_scale),
            ));
        }
        if !(self.secondary_capacity_j.is_finite() && self.secondary_capacity_j > 0.0) {
            return Err(FieldError::new(
                "secondary_capacity_j",
                "a positive energy (J)",
            ));
        }
        Ok(())
    }
}

/// What an aMussel's batteries are doing during one battery step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellUse {
    /// Docked with coils aligned: both cells charge.
    Charging,
    /// Otherwise: the primary discharges (the secondary only by motor use).
    Discharging,
}

/// The aMussel's primary and secondary cells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AmusselBatteries {
    /// Settings.
    pub spec: AmusselBatterySpec,
    /// Primary level, 0..1.
    pub primary: f32,
    /// Secondary level, 0..1.
    pub secondary: f32,
}

impl AmusselBatteries {
    /// Cells at the spec's initial levels.
    pub fn new(spec: AmusselBatterySpec) -> Self {
        Self {
            spec,
            primary: spec.primary,
            secondary: spec.secondary,
        }
    }

    /// Advances by `dt_min` model minutes.
    pub fn step(&mut self, dt_min: f32, use_: CellUse) {
        match use_ {
            CellUse::Charging => {
                self.primary = self.spec.primary_charge.step(self.primary, dt_min);
                self.secondary = self.spec.secondary_charge.step(self.secondary, dt_min);
            }
            CellUse::Discharging => self.primary = self.spec.discharge.step(self.primary, dt_min),
        }
    }

    /// Draws `energy_j` (model time) from the secondary cell (buoyancy motor).
    pub fn draw_secondary_j(&mut self, energy_j: f32) {
        self.secondary = (self.secondary - energy_j / self.spec.secondary_capacity_j).max(0.0);
    }
}

/// Settings of the aPad's battery and constant loads.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ApadBatterySpec {
    /// Initial state of charge, 0..1.
    pub charge: f32,
    /// Usable energy of the pack (Wh). *assumed*: 4S 14 Ah LiPo.
    pub capacity_wh: f32,
    /// On-board computer draw (W). *assumed* (Intel NUC i5 under load)
    pub computer_w: f32,
    /// Kinect draw (W). *assumed* (Kinect v1 ≈ 12 W)
    pub kinect_w: f32,
    /// Pan servo draw while moving (W). *assumed*
    pub pan_w: f32,
    /// Shutter servo draw while moving (W), per dock. *assumed*
    pub shutter_w: f32,
}

impl Default for ApadBatterySpec {
    fn default() -> Self {
        Self {
            charge: 1.0,
            capacity_wh: 207.0,
            computer_w: 20.0,
            kinect_w: 12.0,
            pan_w: 3.0,
            shutter_w: 4.0,
        }
    }
}

impl ApadBatterySpec {
    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(0.0..=1.0).contains(&self.charge) {
            return Err(FieldError::new(
                "charge",
                format!("a state of charge in [0, 1], got {}", self.charge),
            ));
        }
        let loads = [
            ("capacity_wh", self.capacity_wh),
            ("computer_w", self.computer_w),
            ("kinect_w", self.kinect_w),
            ("pan_w", self.pan_w),
            ("shutter_w", self.shutter_w),
        ];
        for (name, v) in loads {
            if !(v.is_finite() && v >= 0.0) {
                return Err(FieldError::new(
                    name,
                    format!("a finite, non-negative number, got {v}"),
                ));
            }
        }
        if self.capacity_wh <= 0.0 {
            return Err(FieldError::new("capacity_wh", "a positive capacity (Wh)"));
        }
        Ok(())
    }
}

/// A shore charger an aPad can plug into: a charging float moored at a point, whose cable
/// reaches the aPad within `reach_m`. *assumed*: the thesis names no aPad charging (its
/// vehicle-in-the-loop runs ran the aPad on one pack, its Venice simulations did not model
/// the aPads' energy).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChargerSpec {
    /// Where it is moored (m, world east/north).
    pub position_m: (f32, f32),
    /// How far from it the aPad's centre may be and still be charged (m).
    #[serde(default = "ChargerSpec::default_reach_m")]
    pub reach_m: f32,
    /// Power it delivers into the pack (W); the aPad's own loads still draw meanwhile.
    #[serde(default = "ChargerSpec::default_power_w")]
    pub power_w: f32,
}

impl ChargerSpec {
    /// A charger moored at `position_m` (m, world east/north) with the default reach and
    /// power.
    pub fn at(position_m: (f32, f32)) -> Self {
        Self {
            position_m,
            reach_m: Self::default_reach_m(),
            power_w: Self::default_power_w(),
        }
    }

    fn default_reach_m() -> f32 {
        3.0
    }

    fn default_power_w() -> f32 {
        150.0
    }

    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let (x, y) = self.position_m;
        if !(x.is_finite() && y.is_finite()) {
            return Err(FieldError::new(
                "position_m",
                format!("a finite position (m), got ({x}, {y})"),
            ));
        }
        if !(self.reach_m.is_finite() && self.reach_m > 0.0 && self.reach_m <= 100.0) {
            return Err(FieldError::new(
                "reach_m",
                format!("a reach in (0, 100] m, got {}", self.reach_m),
            ));
        }
        if !(self.power_w.is_finite() && self.power_w > 0.0 && self.power_w <= 10_000.0) {
            return Err(FieldError::new(
                "power_w",
                format!("a power in (0, 10000] W, got {}", self.power_w),
            ));
        }
        Ok(())
    }
}

/// Pack voltage range (V): full and empty. *thesis* (Fig. 2.9b)
pub const APAD_VOLTAGE_RANGE_V: [f32; 2] = [16.0, 10.5];

/// Energy used so far per consumer (J).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize)]
pub struct EnergyLog {
    /// Thrusters (J).
    pub thrusters_j: f64,
    /// Computer (J).
    pub computer_j: f64,
    /// Kinect (J).
    pub kinect_j: f64,
    /// Pan servo (J).
    pub pan_j: f64,
    /// Shutter servos (J).
    pub shutters_j: f64,
}

impl EnergyLog {
    /// Total (J).
    pub fn total_j(&self) -> f64 {
        self.thrusters_j + self.computer_j + self.kinect_j + self.pan_j + self.shutters_j
    }
}

/// The aPad's pack.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApadBattery {
    /// Settings.
    pub spec: ApadBatterySpec,
    /// State of charge, 0..1.
    charge: f32,
    /// Energy used per consumer.
    log: EnergyLog,
    /// Energy a shore charger has put in (J).
    received_j: f64,
}

/// Instantaneous loads on the aPad's pack (W).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ApadLoads {
    /// Thrusters (W).
    pub thrusters_w: f32,
    /// Whether the pan servo is moving.
    pub pan_moving: bool,
    /// Number of shutters moving.
    pub shutters_moving: usize,
}

impl ApadBattery {
    /// A pack at the spec's initial charge.
    pub fn new(spec: ApadBatterySpec) -> Self {
        Self {
            spec,
            charge: spec.charge,
            log: EnergyLog::default(),
            received_j: 0.0,
        }
    }

    /// State of charge, 0..1.
    pub fn charge(&self) -> f32 {
        self.charge
    }

    /// Pack voltage (V), linear in the state of charge between 10.5 V (empty) and 16 V (full).
    /// *assumed*: linear map.
    pub fn voltage_v(&self) -> f32 {
        APAD_VOLTAGE_RANGE_V[1] + (APAD_VOLTAGE_RANGE_V[0] - APAD_VOLTAGE_RANGE_V[1]) * self.charge
    }

    /// Whether the pack is empty (everything stops).
    pub fn empty(&self) -> bool {
        self.charge <= 0.0
    }

    /// Energy used so far per consumer.
    pub fn log(&self) -> &EnergyLog {
        &self.log
    }

    /// Energy a shore charger has put in so far (J).
    pub fn received_j(&self) -> f64 {
        self.received_j
    }

    /// Takes `power_w` from a charger for `dt_s` seconds, up to full.
    pub fn charge_with(&mut self, power_w: f32, dt_s: f32) {
        let capacity_j = f64::from(self.spec.capacity_wh) * 3600.0;
        let room_j = f64::from(1.0 - self.charge) * capacity_j;
        let energy_j = (f64::from(power_w) * f64::from(dt_s)).min(room_j.max(0.0));
        self.received_j += energy_j;
        self.charge = (self.charge + (energy_j / capacity_j) as f32).min(1.0);
    }

    /// Draws `loads` for `dt_s` seconds; an empty pack powers nothing.
    pub fn step(&mut self, loads: &ApadLoads, dt_s: f32) {
        if self.empty() {
            return;
        }
        let dt = f64::from(dt_s);
        let s = &self.spec;
        let thrusters = f64::from(loads.thrusters_w) * dt;
        let computer = f64::from(s.computer_w) * dt;
        let kinect = f64::from(s.kinect_w) * dt;
        let pan = if loads.pan_moving {
            f64::from(s.pan_w) * dt
        } else {
            0.0
        };
        let shutters = f64::from(s.shutter_w) * loads.shutters_moving as f64 * dt;
        self.log.thrusters_j += thrusters;
        self.log.computer_j += computer;
        self.log.kinect_j += kinect;
        self.log.pan_j += pan;
        self.log.shutters_j += shutters;
        let used =
            (thrusters + computer + kinect + pan + shutters) / (f64::from(s.capacity_wh) * 3600.0);
        self.charge = (self.charge - used as f32).max(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_charger_fills_the_pack_by_its_energy_and_stops_at_full() {
        let mut pack = ApadBattery::new(ApadBatterySpec {
            charge: 0.5,
            ..ApadBatterySpec::default()
        });
        // 150 W for 600 s is 25 Wh: 25/207 of the pack.
        for _ in 0..600 {
            pack.charge_with(150.0, 1.0);
        }
        let expected = 0.5 + 25.0 / 207.0;
        assert!((pack.charge() - expected).abs() < 1e-5, "{}", pack.charge());
        assert!((pack.received_j() - 90_000.0).abs() < 1e-6);
        // Far more than the room left: full, and only the room counted (the state of
        // charge is an f32: 600 small steps leave it some tens of joules off).
        pack.charge_with(10_000.0, 3600.0);
        assert_eq!(pack.charge(), 1.0);
        let half_j = 0.5 * 207.0 * 3600.0;
        assert!(
            (pack.received_j() - half_j).abs() < 50.0,
            "{}",
            pack.received_j()
        );
    }

    #[test]
    fn charger_settings_out_of_range_are_named() {
        let ok = ChargerSpec {
            position_m: (0.0, 0.0),
            reach_m: 3.0,
            power_w: 150.0,
        };
        assert!(ok.validate().is_ok());
        for (bad, field) in [
            (
                ChargerSpec {
                    position_m: (f32::NAN, 0.0),
                    ..ok
                },
                "position_m",
            ),
            (ChargerSpec { reach_m: 0.0, ..ok }, "reach_m"),
            (
                ChargerSpec {
                    power_w: -1.0,
                    ..ok
                },
                "power_w",
            ),
        ] {
            assert_eq!(bad.validate().unwrap_err().path, field);
        }
    }
}
