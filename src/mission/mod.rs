//! Missions at three fidelities: the planner's agents ([`lagoon_planner::mission::agent`])
//! decide at every one; what carries their orders out differs.
//! - `des`: the planner's discrete-event model, exact in closed form.
//! - `physics`: rapier aPads and aMussels ([`physics::PhysicsMission`]), docking by the
//!   docking loop seeing through the vision's measurement model.
//! - `pixels`: as `physics`, the docking loop seeing through the rendered Kinect and the
//!   real vision.
//!
//! A mission scenario is a `Scenario(...)` with a `mission: PlannerScenario(...)` section:
//! the world, faults and docking settings come from the scenario, the fleet from the
//! mission ([`mission_scenario`]).

pub mod kits;
pub mod log;
pub mod physics;
pub mod range;

use lagoon_vessels::{AmusselId, ApadId};
use std::time::Instant;

use lagoon_planner::mission::{
    Method, MissionResult, StartState, run_replicate, start_state, zone_agents,
};
use lagoon_planner::partition::partition;
use lagoon_planner::scenario::PlannerScenario;
use lagoon_vessels::battery::ChargeProfile;
use lagoon_vessels::buoyancy_engine::BuoyancyMode;
use lagoon_vessels::{AmusselSpec, ApadSpec};
use serde::{Deserialize, Serialize};

use crate::closed_loop::LoopError;
use crate::scenario::{Scenario, ScenarioError};
use physics::{DockingKit, PhysicsMission};

/// What executes the planner's orders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fidelity {
    Des,
    Physics,
    Pixels,
}

impl Fidelity {
    /// `des`, `physics` or `pixels`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Des => "des",
            Self::Physics => "physics",
            Self::Pixels => "pixels",
        }
    }
}

/// Which run of a mission: its method, the seed of its start state (and of the world's
/// streams), the replicate (the planner's selector streams, as the `thesis` protocol
/// repeats a stochastic method; 0 for a single run) and what executes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunId {
    pub method: Method,
    pub seed: u64,
    pub replicate: u64,
    pub fidelity: Fidelity,
}

impl RunId {
    /// The single run (replicate 0) of `method` from `seed` at `fidelity`.
    pub fn new(method: Method, seed: u64, fidelity: Fidelity) -> Self {
        Self {
            method,
            seed,
            replicate: 0,
            fidelity,
        }
    }
}

impl std::str::FromStr for Fidelity {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "des" => Ok(Self::Des),
            "physics" => Ok(Self::Physics),
            "pixels" => Ok(Self::Pixels),
            _ => Err(format!("expected des, physics or pixels, got `{s}`")),
        }
    }
}

