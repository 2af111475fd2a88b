//! The physical executor: the planner's [`ZoneAgent`]s drive rapier aPads through transit,
//! docking, charging and redeployment in one shared world.
//!
//! Every camera tick (0.1 s) each aPad carries its current order one step further, then the
//! world steps to the next tick:
//! - `AwaitPool`: loitering where it is ([`Primitive::Loiter`]: thrusters off inside a
//!   watch circle of [`WATCH_RADIUS_M`], back to its centre when the wind or current has
//!   carried the aPad out of it), until `need` zone aMussels have reported a battery at or
//!   below the threshold.
//! - `Collect`: the aMussel is told to surface; the aPad goes to where it was last known
//!   (`GoTo` at the planner's speed through the water) until it is within
//!   [`DOCKING_RANGE_M`] of it, then docks it with the docking loop on a free dock (its
//!   transit, pan, search, visual servo and grasp; the loop's [`Eyes`] are the vision's
//!   measurement model or the rendered Kinect); once the dock's slot sensor latches, the aPad
//!   waits up to [`IDENTIFY_S`] for the aMussels' reports: done when the one it went for
//!   reports that it senses the coils' current; another one reporting so, or none, is let
//!   go where it was caught (`shed`) and the collection fails.
//! - `Charge`: loitering where it is until every docked aMussel reports a battery above
//!   the threshold; it charges through the coils per eq. 2.5 at the aMussels' θ.
//! - `Release`: `GoTo` its home, open the shutter; once the dock has let it go it is told
//!   to sink, and the aPad leaves after [`RELEASE_SETTLE_S`].
//!
//! What the agents see is what the aPads were told ([`Knowledge`]): each aMussel's battery
//! from its last report over the acoustic and Wi-Fi links, where it was released (its home
//! at the start; the reports' GPS fixes are too coarse to improve on that: > 20 m on
//! surfacing, stale under water), its sensing record (which it keeps itself: it knows when
//! it is surfaced or charging), and each aPad's own navigation estimate and thruster log.
//! The aPad keeps its own record of which dock holds which aMussel. The truth is read
//! only for the event log (batteries, a shed aMussel nobody named) and the uptime score.
//!
//! The planner numbers aMussels and aPads 1, 2, … in scenario order, and the fleet is
//! spawned with the same numbers as vessel ids: planner aMussel `n` is [`AmusselId`]`(n)` and
//! `knowledge[n - 1]`.

use lagoon_planner::geometry::Point;
use lagoon_planner::indices::Activity;
use lagoon_planner::mission::agent::{Movement, Order, Outcome, ZoneAgent, ZoneView};
use lagoon_planner::mission::{
    CycleRecord, Event, Method, MissionResult, StartState, mission_result,
};
use lagoon_planner::partition::Partition;
use lagoon_planner::scenario::PlannerScenario;
use lagoon_vessels::buoyancy_engine::BuoyancyMode;
use lagoon_vessels::docking::{Phase, PhaseChange};
use lagoon_vessels::docks::ShutterCommand;
use lagoon_vessels::primitives::{Primitive, PrimitiveStatus};
use lagoon_vessels::{AmusselId, ApadId};
use serde::Serialize;

use super::MissionError;
use super::range::{DrainLog, short_of_range};
use crate::closed_loop::{DockingLoop, Eyes, LoopError, LoopParams};
use crate::scenario::ShoreCharger;
use crate::simulation::Simulation;

/// The mission's tick, the docking camera's period (s).
pub const TICK_S: f64 = 0.1;
/// Range from the aMussel's last known position at which docking proper takes over from
/// the mission's transit (m): inside the camera's ≈ 6 m reach, beyond the docking loop's
/// own transit stop.
pub const DOCKING_RANGE_M: f32 = 6.0;
/// How long the aPad holds after a release, for the aMussel to sink clear of the prongs (s).
/// Told to sink, an aMussel stays at the surface ≈ 25 s while its piston draws in, and its
/// cap is 0.3 m down ≈ 30 s after (the prongs reach 0.16 m below the waterline); an aPad
/// that left after 5 s carried it along in the open dock to its next stop (8 m, pool
/// mission seed 0, BENCHMARKS.md).
pub const RELEASE_SETTLE_S: f64 = 30.0;
/// How long an aPad waits after a capture for the caught aMussel to report that it is
/// charging (s): five of its Wi-Fi report periods.
pub const IDENTIFY_S: f64 = 5.0;
/// Longest a release may take once at the home before the aPad gives up waiting for the
/// dock to let go (s).
pub const RELEASE_TIMEOUT_S: f64 = 60.0;
/// Most orders one aPad may begin in one tick (orders that end at once, e.g. a pool that is
/// already full, follow each other within the tick).
const MAX_ORDERS_PER_TICK: usize = 16;
/// Failed docking attempts in a row after which the mission reports an aMussel lost (an
/// event `lost`; the planner goes on asking for it, as it would for a silent one).
pub const LOST_AFTER_FAILURES: u32 = 3;
/// Victory radius of the mission's transits (m).
const ARRIVED_M: f32 = 0.5;

/// How long a plugged-in aPad waits for the charger's current before it gives up (s).
pub const CHARGER_TIMEOUT_S: f64 = 60.0;
/// How long after giving up on the charger (`charger_missed`) an aPad works on before it
/// tries it again (s). *assumed*: long enough that a charger which gives nothing costs a
/// few per cent of the mission, not every order.
pub const CHARGER_RETRY_AFTER_S: f64 = 600.0;
/// Radius of the watch circle an aPad keeps while it waits, charges or rests (m), around
/// where its navigation put it when the order began. *assumed*: the thesis does not say
/// how the aPad keeps station; 3 m keeps it well inside its zone at a few seconds of
/// thrust per return.
pub const WATCH_RADIUS_M: f32 = 3.0;

