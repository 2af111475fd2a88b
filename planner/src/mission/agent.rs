//! The planner's side of one aPad's mission (thesis §3.5, Fig. 4.32): a state machine that
//! turns what the aPad knows of its zone into orders — wait for the charging pool, collect
//! these aMussels in this order, charge them, redeploy them nearest home first — and feeds
//! every finished cycle's indices back to its selector. Carrying an order out is the
//! executor's business: the discrete-event model ([`super::des`]) and the physical testbed
//! both drive this same agent, so no decision is made anywhere else.
//!
//! Protocol: call [`ZoneAgent::next`] for the first order, carry it out, then call it again
//! with the [`Outcome`] and a [`ZoneView`] of the moment the order ended. The executor stops
//! calling when its mission time is up.

use rand_chacha::ChaCha8Rng;

use crate::PlannerError;
use crate::de::{DeParams, RoutingProblem, Target, Vehicle, optimise, sse_weights};
use crate::geometry::Point;
use crate::heuristics::{Candidate, Heuristic, collection_route, greedy_redeploy};
use crate::hyper::Selector;
use crate::indices::{Activity, Indices, outlier_and_active, sse, std_dev};
use crate::scenario::PlannerScenario;

use super::CycleRecord;

/// What an aPad is told to do next.
#[derive(Clone, Debug, PartialEq)]
pub enum Order {
    /// Wait until at least `need` aMussels of the zone report a battery at or below
    /// `threshold`.
    AwaitPool { need: usize, threshold: f64 },
    /// Have `amussel` surface, go to it (last known at `last_known`, m) and dock it.
    Collect { amussel: u32, last_known: Point },
    /// Hold with the docked `amussels` until every one reports a battery above `threshold`.
    Charge { amussels: Vec<u32>, threshold: f64 },
    /// Carry `amussel` to `home` (m) and release it there.
    Release { amussel: u32, home: Point },
    /// Nothing more to do this mission (no charging): stay idle to the end.
    Rest,
}

/// How the last order ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// No order yet: the mission starts.
    Start,
    /// Carried out.
    Done,
    /// Could not be carried out (e.g. the aMussel was not found or not captured); the agent
    /// goes on without it.
    Failed,
}

/// The aPad's thruster use so far: time with a thruster running (s) and distance covered
/// (m), as its own logs give them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Movement {
    pub thruster_s: f64,
    pub distance_m: f64,
}

/// What the aPad knows of its zone when an order ends: the aMussels' reports (battery,
/// where they were last, when they sensed) and its own position and logs. Never the
/// simulation's ground truth.
pub trait ZoneView {
    /// Mission time, s.
    fn time_s(&self) -> f64;
    /// The aMussel's battery as it last reported it, in [0, 1].
    fn battery(&self, amussel: u32) -> f64;
    /// Where the aMussel was last known to be (its last fix, or its home once redeployed), m.
    fn last_known(&self, amussel: u32) -> Point;
    /// When the aMussel has been sensing so far, as it reported.
    fn activity(&self, amussel: u32) -> &Activity;
    /// The aPad's own position estimate, m.
    fn apad_position(&self) -> Point;
    /// The aPad's thruster use so far.
    fn movement(&self) -> Movement;
}

/// Where the agent is in its cycle.
#[derive(Clone, Debug)]
enum Step {
    /// A cycle starts: ask for the pool.
    Begin,
    /// Waiting for the pool to fill.
    AwaitingPool,
    /// Collecting `route[next - 1]`; `docked` so far.
    Collecting {
        route: Vec<u32>,
        next: usize,
        docked: Vec<u32>,
    },
    /// Charging `docked`.
    Charging { route: Vec<u32>, docked: Vec<u32> },
    /// Releasing `order[next - 1]`.
    Releasing {
        route: Vec<u32>,
        order: Vec<(u32, Point)>,
        next: usize,
    },
}

/// The running cycle's bookkeeping.
#[derive(Clone, Copy, Debug, Default)]
struct CycleStart {
    start_s: f64,
    planned_s: f64,
    moved: Movement,
    arm: Option<usize>,
}

/// The planner of one aPad in its patrol zone.
pub struct ZoneAgent<'a> {
    s: &'a PlannerScenario,
    apad: u32,
    centroid: Point,
    /// Zone members: id and home (original position), m.
    members: Vec<(u32, Point)>,
    selector: Box<dyn Selector>,
    arms: Vec<Heuristic>,
    selector_rng: ChaCha8Rng,
    /// Draws of the Random heuristic and of DE.
    plan_rng: ChaCha8Rng,
    charging: bool,
    step: Step,
    cycle: CycleStart,
    cycles: Vec<CycleRecord>,
}

