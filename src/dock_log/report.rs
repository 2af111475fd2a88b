//! `report.json`: the outcome of one docking attempt. README.md ("`report.json`") documents
//! the fields for users.

use std::path::Path;

use lagoon_vessels::docking::PhaseChange;
use serde::Serialize;

use super::DockLogError;
use crate::closed_loop::DockOutcome;
use crate::output::write_atomic;

/// The report of one `lagoon dock` run. Written with its keys sorted (at every level), as
/// pretty-printed JSON.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DockReport {
    /// The captured aMussel charges at the end (its receiver coils over the dock's).
    pub charging: bool,
    /// After a capture: the fraction (0..1) of the settling camera ticks it charged;
    /// `null` without a capture.
    pub charging_fraction: Option<f64>,
    /// Docked, and charging over at least 90 % of the settling time.
    pub docked_and_charging: bool,
    /// The controller's last phase, e.g. `Docked` or `Failed(Timeout)`.
    pub final_phase: String,
    /// Frames rendered (none while settling after the capture).
    pub frames: u64,
    /// The last tracked cap position `[ê_x, ê_y]` (normalised upright image coordinates,
    /// −1..1, x right, y down); `null` if the tracker never reported one.
    pub last_tracked: Option<[f64; 2]>,
    /// `simulated_s / wall_s`.
    pub real_time_factor: f64,
    /// The scenario's name.
    pub scenario: String,
    /// The scenario's seed (after `--seed`).
    pub seed: u64,
    /// After a capture: how long the loop went on holding the aMussel (s); 0 without one.
    pub settled_s: f64,
    /// Simulated time of the last camera tick (s).
    pub simulated_s: f64,
    /// Captured and locked.
    pub success: bool,
    /// From the start to the capture (s); `null` without a capture.
    pub time_to_dock_s: Option<f64>,
    /// Every phase change: `{"phase", "time_s"}` with the simulated time (s) and the phase
    /// (`"Search"`, or `{"Failed": "Timeout"}` for a failure).
    pub timeline: Vec<PhaseChange>,
    /// Wall-clock time of the loop (s).
    pub wall_s: f64,
}

impl DockReport {
    /// The report of `outcome` for scenario `scenario` with `seed`, the loop having taken
    /// `wall_s` of wall-clock time.
    pub fn new(scenario: &str, seed: u64, outcome: &DockOutcome, wall_s: f64) -> Self {
        let simulated_s = outcome.samples.last().map_or(0.0, |s| s.time_s);
        Self {
            charging: outcome.charging,
            charging_fraction: outcome.charging_fraction,
            docked_and_charging: outcome.docked_and_charging(),
            final_phase: format!("{:?}", outcome.final_phase),
            frames: outcome.frames,
            last_tracked: outcome.last_tracked,
            real_time_factor: simulated_s / wall_s.max(1e-9),
            scenario: scenario.to_string(),
            seed,
            settled_s: outcome.settled_s,
            simulated_s,
            success: outcome.success,
            time_to_dock_s: outcome.time_to_dock_s,
            timeline: outcome.timeline.clone(),
            wall_s,
        }
    }

    /// The report as pretty-printed JSON, keys sorted at every level.
    pub fn to_json(&self) -> Result<String, DockLogError> {
        // Through a `Value`, whose maps are sorted, so nested keys are sorted too.
        Ok(serde_json::to_string_pretty(&serde_json::to_value(self)?)?)
    }

    /// Writes the report at `path`, atomically.
    pub fn write(&self, path: &Path) -> Result<(), DockLogError> {
        write_atomic(path, self.to_json()?.as_bytes()).map_err(DockLogError::io(path))
    }
}