/// Why a mission could not run.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Loop(#[from] LoopError),
    #[error(transparent)]
    Planner(#[from] lagoon_planner::PlannerError),
    #[error(transparent)]
    Vessels(#[from] lagoon_vessels::VesselError),
    #[error("{0}: the scenario has no `mission: PlannerScenario(...)` section")]
    NoMission(String),
    /// The caller's progress callback asked to stop (SIGINT, SIGTERM).
    #[error("interrupted at {0:.1} s simulated")]
    Interrupted(f64),
}

/// One mission's outcome at one fidelity.
#[derive(Clone, Debug, Serialize)]
pub struct MissionRun {
    pub fidelity: Fidelity,
    pub result: MissionResult,
    /// The mission's length, s.
    pub mission_s: f64,
    /// Simulated and wall-clock time, s.
    pub sim_s: f64,
    pub wall_s: f64,
    /// Every docking attempt (physical fidelities; none at `des`).
    pub attempts: Vec<physics::DockingAttempt>,
}

/// The physical scenario of `scenario`'s mission with start state `seed`: the fleet of
/// [`fleet_specs`], the world's streams seeded with `seed`.
pub fn mission_scenario(
    scenario: &Scenario,
    mission: &PlannerScenario,
    seed: u64,
) -> (Scenario, StartState) {
    let start = start_state(mission, seed);
    let mut physical = scenario.clone();
    physical.seed = seed;
    physical.mission = None;
    (physical.apads, physical.amussels) = fleet_specs(mission, &start);
    (physical, start)
}

/// The ids of `mission`'s vessels on the testbed: the planner's aPad `i` and aMussel `i`
/// (from 0) are the fleet's `ApadId(i + 1)` and `AmusselId(i + 1)`.
pub fn fleet_ids(mission: &PlannerScenario) -> (Vec<ApadId>, Vec<AmusselId>) {
    (
        (1..=mission.fleet.apads.len() as u32).map(ApadId).collect(),
        (1..=mission.world.amussels as u32).map(AmusselId).collect(),
    )
}

/// The fleet of `mission` from `start`: one aPad per mission aPad position, one aMussel per
/// home resting on the bed with its drawn battery, charged per eq. 2.5 and discharged per
/// eq. 2.4 at the mission's θ; ids by [`fleet_ids`].
pub fn fleet_specs(
    mission: &PlannerScenario,
    start: &StartState,
) -> (Vec<ApadSpec>, Vec<AmusselSpec>) {
    let (apad_ids, amussel_ids) = fleet_ids(mission);
    let apads = mission
        .fleet
        .apads
        .iter()
        .zip(apad_ids)
        .map(|(p, id)| ApadSpec::new(id, (p.x as f32, p.y as f32)))
        .collect();
    let amussels = start
        .homes
        .iter()
        .zip(&start.batteries)
        .zip(amussel_ids)
        .map(|((h, &u), id)| {
            let mut spec = AmusselSpec::new(id, (h.x as f32, h.y as f32), BuoyancyMode::Sink);
            spec.batteries.primary = u as f32;
            spec.batteries.time_scale = mission.mission.time_scale as f32;
            spec.batteries.primary_charge = ChargeProfile::Eq25;
            // The discrete-event model's per-second U(−a, a) steps, as the water's.
            spec.eddy_m_s = mission.world.drift_m_s as f32;
            spec
        })
        .collect();
    (apads, amussels)
}

/// Runs `scenario`'s mission as `run` says (its fidelity, `physics` or `pixels`, only names
/// the run) on the physical testbed, docking with `kit`.
/// `origin` names the scenario in errors and `base_dir` resolves its relative files.
/// `progress` sees the mission after every tick and stops it by returning `false`.
pub fn run_physical<K: DockingKit>(
    scenario: &Scenario,
    (origin, base_dir): (&str, &std::path::Path),
    run: RunId,
    kit: K,
    mut progress: impl FnMut(&physics::MissionView) -> bool,
) -> Result<MissionRun, MissionError> {
    let mission = scenario
        .mission
        .as_ref()
        .ok_or_else(|| MissionError::NoMission(origin.into()))?;
    scenario.check_physical(origin)?;
    let RunId {
        method,
        seed,
        replicate,
        fidelity,
    } = run;
    let wall = Instant::now();
    let (physical, start) = mission_scenario(scenario, mission, seed);
    let sim = physical.build(base_dir, origin)?;
    let part = partition(mission, &start.homes, &start.batteries, seed)?;
    let agents = zone_agents(mission, &part, &start.homes, method, seed, replicate);
    let mut m = PhysicsMission::new(mission, sim, kit, (&start, part), agents)
        .with_shore_charger(scenario.shore_charger);
    while m.tick()? {
        if !progress(&m.view()) {
            return Err(MissionError::Interrupted(m.time_s()));
        }
    }
    let sim_s = m.time_s();
    let attempts = std::mem::take(&mut m.attempts);
    Ok(MissionRun {
        fidelity,
        result: m.finish(method, seed),
        mission_s: mission.mission.mission_s,
        sim_s,
        wall_s: wall.elapsed().as_secs_f64(),
        attempts,
    })
}

/// Runs `mission` with `method` from start state `seed` in the discrete-event model, as
/// replicate `replicate` ([`run_replicate`]; 0 for a single run).
pub fn run_des(
    mission: &PlannerScenario,
    method: Method,
    seed: u64,
    replicate: u64,
) -> Result<MissionRun, MissionError> {
    let wall = Instant::now();
    let result = run_replicate(
        mission,
        &start_state(mission, seed),
        method,
        seed,
        replicate,
    )?;
    Ok(MissionRun {
        fidelity: Fidelity::Des,
        result,
        mission_s: mission.mission.mission_s,
        sim_s: mission.mission.mission_s,
        wall_s: wall.elapsed().as_secs_f64(),
        attempts: Vec::new(),
    })
}
