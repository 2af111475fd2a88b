//! Discrete-event mission model (thesis §3.5, Fig. 4.32). Per aPad and patrol zone:
//! idle wait until `docks` aMussels are below the pool threshold → plan a collection with the
//! selected heuristic (DE directly for zones of at most `docks` aMussels) → collect (travel is
//! a capacity-1 resource; docked aMussels charge in parallel while the aPad travels) →
//! charging wait until every docked aMussel exceeds the full threshold → Greedy Redeploy to
//! the original positions. Batteries follow eq. 2.4/2.5 at time scale θ, integrated exactly
//! between events; activity intervals are exact, so indices are exact time integrals.
//!
//! Docking takes `dock_s` after the aPad reaches an aMussel and undocking `undock_s` after it
//! reaches the aMussel's home (the aPad holds meanwhile: not movement). An aMussel stops
//! sensing when it surfaces: when the aPad departs for it if `surface_on_departure` (thesis
//! §4.4.2, Fig. 4.32 "Collect"), else on the aPad's arrival; it discharges until docked and
//! senses again once undocked.
//!
//! Zones are disjoint and aPads never share aMussels, so zones are simulated one after the
//! other; each has its own seeded streams.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use crate::PlannerError;
use crate::battery::{
    charged, discharged, minutes_to_charge_to, minutes_to_discharge_to, minutes_to_empty,
};
use crate::de::{DeParams, RoutingProblem, Target, Vehicle, optimise, sse_weights};
use crate::geometry::{Point, Vec2, ground_speed};
use crate::heuristics::{Candidate, Heuristic, collection_route, greedy_redeploy};
use crate::hyper::{Fixed, RandomSelection, Roulette, Selector, Ucb};
use crate::indices::{Activity, Indices, outlier_and_active, sse, std_dev};
use crate::partition::{Partition, partition, stream, streams};
use crate::scenario::PlannerScenario;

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
}

impl Method {
    /// Name used on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Method::Roulette => "roulette",
            Method::RandomSelection => "random",
            Method::Bandit => "ucb",
            Method::Single(h) => h.name(),
        }
    }

    /// Every method benchmarked on `s`: the three selectors, then each pool heuristic alone.
    pub fn all(s: &PlannerScenario) -> Vec<Method> {
        let mut m = vec![Method::Roulette, Method::RandomSelection, Method::Bandit];
        m.extend(s.pool.iter().map(|&h| Method::Single(h)));
        m
    }

    /// The thesis' methods on `s` (Tables 4.1-4.6): roulette, random selection, then each
    /// pool heuristic alone; no bandit.
    pub fn thesis(s: &PlannerScenario) -> Vec<Method> {
        let mut m = vec![Method::Roulette, Method::RandomSelection];
        m.extend(s.pool.iter().map(|&h| Method::Single(h)));
        m
    }

    /// Whether runs from one start state and seed can differ by replicate (the selector or
    /// the heuristic draws random numbers). Drift makes every method's runs differ too, but
    /// the thesis repeats only the selectors, so only they count here.
    pub fn is_stochastic(self) -> bool {
        !matches!(self, Method::Single(h) if h != Heuristic::Random)
    }

    /// The method called `name`: a selector, or any heuristic's name.
    pub fn parse(name: &str) -> Option<Method> {
        [Method::Roulette, Method::RandomSelection, Method::Bandit]
            .into_iter()
            .chain(Heuristic::ALL.map(Method::Single))
            .find(|m| m.name() == name)
    }

    /// The heuristics this method selects among.
    pub fn arms(self, s: &PlannerScenario) -> Vec<Heuristic> {
        match self {
            Method::Single(h) => vec![h],
            _ => s.pool.clone(),
        }
    }

    fn selector(self, s: &PlannerScenario) -> Box<dyn Selector> {
        let n = self.arms(s).len();
        match self {
            Method::Roulette => Box::new(Roulette::new(n, s.cma_window, s.roulette.clone())),
            Method::RandomSelection => Box::new(RandomSelection::new(n)),
            Method::Bandit => Box::new(Ucb::new(n, s.cma_window, s.bandit.clone())),
            Method::Single(_) => Box::new(Fixed::new(0, 1)),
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
    let mut homes: Vec<Point> = (0..s.amussels)
        .map(|_| {
            Point::new(
                rng.random_range(s.area.min.x..s.area.max.x),
                rng.random_range(s.area.min.y..s.area.max.y),
            )
        })
        .collect();
    let b = &s.initial_battery;
    let batteries = (0..s.amussels)
        .map(|_| b.min + (b.max - b.min) * rng.random::<f64>())
        .collect();
    if let (Some(o), Some(last)) = (s.outlier, homes.last_mut()) {
        *last = o;
    }
    StartState { homes, batteries }
}

/// One logged event.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Event {
    /// Mission time, s.
    pub t_s: f64,
    /// aPad id (1-based).
    pub apad: u32,
    /// `surfaced` (the aPad departs for it, only with `surface_on_departure`), `docked`
    /// (docking finished; charging starts) or `undocked` (released at home; it senses again
    /// `undock_s` later).
    pub kind: &'static str,
    /// aMussel id.
    pub amussel: u32,
    /// Its battery at that moment.
    pub battery: f64,
}