/// Streams and selector of one zone's agent.
pub struct AgentSetup {
    /// Whether the agent charges at all (`false`: [`Order::Rest`] from the start).
    pub charging: bool,
    pub selector: Box<dyn Selector>,
    pub arms: Vec<Heuristic>,
    pub selector_rng: ChaCha8Rng,
    pub plan_rng: ChaCha8Rng,
}

impl<'a> ZoneAgent<'a> {
    /// The agent of aPad `apad` (id) for the zone of `members` (id, home) around `centroid`.
    pub fn new(
        s: &'a PlannerScenario,
        apad: u32,
        centroid: Point,
        members: Vec<(u32, Point)>,
        setup: AgentSetup,
    ) -> Self {
        Self {
            s,
            apad,
            centroid,
            members,
            selector: setup.selector,
            arms: setup.arms,
            selector_rng: setup.selector_rng,
            plan_rng: setup.plan_rng,
            charging: setup.charging,
            step: Step::Begin,
            cycle: CycleStart::default(),
            cycles: Vec::new(),
        }
    }

    /// aPad id.
    pub fn apad(&self) -> u32 {
        self.apad
    }

    /// The zone's aMussel ids.
    pub fn members(&self) -> impl Iterator<Item = u32> + '_ {
        self.members.iter().map(|m| m.0)
    }

    /// The finished charging cycles.
    pub fn cycles(&self) -> &[CycleRecord] {
        &self.cycles
    }

    /// Consumes the agent, giving its finished cycles.
    pub fn into_cycles(self) -> Vec<CycleRecord> {
        self.cycles
    }

    /// The next order, after the previous one ended with `outcome` at the moment `view`
    /// shows.
    pub fn next(&mut self, outcome: Outcome, view: &dyn ZoneView) -> Result<Order, PlannerError> {
        if !self.charging {
            return Ok(Order::Rest);
        }
        loop {
            let step = std::mem::replace(&mut self.step, Step::Begin);
            self.step = match step {
                Step::Begin => {
                    self.cycle = CycleStart {
                        start_s: view.time_s(),
                        moved: view.movement(),
                        ..CycleStart::default()
                    };
                    self.step = Step::AwaitingPool;
                    return Ok(Order::AwaitPool {
                        need: self.need(),
                        threshold: self.s.mission.pool_threshold,
                    });
                }
                Step::AwaitingPool => {
                    self.cycle.planned_s = view.time_s();
                    let (arm, route) = self.plan(view)?;
                    self.cycle.arm = arm;
                    Step::Collecting {
                        route,
                        next: 0,
                        docked: Vec::new(),
                    }
                }
                Step::Collecting {
                    route,
                    next,
                    mut docked,
                } => {
                    if next > 0 && outcome == Outcome::Done {
                        docked.push(route[next - 1]);
                    }
                    match route.get(next) {
                        Some(&amussel) => {
                            self.step = Step::Collecting {
                                next: next + 1,
                                route,
                                docked,
                            };
                            return Ok(Order::Collect {
                                amussel,
                                last_known: view.last_known(amussel),
                            });
                        }
                        None if docked.is_empty() => self.finish_cycle(route, view),
                        None => {
                            self.step = Step::Charging {
                                route,
                                docked: docked.clone(),
                            };
                            return Ok(Order::Charge {
                                amussels: docked,
                                threshold: self.s.mission.full_threshold,
                            });
                        }
                    }
                }
                Step::Charging { route, docked } => {
                    let homes: Vec<(u32, Point)> = docked
                        .iter()
                        .map(|&id| Ok((id, self.home(id)?)))
                        .collect::<Result<_, PlannerError>>()?;
                    let order = greedy_redeploy(view.apad_position(), &homes)
                        .into_iter()
                        .map(|id| Ok((id, self.home(id)?)))
                        .collect::<Result<_, PlannerError>>()?;
                    Step::Releasing {
                        route,
                        order,
                        next: 0,
                    }
                }
                Step::Releasing { route, order, next } => match order.get(next) {
                    Some(&(amussel, home)) => {
                        self.step = Step::Releasing {
                            route,
                            order,
                            next: next + 1,
                        };
                        return Ok(Order::Release { amussel, home });
                    }
                    None => self.finish_cycle(route, view),
                },
            };
        }
    }

    /// aMussels collected per cycle.
    fn need(&self) -> usize {
        self.s.fleet.docks.min(self.members.len())
    }

    fn home(&self, id: u32) -> Result<Point, PlannerError> {
        self.members
            .iter()
            .find(|m| m.0 == id)
            .map(|m| m.1)
            .ok_or(PlannerError::UnknownAmussel(id))
    }

    /// The pool at the moment of `view` and the route through it: the selected heuristic's,
    /// or DE's for a zone of at most `docks` aMussels (§3.6).
    fn plan(&mut self, view: &dyn ZoneView) -> Result<(Option<usize>, Vec<u32>), PlannerError> {
        let pool: Vec<Candidate> = self
            .members
            .iter()
            .map(|&(id, _)| Candidate {
                id,
                position: view.last_known(id),
                battery: view.battery(id),
            })
            .filter(|c| c.battery <= self.s.mission.pool_threshold + 1e-9)
            .collect();
        let at = view.apad_position();
        if self.members.len() <= self.s.fleet.docks {
            return Ok((None, self.de_route(at, &pool)?));
        }
        let arm = self.selector.select(&mut self.selector_rng);
        let route = collection_route(
            self.arms[arm],
            at,
            self.centroid,
            &pool,
            self.need(),
            &mut self.plan_rng,
        );
        Ok((Some(arm), route))
    }

    /// DE route from `at` for a zone of at most `docks` aMussels (§3.6: "fewer than 5: DE
    /// directly").
    fn de_route(&mut self, at: Point, pool: &[Candidate]) -> Result<Vec<u32>, PlannerError> {
        let s = self.s;
        let zone_sse = sse(self.members.iter().map(|m| m.1), self.centroid);
        let (k_move, k_charge) = sse_weights(zone_sse);
        let problem = RoutingProblem {
            vehicles: vec![Vehicle {
                position: at,
                speed_m_s: s.fleet.apad_speed_m_s,
                range_m: s.fleet.apad_range_m,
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
            capacity: s.fleet.docks,
            k_idle: s.method.k_idle,
            current_m_s: s.world.current_m_s,
            penalty: s.method.penalty,
        };
        let params = DeParams {
            population: s.method.de.population.min(20),
            ..s.method.de.clone()
        };
        Ok(optimise(&problem, &params, &mut self.plan_rng)?.vector)
    }

    /// Closes the cycle at the moment of `view`: its indices, the selector's feedback, the
    /// record; the next cycle begins.
    fn finish_cycle(&mut self, route: Vec<u32>, view: &dyn ZoneView) -> Step {
        let (a, b) = (self.cycle.start_s, view.time_s());
        let now = view.movement();
        let moved = Movement {
            thruster_s: now.thruster_s - self.cycle.moved.thruster_s,
            distance_m: now.distance_m - self.cycle.moved.distance_m,
        };
        let acts: Vec<&Activity> = self.members.iter().map(|m| view.activity(m.0)).collect();
        let homes: Vec<Point> = self.members.iter().map(|m| m.1).collect();
        let span = (b - a).max(f64::MIN_POSITIVE);
        let uptime =
            100.0 * acts.iter().map(|x| x.active_s(a, b)).sum::<f64>() / (span * acts.len() as f64);
        let cumulative: Vec<f64> = acts
            .iter()
            .map(|x| 100.0 * x.active_s(0.0, b) / b.max(f64::MIN_POSITIVE))
            .collect();
        let (outlier, active_mean) = outlier_and_active(&acts, &homes, self.centroid, a, b);
        let sse_m2 = sse(
            self.members.iter().map(|m| view.last_known(m.0)),
            self.centroid,
        );
        let indices = Indices {
            uptime_pct: uptime,
            movement_s: moved.thruster_s,
            outlier_m: outlier,
            imbalance_pct: std_dev(&cumulative),
            movement_m: moved.distance_m,
        };
        if let Some(arm) = self.cycle.arm {
            self.selector.observe(arm, &indices.to_array());
        }
        self.cycles.push(CycleRecord {
            apad: self.apad,
            cycle: self.cycles.len(),
            start_s: a,
            planned_s: self.cycle.planned_s,
            end_s: b,
            heuristic: self.cycle.arm.map(|i| self.arms[i]),
            route,
            indices,
            sse_m2,
            active_mean,
            fitness: self.selector.fitness(),
        });
        Step::Begin
    }
}
