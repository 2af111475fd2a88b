//! Scripted stress runs (`lagoon stress`): a scenario's activity — repeated docking attempts
//! ([`rounds`]) or, with a `mission` section, its planner mission — run under the
//! scenario's timeline ([`crate::timeline`]) with every invariant checked each physics step
//! ([`crate::invariants`]); metrics per timeline window ([`windows`]); logs and the timeline
//! plot ([`log`]).

pub mod log;
pub mod rounds;
pub mod windows;

use serde::Serialize;

use crate::campaign::sun_relation;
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

/// Docking attempts in one sun relation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SunTally {
    pub sun: &'static str,
    pub attempts: usize,
    pub docked: usize,
    pub median_time_to_dock_s: Option<f64>,
}

/// The attempts tallied by the sun's relation to their approach (by day) or night.
pub fn by_sun(attempts: &[RoundAttempt]) -> Vec<SunTally> {
    let class = |a: &RoundAttempt| {
        if a.sun_elevation_deg < 0.0 {
            "night"
        } else {
            sun_relation(a.sun_relative_deg)
        }
    };
    ["into_sun", "sun_abeam", "sun_behind", "night"]
        .into_iter()
        .filter_map(|sun| {
            let of: Vec<&RoundAttempt> = attempts.iter().filter(|a| class(a) == sun).collect();
            let mut times: Vec<f64> = of.iter().filter_map(|a| a.time_to_dock_s).collect();
            times.sort_by(f64::total_cmp);
            (!of.is_empty()).then(|| SunTally {
                sun,
                attempts: of.len(),
                docked: of.iter().filter(|a| a.captured).count(),
                median_time_to_dock_s: windows::median(&times),
            })
        })
        .collect()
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
    /// Every docking attempt of the docking activity, and their tallies by the sun's place
    /// relative to the approach (`into_sun`, `sun_abeam`, `sun_behind`; `night` below the
    /// horizon).
    pub attempts: Vec<RoundAttempt>,
    pub by_sun: Vec<SunTally>,
    pub mission: Option<MissionOutcome>,
}