/// What the aPads know of every aMussel (index `i` is aMussel id `i + 1`).
#[derive(Clone, Debug)]
pub struct Knowledge {
    pub home: Point,
    /// Last reported primary battery, 0..1.
    pub battery: f64,
    /// Where it was released (its home at the start), m.
    pub last_known: Point,
    /// When it sensed, as it keeps it.
    pub activity: Activity,
    sensing: bool,
    /// Docking attempts on it that failed since its last capture.
    failed_attempts: u32,
    /// When its reports last said it senses a charging current (s).
    charging_heard_s: Option<f64>,
}

/// One docking attempt of a mission.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DockingAttempt {
    pub apad: ApadId,
    pub amussel: AmusselId,
    pub dock: usize,
    /// When the docking loop started and ended (s).
    pub start_s: f64,
    pub end_s: f64,
    /// The dock captured the aMussel.
    pub captured: bool,
    pub final_phase: Phase,
    /// The docking controller's phases.
    pub timeline: Vec<PhaseChange>,
}

/// The order an aPad is carrying out.
enum Task<E: Eyes> {
    /// Idle to the end of the mission.
    Rest,
    Await {
        need: usize,
        threshold: f64,
        members: Vec<u32>,
    },
    /// Heading for the aMussel's last known position.
    Approach {
        amussel: u32,
        target: Point,
    },
    /// Docking it.
    Dock {
        amussel: u32,
        run: Box<DockingLoop<E>>,
    },
    Charge {
        amussels: Vec<u32>,
        threshold: f64,
    },
    /// A dock's slot sensor latched a capture at `since_s`: waiting up to [`IDENTIFY_S`]
    /// for a report of an aMussel that senses its charging current, to learn whether it is
    /// `amussel`, the one the aPad went for (a neighbour may be caught instead).
    Identify {
        amussel: u32,
        dock: usize,
        since_s: f64,
        attempt: Box<DockingAttempt>,
    },
    /// Letting go of what `dock` caught instead of the one the aPad went for (`amussel`
    /// when its report named it; shutter opened at `opened_s`); the collection then failed.
    Shed {
        amussel: Option<u32>,
        dock: usize,
        opened_s: f64,
    },
    /// Going to the shore charger (`quiet_since_s` none), then plugged in there with
    /// whatever it carries, no charge current since `quiet_since_s` (its plugging in, or
    /// the last tick the current flowed); then `resume` is taken up ([`Resume`]).
    Recharge {
        resume: Resume,
        quiet_since_s: Option<f64>,
    },
    /// Going home with it; then releasing from `opened_s` on.
    Release {
        amussel: u32,
        home: Point,
        opened_s: Option<f64>,
        free_s: Option<f64>,
    },
}

/// What an aPad takes up again once it is recharged.
#[derive(Clone, Debug, PartialEq)]
enum Resume {
    /// The outcome of the order that had ended, for its planner.
    Outcome(Outcome),
    /// The order its planner had given, put off because its leg was short of range.
    Order(Order),
}

/// An order one tick on: the order still going (none once it has ended), and its outcome
/// once it has.
type TaskStep<E> = (Option<Task<E>>, Option<Outcome>);

impl<E: Eyes> Task<E> {
    /// The order this task can leave for the charger and take up again afterwards: waiting
    /// for the pool, charging in place, carrying an aMussel home before its dock opens;
    /// none for the others (a collection turns back instead, a docking or a release in
    /// progress runs out).
    fn resumable(&self) -> Option<Order> {
        match self {
            Task::Release {
                amussel,
                home,
                opened_s: None,
                ..
            } => Some(Order::Release {
                amussel: *amussel,
                home: *home,
            }),
            Task::Await {
                need, threshold, ..
            } => Some(Order::AwaitPool {
                need: *need,
                threshold: *threshold,
            }),
            Task::Charge {
                amussels,
                threshold,
            } => Some(Order::Charge {
                amussels: amussels.clone(),
                threshold: *threshold,
            }),
            _ => None,
        }
    }

    /// The order's name in logs.
    fn name(&self) -> &'static str {
        match self {
            Task::Rest => "rest",
            Task::Await { .. } => "await pool",
            Task::Approach { .. } => "transit",
            Task::Dock { .. } => "docking",
            Task::Identify { .. } => "docking",
            Task::Charge { .. } => "charging",
            Task::Shed { .. } => "letting go",
            Task::Release { .. } => "redeploy",
            Task::Recharge { .. } => "recharging",
        }
    }
}

/// A mission after one tick, for observers (logs, plots, progress).
pub struct MissionView<'m> {
    /// Mission time, s.
    pub time_s: f64,
    /// The world, for logging (truth included).
    pub sim: &'m Simulation,
    /// Each aPad's current order, in fleet order.
    pub tasks: Vec<&'static str>,
    /// The planner's events and every aPad's finished cycles so far.
    pub events: &'m [Event],
    pub cycles: Vec<&'m [CycleRecord]>,
    /// What the aPads know of every aMussel.
    pub knowledge: &'m [Knowledge],
    /// Every docking attempt that has ended, in the order they ended.
    pub attempts: &'m [DockingAttempt],
}

/// One aPad: its planner, its current order and its logs.
struct ApadRun<'a, E: Eyes> {
    id: ApadId,
    agent: ZoneAgent<'a>,
    task: Option<Task<E>>,
    /// The outcome of the order last ended, for the agent's next call.
    outcome: Option<Outcome>,
    movement: Movement,
    last_estimate: [f32; 2],
    last_moving_s: f64,
    /// The aMussels this aPad knows it holds, and in which dock: its own record, from
    /// the slot sensors and the aMussels' reports ([`Task::Identify`]).
    held: Vec<(u32, usize)>,
    /// When its own battery gauge first read empty (s): an event `flat`.
    flat_s: Option<f64>,
    /// Not before this time does it try the charger again (s): set when it gave up on it.
    charger_retry_s: f64,
    /// What moving has cost its pack, from its own gauge.
    drain: DrainLog,
    /// Its gauge at the last tick.
    last_charge: f32,
}

