//! The discrete-event executor: carries a [`ZoneAgent`]'s orders out in closed form.
//! Batteries follow eq. 2.4/2.5 at time scale θ, integrated exactly between events; travel
//! is straight at the aPad's ground speed through the uniform current (thruster failure
//! included); activity intervals are exact, so indices are exact time integrals.
//!
//! Docking takes `dock_s` after the aPad reaches an aMussel and undocking `undock_s` after
//! it reaches the aMussel's home (the aPad holds meanwhile: not movement). An aMussel stops
//! sensing when it surfaces: when the aPad departs for it if `surface_on_departure` (thesis
//! §4.4.2, Fig. 4.32 "Collect"), else on the aPad's arrival; it discharges until docked and
//! senses again once undocked. A collected aMussel has drifted from its home by a random
//! walk drawn from the zone's drift stream.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::PlannerError;
use crate::battery::{
    charged, discharged, minutes_to_charge_to, minutes_to_discharge_to, minutes_to_empty,
};
use crate::geometry::{Point, Vec2, ground_speed};
use crate::indices::Activity;
use crate::scenario::PlannerScenario;

use super::Event;
use super::agent::{Movement, Order, Outcome, ZoneAgent, ZoneView};

/// State of one aMussel.
pub(super) struct Mussel {
    pub id: u32,
    pub home: Point,
    /// Last known position (drifted pick-up point, or home once redeployed).
    pub position: Point,
    /// Battery `u0` at time `t0`; charging if docked, else discharging.
    pub u0: f64,
    pub t0: f64,
    pub docked: bool,
    pub activity: Activity,
}

impl Mussel {
    /// aMussel `id` at `home` with battery `u` at time 0, sensing until it runs out.
    pub fn new(model: &Model, id: u32, home: Point, u: f64) -> Self {
        let mut activity = Activity::default();
        activity.open(0.0, minutes_to_empty(u) / model.min_per_s);
        Self {
            id,
            home,
            position: home,
            u0: u,
            t0: 0.0,
            docked: false,
            activity,
        }
    }
}

/// Mission-wide constants of the event model.
pub(super) struct Model<'a> {
    pub s: &'a PlannerScenario,
    /// Simulated minutes per real second, θ / 60.
    pub min_per_s: f64,
}

impl<'a> Model<'a> {
    pub fn new(s: &'a PlannerScenario) -> Self {
        Self {
            s,
            min_per_s: s.mission.time_scale / 60.0,
        }
    }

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
            t + self.s.fleet.undock_s,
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
        match &self.s.fleet.thruster_failure {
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
        let speed = |v: f64| ground_speed(from, to, v, self.s.world.current_m_s).unwrap_or(v);
        let v = self.s.fleet.apad_speed_m_s;
        match &self.s.fleet.thruster_failure {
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
        let covered = match &self.s.fleet.thruster_failure {
            Some(f) => {
                full * (f.at_s.min(stop) - t).max(0.0) + slow * (stop - t.max(f.at_s)).max(0.0)
            }
            None => full * (stop - t),
        };
        covered.min(d)
    }
}

/// One aPad's zone in the event model: its aMussels, its position and logs, the clock.
pub(super) struct ZoneSim<'a, 'm> {
    pub model: &'a Model<'a>,
    pub apad: u32,
    pub position: Point,
    pub mussels: Vec<&'m mut Mussel>,
    pub movement: Movement,
    pub drift_rng: ChaCha8Rng,
    pub events: &'a mut Vec<Event>,
    pub t: f64,
}

impl ZoneView for ZoneSim<'_, '_> {
    fn time_s(&self) -> f64 {
        self.t
    }
    fn battery(&self, amussel: u32) -> f64 {
        self.mussel(amussel)
            .map_or(0.0, |m| self.model.battery(m, self.t))
    }
    fn last_known(&self, amussel: u32) -> Point {
        self.mussel(amussel).map_or(self.position, |m| m.position)
    }
    fn activity(&self, amussel: u32) -> &Activity {
        static NONE: Activity = Activity::EMPTY;
        self.mussel(amussel).map_or(&NONE, |m| &m.activity)
    }
    fn apad_position(&self) -> Point {
        self.position
    }
    fn movement(&self) -> Movement {
        self.movement
    }
}

impl ZoneSim<'_, '_> {
    /// Carries `agent`'s orders out until the mission ends.
    pub fn run(&mut self, agent: &mut ZoneAgent) -> Result<(), PlannerError> {
        let end = self.model.s.mission.mission_s;
        let mut outcome = Outcome::Start;
        loop {
            let order = agent.next(outcome, self)?;
            match self.execute(order)? {
                Some(o) if self.t < end => outcome = o,
                _ => return Ok(()),
            }
        }
    }

