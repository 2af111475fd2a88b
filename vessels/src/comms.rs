//! Communication model: how aMussel reports reach the aPads (and so the planner).
//!
//! Underwater an aMussel may talk only in its acoustic time slot (TDMA, one slot per agent
//! in a fixed cycle) and only to an aPad within acoustic range; on the surface it reports
//! over Wi-Fi at a fixed period to any aPad within Wi-Fi range. A report carries the
//! aMussel's own position estimate (its last GPS fix), its battery levels and a charging
//! request flag.

use lagoon_fields::FieldError;
use serde::{Deserialize, Serialize};

use crate::ids::{AmusselId, ApadId};

/// Communication parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CommsParams {
    /// Acoustic modem range (m). *assumed* (nanomodem class)
    pub acoustic_range_m: f32,
    /// Length of one agent's acoustic time slot (s). *assumed*
    pub slot_s: f32,
    /// Wi-Fi range on the surface (m). *assumed*
    pub wifi_range_m: f32,
    /// Wi-Fi report period on the surface (s). *assumed*
    pub wifi_period_s: f32,
    /// Primary level below which a report asks for charging (SPEC §4: charging pool < 80 %).
    pub charge_request_below: f32,
}

impl Default for CommsParams {
    fn default() -> Self {
        Self {
            acoustic_range_m: 300.0,
            slot_s: 2.0,
            wifi_range_m: 100.0,
            wifi_period_s: 1.0,
            charge_request_below: 0.8,
        }
    }
}

impl CommsParams {
    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let positive = [
            ("acoustic_range_m", self.acoustic_range_m),
            ("slot_s", self.slot_s),
            ("wifi_range_m", self.wifi_range_m),
            ("wifi_period_s", self.wifi_period_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(FieldError::new(
                    name,
                    format!("a positive, finite number, got {v}"),
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.charge_request_below) {
            return Err(FieldError::new("charge_request_below", "a level in [0, 1]"));
        }
        Ok(())
    }

    /// Whether agent `slot` (0-based) of `agents` owns the acoustic slot that starts in
    /// `[t_s, t_s + dt_s)`.
    pub fn slot_starts(&self, slot: usize, agents: usize, t_s: f64, dt_s: f32) -> bool {
        let slot_ns = whole_ns(f64::from(self.slot_s)).max(1);
        let cycle = slot_ns * agents.max(1) as u64;
        let start = slot_ns * slot as u64;
        let phase = (i128::from(whole_ns(t_s)) - i128::from(start)).rem_euclid(i128::from(cycle));
        phase < i128::from(whole_ns(f64::from(dt_s)))
    }

    /// Whether a Wi-Fi report period (every [`CommsParams::wifi_period_s`] from 0) starts in
    /// `[t_s, t_s + dt_s)`.
    pub fn wifi_period_starts(&self, t_s: f64, dt_s: f32) -> bool {
        let period = whole_ns(f64::from(self.wifi_period_s)).max(1);
        let t = whole_ns(t_s);
        t.div_ceil(period) * period < t + whole_ns(f64::from(dt_s))
    }
}

/// `s` seconds (negative clamped to 0) in whole nanoseconds: the engine's clock counts
/// whole-nanosecond steps, so periods compared in these never fall between two steps.
fn whole_ns(s: f64) -> u64 {
    (s.max(0.0) * 1e9).round() as u64
}

/// The link a report travelled by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Link {
    /// Acoustic modem, in the sender's time slot.
    Acoustic,
    /// Wi-Fi on the surface.
    WiFi,
}

/// One aMussel report as received by an aPad.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Report {
    /// Sender aMussel id.
    pub amussel: AmusselId,
    /// Receiving aPad id (the nearest in range).
    pub apad: ApadId,
    /// Reception time (s, simulated).
    pub time_s: f64,
    /// How it arrived.
    pub link: Link,
    /// The aMussel's own position estimate: its last GPS fix (m, world); `None` before any.
    pub position_m: Option<[f32; 2]>,
    /// Primary battery level, 0..1.
    pub primary: f32,
    /// Secondary battery level, 0..1.
    pub secondary: f32,
    /// Whether it is on the surface.
    pub surfaced: bool,
    /// Whether it asks to be charged.
    pub charging_request: bool,
    /// Whether it senses the inductive charging current (held in a dock, coils aligned):
    /// how an aPad learns which aMussel its dock has caught.
    pub charging: bool,
}