/// How docking is set up for one attempt: the loop's parameters for aPad `apad_id` and
/// dock `dock`, and the eyes it sees with.
pub trait DockingKit {
    type Eyes: Eyes;
    fn params(&self, apad_id: ApadId, dock: usize, reported_m: [f32; 2]) -> LoopParams;
    fn eyes(&mut self, sim: &Simulation, params: &LoopParams) -> Result<Self::Eyes, LoopError>;
    /// Takes back the eyes of a finished attempt (e.g. their renderer, for the next one).
    fn recycle(&mut self, _eyes: Self::Eyes) {}
}

/// A mission on the physical testbed.
pub struct PhysicsMission<'a, K: DockingKit> {
    s: &'a PlannerScenario,
    sim: Simulation,
    kit: K,
    apads: Vec<ApadRun<'a, K::Eyes>>,
    knowledge: Vec<Knowledge>,
    events: Vec<Event>,
    homes: Vec<Point>,
    part: Partition,
    /// Every docking attempt, in the order they ended.
    pub attempts: Vec<DockingAttempt>,
    steps_per_tick: u64,
    /// Where the aPads recharge their own packs, if anywhere.
    charger: Option<ShoreCharger>,
}

impl<'a, K: DockingKit> PhysicsMission<'a, K> {
    /// The mission of `agents` (one per aPad, in the fleet's order) on `sim`, whose aMussel
    /// `i` has id `i + 1` and starts as `start` says.
    pub fn new(
        s: &'a PlannerScenario,
        sim: Simulation,
        kit: K,
        (start, part): (&StartState, Partition),
        agents: Vec<ZoneAgent<'a>>,
    ) -> Self {
        let steps_per_tick = (TICK_S / f64::from(sim.world.dt_s())).round().max(1.0) as u64;
        let knowledge = start
            .homes
            .iter()
            .zip(&start.batteries)
            .map(|(&home, &battery)| {
                let mut activity = Activity::default();
                activity.open(0.0, f64::INFINITY);
                Knowledge {
                    home,
                    battery,
                    last_known: home,
                    activity,
                    sensing: true,
                    charging_heard_s: None,
                    failed_attempts: 0,
                }
            })
            .collect();
        let apads = agents
            .into_iter()
            .zip(sim.fleet.apads())
            .map(|(agent, a)| ApadRun {
                id: a.id(),
                agent,
                task: None,
                outcome: Some(Outcome::Start),
                movement: Movement::default(),
                last_estimate: a.estimate().position_m,
                last_moving_s: a.moving_s(),
                held: Vec::new(),
                flat_s: None,
                charger_retry_s: 0.0,
                drain: DrainLog::default(),
                last_charge: a.battery().charge(),
            })
            .collect();
        Self {
            s,
            sim,
            kit,
            apads,
            knowledge,
            events: Vec::new(),
            homes: start.homes.clone(),
            part,
            attempts: Vec::new(),
            steps_per_tick,
            charger: None,
        }
    }

    /// Lets the aPads recharge at `charger` (see [`ShoreCharger`]).
    pub fn with_shore_charger(mut self, charger: Option<ShoreCharger>) -> Self {
        self.charger = charger;
        self
    }

    /// Mission time, s.
    pub fn time_s(&self) -> f64 {
        self.sim.world.time_s()
    }

