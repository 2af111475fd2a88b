//! The feed's packets: one JSON object per UDP datagram, tagged by `"type"`.
//!
//! aMussel → aPads, every period per aMussel:
//! ```json
//! {"type": "amussel", "agent_id": 3, "sequence": 12, "time_s": 12.0,
//!  "position": {"x_m": 4.1, "y_m": 17.9, "depth_m": 2.5},
//!  "battery": 0.734, "charging_request": true, "charging": false, "docked_at": null,
//!  "surfaced": false,
//!  "sensors": {"temperature_c": 17.2, "pressure_dbar": 2.5, "turbidity_ntu": 1.6,
//!              "ambient_light_lux": 9400.0, "dissolved_oxygen_mg_l": 7.9}}
//! ```
//! `time_s` is simulated time (s, before the time scale θ); positions are world ENU (m);
//! `battery` is the state of charge 0..1 (eqs. 2.4/2.5); `charging_request` is set below
//! the scenario's pool threshold; `charging` is what the aMussel senses of the coil current.
//!
//! aPad → feed, whenever it likes (state, not events, so a lost datagram is made good by the
//! next):
//! ```json
//! {"type": "apad_status", "apad_id": 1, "time_s": 40.2,
//!  "position": {"x_m": 3.0, "y_m": 9.5}, "docked": [3], "surface": [5]}
//! ```
//! `docked` lists every aMussel the aPad holds now (one no longer listed is released at the
//! aPad's position); `surface` asks aMussels to come up; `time_s` and `position` may be
//! omitted, `surface` too.

use serde::{Deserialize, Serialize};

/// Any packet of the feed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Packet {
    Amussel(AmusselPacket),
    ApadStatus(ApadStatus),
}

/// One aMussel's report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmusselPacket {
    pub agent_id: u32,
    /// Counts the feed's periods from 0.
    pub sequence: u64,
    /// Simulated time (s).
    pub time_s: f64,
    pub position: Position,
    /// State of charge, 0..1.
    pub battery: f64,
    pub charging_request: bool,
    pub charging: bool,
    /// The aPad holding it.
    pub docked_at: Option<u32>,
    pub surfaced: bool,
    pub sensors: Sensors,
}

/// A position in the world (ENU, m); depth below the surface (m, positive down).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Position {
    pub x_m: f64,
    pub y_m: f64,
    pub depth_m: f64,
}

/// A position on the surface (ENU, m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanePosition {
    pub x_m: f64,
    pub y_m: f64,
}

/// The aMussel's sensor readings (dummy values, see `Sensors::dummy`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensors {
    pub temperature_c: f64,
    pub pressure_dbar: f64,
    pub turbidity_ntu: f64,
    pub ambient_light_lux: f64,
    pub dissolved_oxygen_mg_l: f64,
}

/// An aPad's status.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApadStatus {
    pub apad_id: u32,
    /// The aPad's time (s), for the log only.
    #[serde(default)]
    pub time_s: Option<f64>,
    #[serde(default)]
    pub position: Option<PlanePosition>,
    /// Every aMussel it holds now.
    pub docked: Vec<u32>,
    /// aMussels asked to surface.
    #[serde(default)]
    pub surface: Vec<u32>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_status_parses_with_only_the_required_fields_and_unknown_ones_are_refused() {
        let p: Packet =
            serde_json::from_str(r#"{"type":"apad_status","apad_id":2,"docked":[4,5]}"#).unwrap();
        assert_eq!(
            p,
            Packet::ApadStatus(ApadStatus {
                apad_id: 2,
                time_s: None,
                position: None,
                docked: vec![4, 5],
                surface: vec![],
            })
        );
        let bad = serde_json::from_str::<Packet>(
            r#"{"type":"apad_status","apad_id":2,"docked":[],"dockd":[1]}"#,
        );
        assert!(bad.unwrap_err().to_string().contains("dockd"));
    }
}