/// One charging cycle of one aPad: a step of the hyper-heuristic.
#[derive(Clone, Debug, PartialEq, Serialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MissionResult {
    /// Method name.
    pub method: &'static str,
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

/// State of one aMussel.
struct Mussel {
    id: u32,
    home: Point,
    /// Last known position (drifted pick-up point, or home once redeployed).
    position: Point,
    /// Battery `u0` at time `t0`; charging if docked, else discharging.
    u0: f64,
    t0: f64,
    docked: bool,
    activity: Activity,
}

/// Mission-wide constants of the event model.
struct Model<'a> {
    s: &'a PlannerScenario,
    /// Simulated minutes per real second, θ / 60.
    min_per_s: f64,
}

impl Model<'_> {
    fn battery(&self, m: &Mussel, t: f64) -> f64 {
        let dt = (t - m.t0) * self.min_per_s;
        if m.docked {
            charged(m.u0, dt)
        } else {
            discharged(m.u0, dt)
        }
    }

    /// Releases `m` at its home at `t`: it stops charging and senses again from
    /// `t + undock_s` until its battery runs out.
    fn undock(&self, m: &mut Mussel, t: f64) {
        m.u0 = self.battery(m, t);
        m.t0 = t;
        m.docked = false;
        m.position = m.home;
        m.activity.open(
            t + self.s.undock_s,
            t + minutes_to_empty(m.u0) / self.min_per_s,
        );
    }

    /// Arrival time when leaving `from` for `to` at `t` (thruster failure and current included).
    fn arrival(&self, from: Point, to: Point, t: f64) -> f64 {
        let d = from.distance(to);
        if d == 0.0 {
            return t;
        }
        let (full, slow) = self.ground_speeds(from, to);
        match &self.s.thruster_failure {
            Some(f) if t + d / full > f.at_s => {
                let covered = full * (f.at_s - t).max(0.0);
                t.max(f.at_s) + (d - covered) / slow
            }
            _ => t + d / full,
        }
    }

    /// Ground speeds from `from` to `to` before and after the thruster failure (equal when
    /// there is none), m/s.
    fn ground_speeds(&self, from: Point, to: Point) -> (f64, f64) {
        // Validation keeps |current| below the slowest speed, so every leg is reachable.
        let speed = |v: f64| ground_speed(from, to, v, self.s.current_m_s).unwrap_or(v);
        let v = self.s.apad_speed_m_s;
        match &self.s.thruster_failure {
            Some(f) => (speed(v), speed(v * f.speed_factor)),
            None => (speed(v), speed(v)),
        }
    }

    /// Metres covered on the leg from `from` to `to` left at `t` when stopped at `stop`
    /// (at most the leg's length).
    fn covered_m(&self, from: Point, to: Point, t: f64, stop: f64) -> f64 {
        let d = from.distance(to);
        if d == 0.0 || stop <= t {
            return 0.0;
        }
        let (full, slow) = self.ground_speeds(from, to);
        let covered = match &self.s.thruster_failure {
            Some(f) => {
                full * (f.at_s.min(stop) - t).max(0.0) + slow * (stop - t.max(f.at_s)).max(0.0)
            }
            None => full * (stop - t),
        };
        covered.min(d)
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
    let shift = replicate * REPLICATE_STRIDE;
    let part = partition(s, &start.homes, &start.batteries, seed)?;
    let model = Model {
        s,
        min_per_s: s.time_scale / 60.0,
    };
    let mut mussels: Vec<Mussel> = start
        .homes
        .iter()
        .zip(&start.batteries)
        .enumerate()
        .map(|(i, (&home, &u))| {
            let mut activity = Activity::default();
            activity.open(0.0, minutes_to_empty(u) / model.min_per_s);
            Mussel {
                id: i as u32 + 1,
                home,
                position: home,
                u0: u,
                t0: 0.0,
                docked: false,
                activity,
            }
        })
        .collect();
    let (mut cycles, mut events) = (Vec::new(), Vec::new());
    let (mut movement_s, mut movement_m) = (0.0, 0.0);
    let mut outlier_sum = 0.0;
    let mut active_mean = 0.0;
    for (p, &zone) in part.zone_of_apad.iter().enumerate() {
        let members = part.clustering.members(zone);
        let centroid = part.clustering.centroids[zone];
        let mut zone_mussels: Vec<&mut Mussel> = Vec::new();
        for (i, m) in mussels.iter_mut().enumerate() {
            if members.contains(&i) {
                zone_mussels.push(m);
            }
        }
        let mut sim = ZoneSim {
            model: &model,
            apad: p as u32 + 1,
            position: s.apads[p],
            centroid,
            mussels: zone_mussels,
            movement_s: 0.0,
            movement_m: 0.0,
            selector: method.selector(s),
            arms: method.arms(s),
            selector_rng: stream(seed, streams::SELECTOR + zone as u64 + shift),
            zone_rng: stream(seed, streams::ZONE + zone as u64 + shift),
            cycles: &mut cycles,
            events: &mut events,
        };
        sim.run()?;
        movement_s += sim.movement_s;
        movement_m += sim.movement_m;
        let acts: Vec<&Activity> = sim.mussels.iter().map(|m| &m.activity).collect();
        let homes: Vec<Point> = sim.mussels.iter().map(|m| m.home).collect();
        let (r, n) = outlier_and_active(&acts, &homes, centroid, 0.0, s.mission_s);
        outlier_sum += r;
        active_mean += n;
    }
    let uptime_pct: Vec<f64> = mussels
        .iter()
        .map(|m| 100.0 * m.activity.active_s(0.0, s.mission_s) / s.mission_s)
        .collect();
    let indices = Indices {
        uptime_pct: uptime_pct.iter().sum::<f64>() / uptime_pct.len() as f64,
        movement_s,
        outlier_m: outlier_sum / part.zone_of_apad.len() as f64,
        imbalance_pct: std_dev(&uptime_pct),
        movement_m,
    };
    Ok(MissionResult {
        method: method.name(),
        seed,
        indices,
        active_mean,
        uptime_pct,
        arms: method.arms(s),
        cycles,
        events,
        partition: part,
    })
}

