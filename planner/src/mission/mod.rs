//! Missions (thesis §3.5, Fig. 4.32). Per aPad and patrol zone: idle wait until `docks`
//! aMussels are below the pool threshold → plan a collection with the selected heuristic
//! (DE directly for zones of at most `docks` aMussels) → collect (docked aMussels charge while
//! the aPad travels) → charging wait until every docked aMussel exceeds the full threshold →
//! Greedy Redeploy to the original positions.
//!
//! The decisions are [`agent::ZoneAgent`]'s, one per aPad; an executor carries its orders
//! out and reports back: the discrete-event model here ([`run_mission`], exact in closed
//! form), or the physical testbed in the root package. [`zone_agents`] and
//! [`mission_result`] are what every executor shares.

pub mod agent;
mod des;

use rand::Rng;
use serde::{Deserialize, Deserializer, Serialize};

use crate::PlannerError;
use crate::geometry::Point;
use crate::heuristics::Heuristic;
use crate::hyper::{Fixed, RandomSelection, Roulette, Selector, Ucb};
use crate::indices::{Activity, Indices, outlier_and_active, std_dev};
use crate::partition::{Partition, partition, stream, streams};
use crate::scenario::PlannerScenario;

use agent::{AgentSetup, Movement, ZoneAgent};
use des::{Model, Mussel, ZoneSim};

/// How a mission selects heuristics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Method {
    /// Algorithm 1 over the scenario's pool.
    Roulette,
    /// A uniformly random pool heuristic every cycle.
    RandomSelection,
    /// UCB bandit over the pool.
    Bandit,
    /// One heuristic throughout.
    Single(Heuristic),
    /// No charging: the aPads stay idle (the thesis' baseline, Table 4.5).
    None,
}

impl Method {
    /// Name used on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Method::Roulette => "roulette",
            Method::RandomSelection => "random",
            Method::Bandit => "ucb",
            Method::Single(h) => h.name(),
            Method::None => "none",
        }
    }

    /// Every method benchmarked on `s`: the three selectors, then each pool heuristic alone.
    pub fn all(s: &PlannerScenario) -> Vec<Method> {
        let mut m = vec![Method::Roulette, Method::RandomSelection, Method::Bandit];
        m.extend(s.method.pool.iter().map(|&h| Method::Single(h)));
        m
    }

    /// The thesis' methods on `s` (Tables 4.1-4.6): roulette, random selection, then each
    /// pool heuristic alone; no bandit.
    pub fn thesis(s: &PlannerScenario) -> Vec<Method> {
        let mut m = vec![Method::Roulette, Method::RandomSelection];
        m.extend(s.method.pool.iter().map(|&h| Method::Single(h)));
        m
    }

    /// Whether runs from one start state and seed can differ by replicate (the selector or
    /// the heuristic draws random numbers). Drift makes every method's runs differ too, but
    /// the thesis repeats only the selectors, so only they count here.
    pub fn is_stochastic(self) -> bool {
        !matches!(self, Method::Single(h) if h != Heuristic::Random) && self != Method::None
    }

    /// Every method by name: the selectors, no charging, then each heuristic alone.
    pub fn every() -> impl Iterator<Item = Method> {
        [
            Method::Roulette,
            Method::RandomSelection,
            Method::Bandit,
            Method::None,
        ]
        .into_iter()
        .chain(Heuristic::ALL.map(Method::Single))
    }

    /// The method called `name`: a selector, any heuristic's name, or `none`.
    pub fn parse(name: &str) -> Option<Method> {
        Self::every().find(|m| m.name() == name)
    }

    /// The heuristics this method selects among (none for [`Method::None`]).
    pub fn arms(self, s: &PlannerScenario) -> Vec<Heuristic> {
        match self {
            Method::Single(h) => vec![h],
            Method::None => Vec::new(),
            _ => s.method.pool.clone(),
        }
    }

    fn selector(self, s: &PlannerScenario) -> Box<dyn Selector> {
        let n = self.arms(s).len();
        match self {
            Method::Roulette => Box::new(Roulette::new(
                n,
                s.method.cma_window,
                s.method.roulette.clone(),
            )),
            Method::RandomSelection => Box::new(RandomSelection::new(n)),
            Method::Bandit => Box::new(Ucb::new(n, s.method.cma_window, s.method.bandit.clone())),
            Method::Single(_) | Method::None => Box::new(Fixed::new(0, 1)),
        }
    }
}