/// The nearest receiver to `from` within `range_m`, among `(id, position)` pairs.
pub fn nearest_in_range<Id: Copy>(
    from: [f32; 2],
    receivers: &[(Id, [f32; 2])],
    range_m: f32,
) -> Option<Id> {
    receivers
        .iter()
        .map(|(id, p)| (*id, (p[0] - from[0]).hypot(p[1] - from[1])))
        .filter(|(_, d)| *d <= range_m)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(id, _)| id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_agent_talks_once_per_cycle_in_its_own_slot() {
        let c = CommsParams::default();
        let slots: Vec<usize> = (0..1200)
            .filter_map(|k| (0..3).find(|&s| c.slot_starts(s, 3, f64::from(k) * 0.01, 0.01)))
            .collect();
        assert_eq!(slots, vec![0, 1, 2, 0, 1, 2]);
        // Slot 1 of 3 (2 s slots) starts at 2 s, 8 s, …: in the step from then, no other.
        let steps: Vec<u64> = (0..1200u64)
            .filter(|k| c.slot_starts(1, 3, (k * 10_000_000) as f64 / 1e9, 0.01))
            .collect();
        assert_eq!(steps, vec![200, 800]);
    }

    #[test]
    fn validate_wants_positive_finite_ranges_and_periods_and_a_level() {
        let field = |c: CommsParams| c.validate().map_err(|e| e.path);
        assert_eq!(field(CommsParams::default()), Ok(()));
        type Set = fn(&mut CommsParams, f32);
        for v in [0.0, -1.0, f32::INFINITY, f32::NAN] {
            let set: [(&str, Set); 4] = [
                ("acoustic_range_m", |c, v| c.acoustic_range_m = v),
                ("slot_s", |c, v| c.slot_s = v),
                ("wifi_range_m", |c, v| c.wifi_range_m = v),
                ("wifi_period_s", |c, v| c.wifi_period_s = v),
            ];
            for (name, set) in set {
                let mut c = CommsParams::default();
                set(&mut c, v);
                assert_eq!(field(c), Err(name.to_string()), "{name} = {v}");
            }
        }
        for level in [-0.1, 1.1] {
            let c = CommsParams {
                charge_request_below: level,
                ..CommsParams::default()
            };
            assert_eq!(field(c), Err("charge_request_below".into()), "{level}");
        }
    }

    #[test]
    fn the_nearest_receiver_is_found_from_anywhere() {
        let receivers = [(1, [50.0, 0.0]), (2, [120.0, 0.0]), (3, [100.0, 140.0])];
        assert_eq!(nearest_in_range([100.0, 0.0], &receivers, 30.0), Some(2));
        assert_eq!(nearest_in_range([100.0, 120.0], &receivers, 30.0), Some(3));
        assert_eq!(nearest_in_range([0.0, 60.0], &receivers, 30.0), None);
    }

    #[test]
    fn a_wifi_period_starts_once_per_period_on_the_engine_clock() {
        let c = CommsParams::default();
        // The engine's clock: whole 10 ms steps, stepped with the f32 0.01 s.
        let starts: Vec<u64> = (0..500u64)
            .filter(|k| c.wifi_period_starts((k * 10_000_000) as f64 / 1e9, 0.01))
            .collect();
        assert_eq!(starts, vec![0, 100, 200, 300, 400]);
        assert_eq!(
            nearest_in_range([0.0, 0.0], &[(1, [50.0, 0.0]), (2, [20.0, 0.0])], 30.0),
            Some(2)
        );
    }
}