    /// The simulation (for logs and plots).
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }

    /// What an observer sees after a tick: the world, every aPad's order, the planner's
    /// events and finished cycles so far.
    pub fn view(&self) -> MissionView<'_> {
        MissionView {
            time_s: self.time_s(),
            sim: &self.sim,
            tasks: self
                .apads
                .iter()
                .map(|a| a.task.as_ref().map_or("idle", Task::name))
                .collect(),
            events: &self.events,
            cycles: self.apads.iter().map(|a| a.agent.cycles()).collect(),
            knowledge: &self.knowledge,
            attempts: &self.attempts,
        }
    }

    /// Runs one camera tick: every aPad's order a step further, then the world. `false`
    /// once the mission time is up.
    pub fn tick(&mut self) -> Result<bool, MissionError> {
        let t = self.time_s();
        if t >= self.s.mission.mission_s {
            return Ok(false);
        }
        self.hear();
        for p in 0..self.apads.len() {
            self.log_movement(p);
            self.log_flat(p);
            // Orders that end at once follow each other within the tick, a bounded number.
            for _ in 0..MAX_ORDERS_PER_TICK {
                if let Some(outcome) = self.apads[p].outcome.take() {
                    if self.needs_charge(p) {
                        self.begin_recharge(p, outcome)?;
                        continue;
                    }
                    let order = {
                        let run = &mut self.apads[p];
                        let view = View {
                            t,
                            knowledge: &self.knowledge,
                            apad_position: point(run.last_estimate),
                            movement: run.movement,
                        };
                        run.agent.next(outcome, &view)?
                    };
                    self.begin_in_range(p, order)?;
                }
                match self.advance(p)? {
                    Some(outcome) => self.apads[p].outcome = Some(outcome),
                    None => break,
                }
            }
        }
        for _ in 0..self.steps_per_tick {
            self.sim.step().map_err(LoopError::from)?;
        }
        Ok(true)
    }

    /// Runs to the end of the mission.
    pub fn run(&mut self) -> Result<(), MissionError> {
        while self.tick()? {}
        Ok(())
    }

    /// The mission's result (indices, cycles, events), as [`mission_result`] makes it at
    /// every fidelity.
    pub fn finish(self, method: Method, seed: u64) -> MissionResult {
        let movement = self
            .apads
            .iter()
            .fold(Movement::default(), |m, a| Movement {
                thruster_s: m.thruster_s + a.movement.thruster_s,
                distance_m: m.distance_m + a.movement.distance_m,
            });
        let activities: Vec<&Activity> = self.knowledge.iter().map(|k| &k.activity).collect();
        let cycles = self
            .apads
            .into_iter()
            .flat_map(|a| a.agent.into_cycles())
            .collect();
        mission_result(
            self.s,
            (method, seed),
            self.part,
            (&self.homes, &activities),
            movement,
            cycles,
            self.events,
        )
    }

    /// Takes in the reports the aPads received and every aMussel's own sensing state.
    fn hear(&mut self) {
        let t = self.time_s();
        for r in self.sim.fleet.take_reports() {
            // The report's GPS fix is not taken: its error is > 20 m on surfacing and its
            // last fix goes stale under water; where the aPad released it is better.
            if let Some(k) = self.knowledge.get_mut(r.amussel.0 as usize - 1) {
                k.battery = f64::from(r.primary);
                if r.charging {
                    k.charging_heard_s = Some(r.time_s);
                }
            }
        }
        for (k, m) in self.knowledge.iter_mut().zip(self.sim.fleet.amussels()) {
            let sensing = m.active();
            if sensing != k.sensing {
                if sensing {
                    k.activity.open(t, f64::INFINITY);
                } else {
                    k.activity.close(t);
                }
                k.sensing = sensing;
            }
        }
    }

    /// The aPad's own log: thruster time and the distance its estimate moved meanwhile, what
    /// its gauge fell by while it moved off the charger, and how fast its `GoTo` transits
    /// went.
    fn log_movement(&mut self, p: usize) {
        let a = &self.sim.fleet.apads()[p];
        let run = &mut self.apads[p];
        let (now, moving) = (a.estimate().position_m, a.moving_s());
        let charge = a.battery().charge();
        if moving > run.last_moving_s {
            let (dt, metres) = (
                moving - run.last_moving_s,
                f64::from((now[0] - run.last_estimate[0]).hypot(now[1] - run.last_estimate[1])),
            );
            run.movement.thruster_s += dt;
            run.movement.distance_m += metres;
            let dropped = f64::from(run.last_charge - charge);
            if !a.on_charger() {
                run.drain.log(dt, dropped);
                if matches!(a.primitive(), Primitive::GoTo { .. })
                    && a.status() == PrimitiveStatus::Running
                {
                    run.drain.log_transit(dt, metres, dropped);
                }
            }
        }
        run.last_estimate = now;
        run.last_moving_s = moving;
        run.last_charge = charge;
    }

    /// An event `flat` the first tick aPad `p`'s own battery reads empty.
    fn log_flat(&mut self, p: usize) {
        let charge = self.sim.fleet.apads()[p].battery().charge();
        if self.apads[p].flat_s.is_none() && charge <= 0.0 {
            self.apads[p].flat_s = Some(self.time_s());
            self.apad_event(p, "flat");
        }
    }

    fn event(&mut self, p: usize, kind: &'static str, amussel: u32) {
        let battery = self
            .sim
            .fleet
            .amussel(AmusselId(amussel))
            .map_or(f64::NAN, |m| f64::from(m.batteries().primary));
        self.events.push(Event {
            t_s: self.time_s(),
            apad: self.apads[p].id.0,
            kind,
            amussel,
            battery,
        });
    }

    /// Whether aPad `p` should recharge before its next order: there is a charger and its
    /// own gauge reads below the charger's threshold (and not empty: it could not get
    /// there). What it carries rides along: a cycle with four aMussels aboard can take a
    /// third of the pack, so waiting for an empty aPad strands it.
    /// After a `charger_missed` it works on for [`CHARGER_RETRY_AFTER_S`] first.
    fn needs_charge(&self, p: usize) -> bool {
        let charge = self.sim.fleet.apads()[p].battery().charge();
        wants_charge(
            self.charger.as_ref(),
            charge,
            self.time_s(),
            self.apads[p].charger_retry_s,
        )
    }

    /// Whether aPad `p`, going `via` a point (none: straight) to the charger, would reach
    /// it with less than the charger's `reserve`: at the drain its gauge has shown while
    /// moving, for as long as its transits have lately taken over the distance its own
    /// estimate gives. Never without a charger, with an empty gauge (it could not get
    /// there), or before its retry after a `charger_missed`.
    fn short_of_range(&self, p: usize, via: Option<Point>) -> bool {
        let run = &self.apads[p];
        let charge = self.sim.fleet.apads()[p].battery().charge();
        self.charger.is_some_and(|c| {
            let (x, y) = c.charger.position_m;
            let charger = Point::new(f64::from(x), f64::from(y));
            let from = point(run.last_estimate);
            let metres = via.map_or(from.distance(charger), |via| {
                from.distance(via) + via.distance(charger)
            });
            self.time_s() >= run.charger_retry_s
                && charge > 0.0
                && short_of_range(
                    f64::from(charge),
                    run.drain.rate_per_s(),
                    run.drain.leg_s(metres, self.s.fleet.apad_speed_m_s),
                    f64::from(c.reserve),
                )
        })
    }

    /// Sends aPad `p` to the charger; `resume` goes to its planner once it is charged.
    fn begin_recharge(&mut self, p: usize, resume: Outcome) -> Result<(), MissionError> {
        if let Some(task) = self.recharge(p, Resume::Outcome(resume))? {
            self.apads[p].task = Some(task);
        }
        Ok(())
    }

    /// Starts `order` on aPad `p`, or first recharges if its leg (to the aMussel, or home
    /// with one) and the way on to the charger, or for an order in place (waiting for the
    /// pool, charging) the way to the charger, would leave less than the charger's
    /// `reserve` ([`Self::short_of_range`]); the order follows then. Resting to the end
    /// needs no range.
    fn begin_in_range(&mut self, p: usize, order: Order) -> Result<(), MissionError> {
        let via = match &order {
            Order::Collect { last_known, .. } => Some(Some(*last_known)),
            Order::Release { home, .. } => Some(Some(*home)),
            Order::Rest => None,
            Order::AwaitPool { .. } | Order::Charge { .. } => Some(None),
        };
        let short = via.is_some_and(|via| self.short_of_range(p, via));
        if short && let Some(task) = self.recharge(p, Resume::Order(order.clone()))? {
            self.apads[p].task = Some(task);
            return Ok(());
        }
        self.begin(p, order)
    }

    /// Commands aPad `p` to the charger (event `recharging`) and returns the task of
    /// recharging there; none without a charger.
    fn recharge(
        &mut self,
        p: usize,
        resume: Resume,
    ) -> Result<Option<Task<K::Eyes>>, MissionError> {
        let Some(c) = self.charger else {
            return Ok(None);
        };
        let (x, y) = c.charger.position_m;
        let id = self.apads[p].id;
        self.sim.fleet.command(
            id,
            Primitive::GoTo {
                target_m: [x, y],
                speed_m_s: self.s.fleet.apad_speed_m_s as f32,
                victory_radius_m: ARRIVED_M,
            },
        )?;
        self.apad_event(p, "recharging");
        Ok(Some(Task::Recharge {
            resume,
            quiet_since_s: None,
        }))
    }

    /// An event about aPad `p` itself: `amussel` 0, `battery` its own gauge.
    fn apad_event(&mut self, p: usize, kind: &'static str) {
        let battery = f64::from(self.sim.fleet.apads()[p].battery().charge());
        self.events.push(Event {
            t_s: self.time_s(),
            apad: self.apads[p].id.0,
            kind,
            amussel: 0,
            battery,
        });
    }

    /// Carries aPad `p`'s recharge one tick further: plug in on arrival (moored by the
    /// charger's line, its thrusters stop; if the line does not reach, it holds station),
    /// unplug when charged (event `recharged`) or when no charge current flowed for
    /// [`CHARGER_TIMEOUT_S`] in a row (event `charger_missed`; it tries again no sooner than
    /// [`CHARGER_RETRY_AFTER_S`] later).
    fn advance_recharge(
        &mut self,
        p: usize,
        resume: Resume,
        quiet_since_s: Option<f64>,
    ) -> Result<TaskStep<K::Eyes>, MissionError> {
        let (t, id) = (self.time_s(), self.apads[p].id);
        let Some(c) = self.charger else {
            return self.resume(p, resume);
        };
        let a = &self.sim.fleet.apads()[p];
        let (charge, live, status) = (a.battery().charge(), a.on_charger(), a.status());
        let waiting = |quiet_since_s| Task::Recharge {
            resume: resume.clone(),
            quiet_since_s,
        };
        let Some(since) = quiet_since_s else {
            if !matches!(status, PrimitiveStatus::Arrived | PrimitiveStatus::Holding) {
                return Ok((Some(waiting(None)), None));
            }
            let sim = &mut self.sim;
            sim.fleet.plug(&mut sim.world, id, Some(c.charger))?;
            if sim.fleet.apads()[p].moored() {
                sim.fleet.command(id, Primitive::Idle)?;
            }
            return Ok((Some(waiting(Some(t))), None));
        };
        match plugged_step(since, t, live, charge, c.recharge_to) {
            Plugged::Wait { quiet_since_s } => Ok((Some(waiting(Some(quiet_since_s))), None)),
            done => {
                let sim = &mut self.sim;
                sim.fleet.plug(&mut sim.world, id, None)?;
                if done == Plugged::Charged {
                    self.apad_event(p, "recharged");
                } else {
                    self.apad_event(p, "charger_missed");
                    self.apads[p].charger_retry_s = retry_after_miss(t);
                }
                self.resume(p, resume)
            }
        }
    }

    /// Takes up `resume` on aPad `p` after its recharge: the ended order's outcome goes to
    /// its planner; an order put off begins now, without a second range check (a full pack
    /// is the most it can have).
    fn resume(&mut self, p: usize, resume: Resume) -> Result<TaskStep<K::Eyes>, MissionError> {
        Ok(match resume {
            Resume::Outcome(outcome) => (None, Some(outcome)),
            Resume::Order(order) => {
                self.begin(p, order)?;
                (self.apads[p].task.take(), None)
            }
        })
    }

    /// Starts `order` on aPad `p`.
    fn begin(&mut self, p: usize, order: Order) -> Result<(), MissionError> {
        let id = self.apads[p].id;
        let task = match order {
            Order::Rest => {
                self.loiter(p)?;
                Task::Rest
            }
            Order::AwaitPool { need, threshold } => {
                self.loiter(p)?;
                Task::Await {
                    need,
                    threshold,
                    members: self.apads[p].agent.members().collect(),
                }
            }
            Order::Collect {
                amussel,
                last_known,
            } => {
                self.sim
                    .fleet
                    .set_amussel_mode(AmusselId(amussel), BuoyancyMode::Surface)?;
                self.event(p, "surfaced", amussel);
                let target = [last_known.x as f32, last_known.y as f32];
                self.sim.fleet.command(
                    id,
                    Primitive::GoTo {
                        target_m: target,
                        speed_m_s: self.s.fleet.apad_speed_m_s as f32,
                        victory_radius_m: DOCKING_RANGE_M,
                    },
                )?;
                Task::Approach {
                    amussel,
                    target: last_known,
                }
            }
            Order::Charge {
                amussels,
                threshold,
            } => {
                self.loiter(p)?;
                Task::Charge {
                    amussels,
                    threshold,
                }
            }
            Order::Release { amussel, home } => {
                self.sim.fleet.command(
                    id,
                    Primitive::GoTo {
                        target_m: [home.x as f32, home.y as f32],
                        speed_m_s: self.s.fleet.apad_speed_m_s as f32,
                        victory_radius_m: ARRIVED_M,
                    },
                )?;
                Task::Release {
                    amussel,
                    home,
                    opened_s: None,
                    free_s: None,
                }
            }
        };
        self.apads[p].task = Some(task);
        Ok(())
    }

    /// Carries aPad `p`'s order one tick further; its outcome once it has ended.
    fn advance(&mut self, p: usize) -> Result<Option<Outcome>, MissionError> {
        let t = self.time_s();
        let id = self.apads[p].id;
        let Some(task) = self.apads[p].task.take() else {
            return Ok(None);
        };
        if let Some(order) = task.resumable()
            && self.short_of_range(p, None)
        {
            // Its way to the charger grew short during the order (a loiter against the wind
            // or a leg on damaged thrusters): it goes now, with what it carries, and takes
            // the order up again once charged.
            self.apads[p].task = self.recharge(p, Resume::Order(order))?;
            return Ok(None);
        }
        let (task, outcome) = match task {
            Task::Rest => (Some(Task::Rest), None),
            Task::Recharge {
                resume,
                quiet_since_s,
            } => self.advance_recharge(p, resume, quiet_since_s)?,
            Task::Await {
                need,
                threshold,
                members,
            } => {
                let low = members
                    .iter()
                    .filter(|&&m| self.knowledge[m as usize - 1].battery <= threshold + 1e-9)
                    .count();
                let task = Task::Await {
                    need,
                    threshold,
                    members,
                };
                if low >= need {
                    (None, Some(Outcome::Done))
                } else {
                    (Some(task), None)
                }
            }
            Task::Approach { amussel, .. }
                if self.needs_charge(p) || self.short_of_range(p, None) =>
            {
                // Its gauge fell below the charger's threshold on the way, or its way to the
                // charger grew short: it turns back before docking adds to the order, and the
                // collection has failed.
                self.sim
                    .fleet
                    .set_amussel_mode(AmusselId(amussel), BuoyancyMode::Sink)?;
                (self.recharge(p, Resume::Outcome(Outcome::Failed))?, None)
            }
            Task::Approach { amussel, target } => {
                let status = self.sim.fleet.apads()[p].status();
                if matches!(status, PrimitiveStatus::Arrived | PrimitiveStatus::Holding) {
                    match self.free_dock(p) {
                        Some(dock) => {
                            let reported = [target.x as f32, target.y as f32];
                            let params = self.kit.params(id, dock, reported);
                            let eyes = self.kit.eyes(&self.sim, &params)?;
                            let max_s = f64::from(params.docking.timeout_s) + 1.0;
                            let run = DockingLoop::with_eyes(&mut self.sim, eyes, &params, max_s)?;
                            (
                                Some(Task::Dock {
                                    amussel,
                                    run: Box::new(run),
                                }),
                                None,
                            )
                        }
                        None => (None, Some(Outcome::Failed)),
                    }
                } else {
                    (Some(Task::Approach { amussel, target }), None)
                }
            }
            Task::Dock { amussel, mut run } => {
                let run_dock = run.dock();
                let live = run.control(&mut self.sim)?.is_some();
                if live && !run.done() {
                    (Some(Task::Dock { amussel, run }), None)
                } else {
                    let (outcome, eyes) = run.finish_with_eyes();
                    self.kit.recycle(eyes);
                    let attempt = Box::new(DockingAttempt {
                        apad: id,
                        amussel: AmusselId(amussel),
                        dock: run_dock,
                        start_s: outcome.timeline.first().map_or(t, |c| c.time_s),
                        end_s: t,
                        captured: false,
                        final_phase: outcome.final_phase,
                        timeline: outcome.timeline,
                    });
                    // The slot sensor latched something: learn what from the reports.
                    let latched = self.sim.fleet.apads()[p].docks()[run_dock]
                        .captured
                        .is_some();
                    if latched {
                        (
                            Some(Task::Identify {
                                amussel,
                                dock: run_dock,
                                since_s: t,
                                attempt,
                            }),
                            None,
                        )
                    } else {
                        self.failed_attempt(p, *attempt)?;
                        (None, Some(Outcome::Failed))
                    }
                }
            }
            Task::Identify {
                amussel,
                dock,
                since_s,
                mut attempt,
            } => {
                let heard = |k: &Knowledge| k.charging_heard_s.is_some_and(|h| h >= since_s);
                let ours = heard(&self.knowledge[amussel as usize - 1]);
                // Another aMussel that reports charging since, and that no aPad's record
                // holds (the aPads share what they hold over Wi-Fi, as they share the
                // reports), was caught instead.
                let other = (1..=self.knowledge.len() as u32).find(|&m| {
                    m != amussel
                        && heard(&self.knowledge[m as usize - 1])
                        && !self
                            .apads
                            .iter()
                            .any(|a| a.held.iter().any(|&(h, _)| h == m))
                });
                if ours {
                    attempt.captured = true;
                    self.attempts.push(*attempt);
                    self.knowledge[amussel as usize - 1].failed_attempts = 0;
                    self.apads[p].held.push((amussel, dock));
                    self.event(p, "docked", amussel);
                    (None, Some(Outcome::Done))
                } else if other.is_some() || t - since_s >= IDENTIFY_S {
                    self.failed_attempt(p, *attempt)?;
                    // Let it go where it was caught before the aPad goes on; told to sink
                    // when it is known (by its report), else left on the surface.
                    self.sim.fleet.set_shutter(id, dock, ShutterCommand::Open)?;
                    self.event_shed(p, dock, other);
                    (
                        Some(Task::Shed {
                            amussel: other,
                            dock,
                            opened_s: t,
                        }),
                        None,
                    )
                } else {
                    (
                        Some(Task::Identify {
                            amussel,
                            dock,
                            since_s,
                            attempt,
                        }),
                        None,
                    )
                }
            }
            Task::Shed {
                amussel,
                dock,
                opened_s,
            } => {
                let free = self.dock_empty(p, dock);
                if free && let Some(amussel) = amussel {
                    self.sim
                        .fleet
                        .set_amussel_mode(AmusselId(amussel), BuoyancyMode::Sink)?;
                }
                if (free && t - opened_s >= RELEASE_SETTLE_S) || t - opened_s >= RELEASE_TIMEOUT_S {
                    (None, Some(Outcome::Failed))
                } else {
                    (
                        Some(Task::Shed {
                            amussel,
                            dock,
                            opened_s,
                        }),
                        None,
                    )
                }
            }
            Task::Charge {
                amussels,
                threshold,
            } => {
                let full = amussels
                    .iter()
                    .all(|&m| self.knowledge[m as usize - 1].battery > threshold);
                if full {
                    (None, Some(Outcome::Done))
                } else {
                    (
                        Some(Task::Charge {
                            amussels,
                            threshold,
                        }),
                        None,
                    )
                }
            }
            Task::Release {
                amussel,
                home,
                mut opened_s,
                mut free_s,
            } => {
                let status = self.sim.fleet.apads()[p].status();
                // Which dock holds it, by the aPad's own record; let go by its slot sensor.
                let dock = self.apads[p]
                    .held
                    .iter()
                    .find(|&&(m, _)| m == amussel)
                    .map(|&(_, d)| d);
                let arrived = matches!(status, PrimitiveStatus::Arrived | PrimitiveStatus::Holding);
                if opened_s.is_none() && arrived {
                    if let Some(dock) = dock {
                        self.sim.fleet.set_shutter(id, dock, ShutterCommand::Open)?;
                    }
                    opened_s = Some(t);
                }
                let gone = dock.is_none_or(|d| self.dock_empty(p, d));
                if opened_s.is_some() && free_s.is_none() && gone {
                    self.apads[p].held.retain(|&(m, _)| m != amussel);
                    self.sim
                        .fleet
                        .set_amussel_mode(AmusselId(amussel), BuoyancyMode::Sink)?;
                    self.knowledge[amussel as usize - 1].last_known = home;
                    self.event(p, "undocked", amussel);
                    free_s = Some(t);
                }
                let done = free_s.is_some_and(|f| t - f >= RELEASE_SETTLE_S)
                    || opened_s.is_some_and(|o| t - o >= RELEASE_TIMEOUT_S);
                if done {
                    self.sim.fleet.command(id, Primitive::Idle)?;
                    let outcome = if free_s.is_some() {
                        Outcome::Done
                    } else {
                        Outcome::Failed
                    };
                    (None, Some(outcome))
                } else {
                    (
                        Some(Task::Release {
                            amussel,
                            home,
                            opened_s,
                            free_s,
                        }),
                        None,
                    )
                }
            }
        };
        self.apads[p].task = task;
        Ok(outcome)
    }

    /// Keeps aPad `p` within [`WATCH_RADIUS_M`] of where its navigation puts it now.
    fn loiter(&mut self, p: usize) -> Result<(), MissionError> {
        let a = &self.sim.fleet.apads()[p];
        let primitive = Primitive::Loiter {
            target_m: a.estimate().position_m,
            radius_m: WATCH_RADIUS_M,
            speed_m_s: self.s.fleet.apad_speed_m_s as f32,
        };
        let id = a.id();
        self.sim.fleet.command(id, primitive)?;
        Ok(())
    }

    /// Dock `dock` of aPad `p` holds nothing latched, by its slot sensor (what it caught is
    /// on its way out once the shutter is open).
    fn dock_empty(&self, p: usize, dock: usize) -> bool {
        self.sim.fleet.apads()[p].docks()[dock].captured.is_none()
    }

    /// Books a docking attempt that caught nothing it wanted: counts the failure (the
    /// aMussel reported lost after [`LOST_AFTER_FAILURES`] in a row), tells it to go back
    /// down, to be collected another cycle, and stops the aPad.
    fn failed_attempt(&mut self, p: usize, attempt: DockingAttempt) -> Result<(), MissionError> {
        let amussel = attempt.amussel;
        self.attempts.push(attempt);
        let k = &mut self.knowledge[amussel.0 as usize - 1];
        k.failed_attempts += 1;
        if k.failed_attempts == LOST_AFTER_FAILURES {
            self.event(p, "lost", amussel.0);
            if let Some(invariants) = self.sim.invariants_mut() {
                invariants.report_lost(amussel);
            }
        }
        self.sim
            .fleet
            .set_amussel_mode(amussel, BuoyancyMode::Sink)?;
        self.sim.fleet.command(self.apads[p].id, Primitive::Idle)?;
        Ok(())
    }

    /// Logs the shedding of what dock `dock` of aPad `p` holds: `named` by its report, or
    /// (for the log only, never for a decision) the one the world says it is.
    fn event_shed(&mut self, p: usize, dock: usize, named: Option<u32>) {
        let truth = self.sim.fleet.apads()[p].docks()[dock]
            .captured
            .map(|k| self.sim.fleet.amussels()[k].id().0);
        if let Some(m) = named.or(truth) {
            self.event(p, "shed", m);
        }
    }

    /// The first dock of aPad `p` with nothing in it.
    fn free_dock(&self, p: usize) -> Option<usize> {
        self.sim.fleet.apads()[p]
            .docks()
            .iter()
            .position(|d| d.captured.is_none() && d.slot.is_none())
    }
}