/// The start state shared by every method on one seed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StartState {
    /// aMussel original positions, m; aMussel `i` has id `i + 1`.
    pub homes: Vec<Point>,
    /// Initial batteries.
    pub batteries: Vec<f64>,
}

/// Draws the start state of `seed`: uniform positions in the area (the outlier, if any,
/// replacing the last) and uniform batteries.
pub fn start_state(s: &PlannerScenario, seed: u64) -> StartState {
    let mut rng = stream(seed, streams::START);
    let mut homes: Vec<Point> = (0..s.world.amussels)
        .map(|_| {
            Point::new(
                rng.random_range(s.world.area.min.x..s.world.area.max.x),
                rng.random_range(s.world.area.min.y..s.world.area.max.y),
            )
        })
        .collect();
    let b = &s.world.initial_battery;
    let batteries = (0..s.world.amussels)
        .map(|_| b.min + (b.max - b.min) * rng.random::<f64>())
        .collect();
    if let (Some(o), Some(last)) = (s.world.outlier, homes.last_mut()) {
        *last = o;
    }
    StartState { homes, batteries }
}

/// One logged event.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Mission time, s.
    pub t_s: f64,
    /// aPad id (1-based).
    pub apad: u32,
    /// `surfaced` (the aPad departs for it, only with `surface_on_departure`), `docked`
    /// (docking finished; charging starts) or `undocked` (released at home; it senses again
    /// `undock_s` later); on the physical testbed also `lost` (docking failed three times in
    /// a row), `shed` (a neighbour caught instead of the aMussel the aPad went for, let go
    /// where it was caught), `flat` (the aPad's own battery ran out: from then on it can
    /// neither move nor charge) and, with a shore charger, `recharging` (the aPad leaves
    /// for it), `recharged` (charged, it unplugs) and `charger_missed` (no charge current
    /// came; it goes back to work); for these four `amussel` is 0 and `battery` the aPad's.
    #[serde(deserialize_with = "event_kind")]
    pub kind: StaticName,
    /// aMussel id.
    pub amussel: u32,
    /// Its battery at that moment.
    pub battery: f64,
}

/// A name fixed in the code (a method's, an event's). An alias, so that serde's derive
/// reads it through `deserialize_with` instead of borrowing it from the input.
pub type StaticName = &'static str;

/// Every [`Event::kind`] a mission logs.
pub const EVENT_KINDS: [&str; 9] = [
    "surfaced",
    "docked",
    "undocked",
    "lost",
    "shed",
    "flat",
    "recharging",
    "recharged",
    "charger_missed",
];

/// A name read back as the `&'static str` of `known` it equals.
fn static_name<'de, D: Deserializer<'de>>(
    d: D,
    what: &str,
    known: impl Fn(&str) -> Option<&'static str>,
) -> Result<&'static str, D::Error> {
    let name = String::deserialize(d)?;
    known(&name).ok_or_else(|| serde::de::Error::custom(format!("unknown {what} `{name}`")))
}

fn event_kind<'de, D: Deserializer<'de>>(d: D) -> Result<&'static str, D::Error> {
    static_name(d, "event", |n| EVENT_KINDS.into_iter().find(|k| *k == n))
}

fn method_name<'de, D: Deserializer<'de>>(d: D) -> Result<&'static str, D::Error> {
    static_name(d, "method", |n| Method::parse(n).map(Method::name))
}