    /// Carries `order` out; `None` when the mission ends first.
    fn execute(&mut self, order: Order) -> Result<Option<Outcome>, PlannerError> {
        let s = self.model.s;
        let end = s.mission.mission_s;
        let t = self.t;
        match order {
            Order::AwaitPool { need, threshold } => {
                let mut crossings: Vec<f64> = self
                    .mussels
                    .iter()
                    .map(|m| {
                        t + minutes_to_discharge_to(self.model.battery(m, t), threshold)
                            / self.model.min_per_s
                    })
                    .collect();
                crossings.sort_by(f64::total_cmp);
                self.t = crossings[need - 1].max(t);
            }
            Order::Collect { amussel, .. } => {
                let k = self.index_of(amussel)?;
                let drifted = self.drifted(k, t);
                if s.mission.surface_on_departure {
                    self.mussels[k].activity.close(t);
                    self.log("surfaced", k);
                }
                let Some(arrived) = self.travel(drifted, t) else {
                    return Ok(None);
                };
                // Surfaced on arrival at the latest; docking takes `dock_s`.
                self.mussels[k].activity.close(arrived);
                self.t = arrived + s.fleet.dock_s;
                if self.t >= end {
                    return Ok(None);
                }
                let (model, m) = (self.model, &mut self.mussels[k]);
                m.position = drifted;
                m.u0 = model.battery(m, self.t);
                m.t0 = self.t;
                m.docked = true;
                self.log("docked", k);
            }
            Order::Charge {
                amussels,
                threshold,
            } => {
                let mut full = t;
                for id in amussels {
                    let m = &self.mussels[self.index_of(id)?];
                    full = full
                        .max(m.t0 + minutes_to_charge_to(m.u0, threshold) / self.model.min_per_s);
                }
                self.t = full;
            }
            Order::Rest => self.t = end,
            Order::Release { amussel, home } => {
                let k = self.index_of(amussel)?;
                let Some(arrived) = self.travel(home, t) else {
                    return Ok(None);
                };
                self.t = arrived;
                self.model.undock(&mut *self.mussels[k], arrived);
                self.log("undocked", k);
                // The aPad waits while the aMussel detaches.
                self.t += s.fleet.undock_s;
            }
        }
        Ok(Some(Outcome::Done))
    }

    fn mussel(&self, id: u32) -> Option<&Mussel> {
        self.mussels.iter().find(|m| m.id == id).map(|m| &**m)
    }

    fn index_of(&self, id: u32) -> Result<usize, PlannerError> {
        self.mussels
            .iter()
            .position(|m| m.id == id)
            .ok_or(PlannerError::UnknownAmussel(id))
    }

    fn log(&mut self, kind: &'static str, k: usize) {
        let m = &*self.mussels[k];
        let battery = self.model.battery(m, self.t);
        self.events.push(Event {
            t_s: self.t,
            apad: self.apad,
            kind,
            amussel: m.id,
            battery,
        });
    }

    /// Where aMussel `k` is at `t`: home plus a random walk since its last deployment,
    /// N(0, a²/3 · Δt) per axis for per-second U(−a, a) steps.
    fn drifted(&mut self, k: usize, t: f64) -> Point {
        let m = &self.mussels[k];
        let a = self.model.s.world.drift_m_s;
        if a == 0.0 {
            return m.home;
        }
        let sigma = a * ((t - m.t0).max(0.0) / 3.0).sqrt();
        match Normal::new(0.0, sigma) {
            Ok(n) => m.home.offset(Vec2::new(
                n.sample(&mut self.drift_rng),
                n.sample(&mut self.drift_rng),
            )),
            Err(_) => m.home,
        }
    }

    /// Moves the aPad to `to` leaving at `t`; `None` (time clipped) if the mission ends first.
    fn travel(&mut self, to: Point, t: f64) -> Option<f64> {
        let end = self.model.s.mission.mission_s;
        let arrived = self.model.arrival(self.position, to, t);
        self.movement.thruster_s += arrived.min(end) - t;
        self.movement.distance_m += self.model.covered_m(self.position, to, t, arrived.min(end));
        self.position = to;
        (arrived < end).then_some(arrived)
    }
}