/// One aPad's view of its zone when an order ends.
struct View<'k> {
    t: f64,
    knowledge: &'k [Knowledge],
    apad_position: Point,
    movement: Movement,
}

impl View<'_> {
    fn get(&self, amussel: u32) -> Option<&Knowledge> {
        self.knowledge.get((amussel as usize).wrapping_sub(1))
    }
}

impl ZoneView for View<'_> {
    fn time_s(&self) -> f64 {
        self.t
    }
    fn battery(&self, amussel: u32) -> f64 {
        self.get(amussel).map_or(0.0, |k| k.battery)
    }
    fn last_known(&self, amussel: u32) -> Point {
        self.get(amussel)
            .map_or(self.apad_position, |k| k.last_known)
    }
    fn activity(&self, amussel: u32) -> &Activity {
        static NONE: Activity = Activity::EMPTY;
        self.get(amussel).map_or(&NONE, |k| &k.activity)
    }
    fn apad_position(&self) -> Point {
        self.apad_position
    }
    fn movement(&self) -> Movement {
        self.movement
    }
}

fn point([x, y]: [f32; 2]) -> Point {
    Point::new(f64::from(x), f64::from(y))
}

/// Whether an aPad whose own gauge reads `charge` goes to `charger` at `t_s`: below its
/// threshold, not empty, and not before `retry_s` (set when it last gave up on it).
fn wants_charge(charger: Option<&ShoreCharger>, charge: f32, t_s: f64, retry_s: f64) -> bool {
    t_s >= retry_s && charger.is_some_and(|c| charge > 0.0 && charge < c.recharge_below)
}