/// One charging cycle of one aPad: a step of the hyper-heuristic.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CycleRecord {
    /// aPad id.
    pub apad: u32,
    /// Cycle number of this aPad, from 0.
    pub cycle: usize,
    /// Start (end of the previous cycle), s.
    pub start_s: f64,
    /// When the pool filled and the route was planned, s.
    pub planned_s: f64,
    /// End of redeployment, s.
    pub end_s: f64,
    /// Heuristic applied; `None` when DE planned the route (zone of ≤ `docks` aMussels).
    pub heuristic: Option<Heuristic>,
    /// Collected aMussel ids, in order.
    pub route: Vec<u32>,
    /// The cycle's indices (uptime and outlier over the cycle; imbalance of cumulative
    /// uptime at its end).
    pub indices: Indices,
    /// Zone SSE at the end of the cycle (eq. 3.6), m².
    pub sse_m2: f64,
    /// Mean number of active aMussels in the zone during the cycle.
    pub active_mean: f64,
    /// Selector fitness per pool heuristic after the feedback.
    pub fitness: Vec<f64>,
}

/// Outcome of one mission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionResult {
    /// Method name.
    #[serde(deserialize_with = "method_name")]
    pub method: StaticName,
    /// Seed.
    pub seed: u64,
    /// Mission indices: mean uptime, total thruster time, outlier score (time average, mean
    /// over zones), std of per-aMussel uptime.
    pub indices: Indices,
    /// Mean number of active aMussels.
    pub active_mean: f64,
    /// Uptime of every aMussel, %.
    pub uptime_pct: Vec<f64>,
    /// Heuristics selected among, in fitness order.
    pub arms: Vec<Heuristic>,
    /// Charging cycles, per aPad in order.
    pub cycles: Vec<CycleRecord>,
    /// Surfacing (with `surface_on_departure`), dock and undock events.
    pub events: Vec<Event>,
    /// Zones and consensus.
    pub partition: Partition,
}

impl MissionResult {
    /// The thesis' v_ij (§4.2.1, "the mean value of the scores heuristic h_i achieved in
    /// performance index e_j throughout the length of the experiment"): every index averaged
    /// over the mission's charging cycles, all aPads pooled; zeros without cycles.
    pub fn cycle_means(&self) -> Indices {
        Indices::mean(self.cycles.iter().map(|c| c.indices))
    }
}

/// Runs one mission of `method` on the start state of `seed`.
pub fn run_mission(
    s: &PlannerScenario,
    method: Method,
    seed: u64,
) -> Result<MissionResult, PlannerError> {
    run_from(s, &start_state(s, seed), method, seed)
}

/// Runs one mission of `method` from `start`; `seed` drives every other random stream.
pub fn run_from(
    s: &PlannerScenario,
    start: &StartState,
    method: Method,
    seed: u64,
) -> Result<MissionResult, PlannerError> {
    run_replicate(s, start, method, seed, 0)
}

/// Stream-id stride between replicates: replicate `r` shifts the selector and zone streams by
/// `r · REPLICATE_STRIDE`, so replicates never share a stream (zones < 1000).
pub const REPLICATE_STRIDE: u64 = 10_000;

/// Replicate `replicate` of the mission of `method` from `start` with seed `seed`: the same
/// zones (the partition streams are not shifted), other selector and Random-heuristic/drift
/// streams. Replicate 0 is [`run_from`]; the thesis protocol's best of five uses 0..5.
pub fn run_replicate(
    s: &PlannerScenario,
    start: &StartState,
    method: Method,
    seed: u64,
    replicate: u64,
) -> Result<MissionResult, PlannerError> {
    let part = partition(s, &start.homes, &start.batteries, seed)?;
    let model = Model::new(s);
    let mut mussels: Vec<Mussel> = start
        .homes
        .iter()
        .zip(&start.batteries)
        .enumerate()
        .map(|(i, (&home, &u))| Mussel::new(&model, i as u32 + 1, home, u))
        .collect();
    let mut events = Vec::new();
    let mut movement = Movement::default();
    let mut agents = zone_agents(s, &part, &start.homes, method, seed, replicate);
    // Zones are disjoint and aPads never share aMussels: one zone after the other.
    for (p, agent) in agents.iter_mut().enumerate() {
        let zone = part.zone_of_apad[p];
        let members = part.clustering.members(zone);
        let mut sim = ZoneSim {
            model: &model,
            apad: agent.apad(),
            position: s.fleet.apads[p],
            mussels: mussels
                .iter_mut()
                .enumerate()
                .filter(|(i, _)| members.contains(i))
                .map(|(_, m)| m)
                .collect(),
            movement: Movement::default(),
            drift_rng: stream(
                seed,
                streams::DRIFT + zone as u64 + replicate * REPLICATE_STRIDE,
            ),
            events: &mut events,
            t: 0.0,
        };
        sim.run(agent)?;
        movement.thruster_s += sim.movement.thruster_s;
        movement.distance_m += sim.movement.distance_m;
    }
    let activities: Vec<&Activity> = mussels.iter().map(|m| &m.activity).collect();
    let cycles = agents
        .into_iter()
        .flat_map(ZoneAgent::into_cycles)
        .collect();
    Ok(mission_result(
        s,
        (method, seed),
        part,
        (&start.homes, &activities),
        movement,
        cycles,
        events,
    ))
}

