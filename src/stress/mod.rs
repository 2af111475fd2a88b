//! Scripted stress runs (`lagoon stress`): a scenario's activity — repeated docking attempts
//! ([`rounds`]) or, with a `mission` section, its planner mission — run under the
//! scenario's timeline ([`crate::timeline`]) with every invariant checked each physics step
//! ([`crate::invariants`]); metrics per timeline window ([`windows`]); logs and the timeline
//! plot ([`log`]).

pub mod log;
pub mod rounds;
pub mod windows;

use serde::Serialize;

use crate::invariants::{Bounds, Extremes, Violation};
use crate::mission::Fidelity;
use crate::timeline::Applied;
use rounds::RoundAttempt;
use windows::WindowReport;

/// What a stress run did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Activity {
    /// Repeated docking attempts of the first aPad on the first aMussel.
    Docking,
    /// The scenario's planner mission.
    Mission,
}

/// A mission's outcome in a stress report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MissionOutcome {
    pub method: String,
    pub uptime_pct: f64,
    pub attempts: usize,
    pub captures: usize,
    /// aMussels the mission reported lost.
    pub lost: Vec<u32>,
}

/// `report.json` of a stress run. Everything in it follows from the scenario and the seed:
/// the same seed gives the same report (the wall time is printed, not reported).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StressReport {
    pub scenario: String,
    pub seed: u64,
    pub fidelity: Fidelity,
    pub activity: Activity,
    /// Planned and simulated length (s): shorter when a violation stopped the run.
    pub duration_s: f64,
    pub sim_s: f64,
    /// 0 when every invariant held; the run stops at the first.
    pub violations: u32,
    pub first_violation: Option<Violation>,
    /// Physics steps checked, the bounds, and the largest values seen of what they limit.
    pub steps_checked: u64,
    pub bounds: Bounds,
    pub extremes: Extremes,
    /// The timeline entries that started.
    pub timeline: Vec<Applied>,
    /// One object per timeline window.
    pub windows: Vec<WindowReport>,
    /// Every docking attempt of the docking activity.
    pub attempts: Vec<RoundAttempt>,
    pub mission: Option<MissionOutcome>,
}