/// The event loop of one aPad in its zone.
struct ZoneSim<'a, 'm> {
    model: &'a Model<'a>,
    apad: u32,
    position: Point,
    centroid: Point,
    mussels: Vec<&'m mut Mussel>,
    movement_s: f64,
    movement_m: f64,
    selector: Box<dyn Selector>,
    arms: Vec<Heuristic>,
    selector_rng: ChaCha8Rng,
    zone_rng: ChaCha8Rng,
    cycles: &'a mut Vec<CycleRecord>,
    events: &'a mut Vec<Event>,
}

impl ZoneSim<'_, '_> {
    fn run(&mut self) -> Result<(), PlannerError> {
        let s = self.model.s;
        let end = s.mission_s;
        let need = s.docks.min(self.mussels.len());
        let (mut t, mut cycle) = (0.0, 0);
        loop {
            let (start, moved_before) = (t, (self.movement_s, self.movement_m));
            // Idle wait: until `need` aMussels are below the pool threshold.
            let mut crossings: Vec<f64> = self
                .mussels
                .iter()
                .map(|m| {
                    t + minutes_to_discharge_to(self.model.battery(m, t), s.pool_threshold)
                        / self.model.min_per_s
                })
                .collect();
            crossings.sort_by(f64::total_cmp);
            t = crossings[need - 1].max(t);
            if t >= end {
                return Ok(());
            }
            let planned = t;
            let pool: Vec<Candidate> = self
                .mussels
                .iter()
                .map(|m| Candidate {
                    id: m.id,
                    position: m.home,
                    battery: self.model.battery(m, t),
                })
                .filter(|c| c.battery <= s.pool_threshold + 1e-9)
                .collect();
            let (arm, route) = if self.mussels.len() <= s.docks {
                (None, self.de_route(&pool)?)
            } else {
                let arm = self.selector.select(&mut self.selector_rng);
                let h = self.arms[arm];
                (
                    Some(arm),
                    collection_route(
                        h,
                        self.position,
                        self.centroid,
                        &pool,
                        need,
                        &mut self.zone_rng,
                    ),
                )
            };
            // Collect.
            let mut docked = Vec::with_capacity(route.len());
            for &id in &route {
                let k = self.index_of(id)?;
                let drifted = self.drifted(k, t);
                if s.surface_on_departure {
                    self.mussels[k].activity.close(t);
                    let battery = self.model.battery(&*self.mussels[k], t);
                    self.events.push(Event {
                        t_s: t,
                        apad: self.apad,
                        kind: "surfaced",
                        amussel: id,
                        battery,
                    });
                }
                let Some(arrived) = self.travel(drifted, t) else {
                    return Ok(());
                };
                // Surfaced on arrival at the latest; docking takes `dock_s`.
                self.mussels[k].activity.close(arrived);
                t = arrived + s.dock_s;
                if t >= end {
                    return Ok(());
                }
                let (model, m) = (self.model, &mut self.mussels[k]);
                m.position = drifted;
                m.u0 = model.battery(m, t);
                m.t0 = t;
                m.docked = true;
                self.events.push(Event {
                    t_s: t,
                    apad: self.apad,
                    kind: "docked",
                    amussel: id,
                    battery: m.u0,
                });
                docked.push(k);
            }
            // Charging wait (the aPad holds at the last pick-up).
            let full = docked
                .iter()
                .map(|&k| {
                    let m = &self.mussels[k];
                    m.t0 + minutes_to_charge_to(m.u0, s.full_threshold) / self.model.min_per_s
                })
                .fold(t, f64::max);
            if full >= end {
                return Ok(());
            }
            t = full;
            // Redeploy, nearest original position first.
            let homes: Vec<(u32, Point)> = docked
                .iter()
                .map(|&k| (self.mussels[k].id, self.mussels[k].home))
                .collect();
            for id in greedy_redeploy(self.position, &homes) {
                let k = self.index_of(id)?;
                let Some(arrived) = self.travel(self.mussels[k].home, t) else {
                    return Ok(());
                };
                t = arrived;
                self.model.undock(&mut *self.mussels[k], t);
                let battery = self.mussels[k].u0;
                self.events.push(Event {
                    t_s: t,
                    apad: self.apad,
                    kind: "undocked",
                    amussel: id,
                    battery,
                });
                // The aPad waits while the aMussel detaches.
                t += s.undock_s;
                if t >= end {
                    return Ok(());
                }
            }
            let moved = (
                self.movement_s - moved_before.0,
                self.movement_m - moved_before.1,
            );
            let (indices, sse_m2, active_mean) = self.cycle_indices(start, t, moved);
            if let Some(arm) = arm {
                self.selector.observe(arm, &indices.to_array());
            }
            self.cycles.push(CycleRecord {
                apad: self.apad,
                cycle,
                start_s: start,
                planned_s: planned,
                end_s: t,
                heuristic: arm.map(|a| self.arms[a]),
                route,
                indices,
                sse_m2,
                active_mean,
                fitness: self.selector.fitness(),
            });
            cycle += 1;
        }
    }