/// One planner agent per aPad, for the zone `part` gave it: aMussel `i` (id `i + 1`) has its
/// home at `homes[i]`. Replicate `replicate` shifts the selector and plan streams.
pub fn zone_agents<'a>(
    s: &'a PlannerScenario,
    part: &Partition,
    homes: &[Point],
    method: Method,
    seed: u64,
    replicate: u64,
) -> Vec<ZoneAgent<'a>> {
    let shift = replicate * REPLICATE_STRIDE;
    part.zone_of_apad
        .iter()
        .enumerate()
        .map(|(p, &zone)| {
            let members = part
                .clustering
                .members(zone)
                .into_iter()
                .map(|i| (i as u32 + 1, homes[i]))
                .collect();
            let setup = AgentSetup {
                charging: method != Method::None,
                selector: method.selector(s),
                arms: method.arms(s),
                selector_rng: stream(seed, streams::SELECTOR + zone as u64 + shift),
                plan_rng: stream(seed, streams::ZONE + zone as u64 + shift),
            };
            ZoneAgent::new(
                s,
                p as u32 + 1,
                part.clustering.centroids[zone],
                members,
                setup,
            )
        })
        .collect()
}

/// The mission's result from what its executor recorded: every aMussel's home and activity
/// (aMussel `i` has id `i + 1`), the aPads' total movement, the agents' cycles and the
/// executor's events.
pub fn mission_result(
    s: &PlannerScenario,
    (method, seed): (Method, u64),
    part: Partition,
    (homes, activities): (&[Point], &[&Activity]),
    movement: Movement,
    cycles: Vec<CycleRecord>,
    events: Vec<Event>,
) -> MissionResult {
    let (mut outlier_sum, mut active_mean) = (0.0, 0.0);
    for &zone in &part.zone_of_apad {
        let members = part.clustering.members(zone);
        let acts: Vec<&Activity> = members.iter().map(|&i| activities[i]).collect();
        let zone_homes: Vec<Point> = members.iter().map(|&i| homes[i]).collect();
        let centroid = part.clustering.centroids[zone];
        let (r, n) = outlier_and_active(&acts, &zone_homes, centroid, 0.0, s.mission.mission_s);
        outlier_sum += r;
        active_mean += n;
    }
    let uptime_pct: Vec<f64> = activities
        .iter()
        .map(|a| 100.0 * a.active_s(0.0, s.mission.mission_s) / s.mission.mission_s)
        .collect();
    let indices = Indices {
        uptime_pct: uptime_pct.iter().sum::<f64>() / uptime_pct.len() as f64,
        movement_s: movement.thruster_s,
        outlier_m: outlier_sum / part.zone_of_apad.len() as f64,
        imbalance_pct: std_dev(&uptime_pct),
        movement_m: movement.distance_m,
    };
    MissionResult {
        method: method.name(),
        seed,
        indices,
        active_mean,
        uptime_pct,
        arms: method.arms(s),
        cycles,
        events,
        partition: part,
    }
}