/// When an aPad that gave up on the charger at `missed_s` may try it again (s).
fn retry_after_miss(missed_s: f64) -> f64 {
    missed_s + CHARGER_RETRY_AFTER_S
}

/// What a plugged-in aPad does at `t_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Plugged {
    /// Charged to the charger's `recharge_to`: it unplugs.
    Charged,
    /// No charge current for [`CHARGER_TIMEOUT_S`] in a row: it gives up.
    Missed,
    /// It waits on, with no current since `quiet_since_s`.
    Wait { quiet_since_s: f64 },
}

/// One tick of a plugged-in aPad with no charge current since `quiet_since_s`, `live`
/// whether the current flows now: a current that comes and goes (a hull at the edge of the
/// reach) keeps it plugged in.
fn plugged_step(
    quiet_since_s: f64,
    t_s: f64,
    live: bool,
    charge: f32,
    recharge_to: f32,
) -> Plugged {
    if charge >= recharge_to {
        Plugged::Charged
    } else if live {
        Plugged::Wait { quiet_since_s: t_s }
    } else if t_s - quiet_since_s > CHARGER_TIMEOUT_S {
        Plugged::Missed
    } else {
        Plugged::Wait { quiet_since_s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::ModelEyes;

    #[test]
    fn waiting_charging_and_carrying_home_are_taken_up_again_after_the_charger() {
        let home = Point::new(3.0, 4.0);
        let release = |opened_s| Task::<ModelEyes>::Release {
            amussel: 7,
            home,
            opened_s,
            free_s: None,
        };
        assert_eq!(
            release(None).resumable(),
            Some(Order::Release { amussel: 7, home })
        );
        assert_eq!(release(Some(1.0)).resumable(), None, "its dock is open");
        let charge = Task::<ModelEyes>::Charge {
            amussels: vec![1, 2],
            threshold: 0.9,
        };
        assert_eq!(
            charge.resumable(),
            Some(Order::Charge {
                amussels: vec![1, 2],
                threshold: 0.9
            })
        );
        let wait = Task::<ModelEyes>::Await {
            need: 2,
            threshold: 0.8,
            members: vec![1, 2, 3],
        };
        assert_eq!(
            wait.resumable(),
            Some(Order::AwaitPool {
                need: 2,
                threshold: 0.8
            })
        );
        let approach = Task::<ModelEyes>::Approach {
            amussel: 7,
            target: home,
        };
        assert_eq!(
            approach.resumable(),
            None,
            "a collection turns back instead"
        );
        assert_eq!(Task::<ModelEyes>::Rest.resumable(), None);
    }

    #[test]
    fn a_plugged_apad_gives_up_only_after_a_minute_without_current_in_a_row() {
        let step = |since, t, live, charge| plugged_step(since, t, live, charge, 0.95);
        assert_eq!(
            step(0.0, 30.0, false, 0.5),
            Plugged::Wait { quiet_since_s: 0.0 }
        );
        assert_eq!(step(0.0, 61.0, false, 0.5), Plugged::Missed);
        // The current flowed at 50 s: the minute counts from then.
        assert_eq!(
            step(0.0, 50.0, true, 0.5),
            Plugged::Wait {
                quiet_since_s: 50.0
            }
        );
        assert_eq!(
            step(50.0, 100.0, false, 0.5),
            Plugged::Wait {
                quiet_since_s: 50.0
            }
        );
        assert_eq!(step(50.0, 111.0, false, 0.5), Plugged::Missed);
        assert_eq!(step(0.0, 500.0, false, 0.95), Plugged::Charged);
        assert_eq!(step(0.0, 10.0, true, 0.96), Plugged::Charged);
    }

    #[test]
    fn after_giving_up_an_apad_waits_before_it_tries_the_charger_again() {
        let charger = ShoreCharger::at((0.0, 0.0));
        let c = Some(&charger);
        assert!(wants_charge(c, 0.2, 10.0, 0.0));
        assert!(!wants_charge(c, 0.4, 10.0, 0.0), "above the threshold");
        assert!(
            !wants_charge(c, 0.0, 10.0, 0.0),
            "empty: it could not get there"
        );
        assert!(!wants_charge(None, 0.2, 10.0, 0.0), "no charger");
        // Given up at 70 s: five minutes on it still works, ten minutes on it tries again.
        let retry = retry_after_miss(70.0);
        assert!(!wants_charge(c, 0.2, 70.0 + 300.0, retry));
        assert!(!wants_charge(c, 0.2, 70.0 + 599.0, retry));
        assert!(wants_charge(c, 0.2, 70.0 + 600.0, retry));
    }
}