    fn index_of(&self, id: u32) -> Result<usize, PlannerError> {
        self.mussels
            .iter()
            .position(|m| m.id == id)
            .ok_or(PlannerError::UnknownAmussel(id))
    }

    /// Where aMussel `k` is at `t`: home plus a random walk since its last deployment,
    /// N(0, a²/3 · Δt) per axis for per-second U(−a, a) steps.
    fn drifted(&mut self, k: usize, t: f64) -> Point {
        let m = &self.mussels[k];
        let a = self.model.s.drift_m_s;
        if a == 0.0 {
            return m.home;
        }
        let sigma = a * ((t - m.t0).max(0.0) / 3.0).sqrt();
        match Normal::new(0.0, sigma) {
            Ok(n) => m.home.offset(Vec2::new(
                n.sample(&mut self.zone_rng),
                n.sample(&mut self.zone_rng),
            )),
            Err(_) => m.home,
        }
    }

    /// Moves the aPad to `to` leaving at `t`; `None` (time clipped) if the mission ends first.
    fn travel(&mut self, to: Point, t: f64) -> Option<f64> {
        let end = self.model.s.mission_s;
        let arrived = self.model.arrival(self.position, to, t);
        self.movement_s += arrived.min(end) - t;
        self.movement_m += self.model.covered_m(self.position, to, t, arrived.min(end));
        self.position = to;
        (arrived < end).then_some(arrived)
    }

    /// DE route for a zone of at most `docks` aMussels (§3.6: "fewer than 5: DE directly").
    fn de_route(&mut self, pool: &[Candidate]) -> Result<Vec<u32>, PlannerError> {
        let s = self.model.s;
        let zone_sse = sse(self.mussels.iter().map(|m| m.home), self.centroid);
        let (k_move, k_charge) = sse_weights(zone_sse);
        let problem = RoutingProblem {
            vehicles: vec![Vehicle {
                position: self.position,
                speed_m_s: s.apad_speed_m_s,
                range_m: s.apad_range_m,
            }],
            targets: pool
                .iter()
                .map(|c| Target {
                    id: c.id,
                    position: c.position,
                    demand: 1.0 - c.battery,
                    k_move,
                    k_charge,
                })
                .collect(),
            capacity: s.docks,
            k_idle: s.k_idle,
            current_m_s: s.current_m_s,
            penalty: s.penalty,
        };
        let params = DeParams {
            population: s.de.population.min(20),
            ..s.de.clone()
        };
        Ok(optimise(&problem, &params, &mut self.zone_rng)?.vector)
    }

    /// Indices of the cycle [`a`, `b`] with `moved` = (thruster time, s; distance, m).
    fn cycle_indices(&self, a: f64, b: f64, moved: (f64, f64)) -> (Indices, f64, f64) {
        let acts: Vec<&Activity> = self.mussels.iter().map(|m| &m.activity).collect();
        let homes: Vec<Point> = self.mussels.iter().map(|m| m.home).collect();
        let span = (b - a).max(f64::MIN_POSITIVE);
        let uptime =
            100.0 * acts.iter().map(|x| x.active_s(a, b)).sum::<f64>() / (span * acts.len() as f64);
        let cumulative: Vec<f64> = acts
            .iter()
            .map(|x| 100.0 * x.active_s(0.0, b) / b.max(f64::MIN_POSITIVE))
            .collect();
        let (outlier, active) = outlier_and_active(&acts, &homes, self.centroid, a, b);
        let zone_sse = sse(self.mussels.iter().map(|m| m.position), self.centroid);
        let indices = Indices {
            uptime_pct: uptime,
            movement_s: moved.0,
            outlier_m: outlier,
            imbalance_pct: std_dev(&cumulative),
            movement_m: moved.1,
        };
        (indices, zone_sse, active)
    }
}
