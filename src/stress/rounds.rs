//! The docking activity of a stress run: one aPad docks the scenario's first aMussel again
//! and again, a camera tick (0.1 s) at a time, while the timeline changes the world.
//!
//! A round: the aPad goes to a stand-off point [`RoundsParams::standoff_m`] from where it
//! last had the aMussel (where it let it go, or where it was chasing it when an attempt
//! failed, by its own navigation estimate; the aMussel's home at first), on a bearing that
//! turns by the golden angle every round so the approaches sample every direction to the
//! sun; there it tells the aMussel to surface and waits for its report saying so; then the
//! docking loop (transit, pan, search, visual servo, grasp) docks it on dock
//! `docking.dock`; captured, the aPad holds station while it charges for
//! [`RoundsParams::charge_s`], opens the shutter, tells it to sink once the dock has let it
//! go, and gives it [`RoundsParams::sink_s`] to sink, until its reports say it is under
//! water, before the next round. A failed attempt sends the aMussel down the same way (on
//! the bed it does not drift) before the next round. Nothing here reads
//! the truth: the aPad acts on its estimate, the dock's sensors and the aMussel's reports.

use lagoon_camera::render::Sensor;
use lagoon_engine::angles::wrap_pi;
use lagoon_vessels::buoyancy_engine::BuoyancyMode;
use lagoon_vessels::docking::{Phase, PhaseChange};
use lagoon_vessels::docks::ShutterCommand;
use lagoon_vessels::primitives::{Primitive, PrimitiveStatus};
use lagoon_vessels::{AmusselId, ApadId};
use serde::Serialize;

use crate::closed_loop::{DockingLoop, Eyes, LoopError, LoopSample};
use crate::mission::physics::{DockingKit, RELEASE_SETTLE_S, RELEASE_TIMEOUT_S, TICK_S};
use crate::simulation::Simulation;

/// How the rounds go.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RoundsParams {
    /// Distance of the stand-off point from the release point (m): inside the camera's reach.
    pub standoff_m: f32,
    /// Speed of the reposition (m/s through the water).
    pub reposition_speed_m_s: f32,
    /// Longest reposition before the aMussel is called up wherever the aPad is (s).
    pub reposition_timeout_s: f64,
    /// Longest wait for the aMussel's report that it has surfaced before docking starts (s).
    pub surface_timeout_s: f64,
    /// How long a sinking aMussel is given to reach the bed before the next round (s): its
    /// piston's full stroke takes ≈ 35 s (and waves make a surfaced aMussel report itself
    /// under water now and then).
    pub sink_s: f64,
    /// How long the aPad holds a captured aMussel, charging it (s).
    pub charge_s: f64,
}

impl Default for RoundsParams {
    fn default() -> Self {
        Self {
            standoff_m: 4.5,
            reposition_speed_m_s: 0.6,
            reposition_timeout_s: 120.0,
            surface_timeout_s: 120.0,
            sink_s: 60.0,
            charge_s: 20.0,
        }
    }
}

/// The golden angle (degrees): successive approach bearings never repeat and spread evenly.
const GOLDEN_ANGLE_DEG: f32 = 137.507_77;

/// One docking attempt of the rounds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RoundAttempt {
    pub round: u32,
    /// When the docking loop started and ended (s).
    pub start_s: f64,
    pub end_s: f64,
    pub captured: bool,
    /// From the loop's start to the capture (s).
    pub time_to_dock_s: Option<f64>,
    pub final_phase: Phase,
    /// The camera at the start (IR at night).
    pub sensor: Sensor,
    /// The sun's azimuth relative to the approach (aPad → release point), degrees in
    /// (−180, 180]; 0 = approaching into the sun.
    pub sun_relative_deg: f32,
    /// Sun elevation (degrees) and significant wave height (m) at the start.
    pub sun_elevation_deg: f32,
    pub hs_m: f32,
    /// The captured aMussel charged when the aPad let it go.
    pub charged: bool,
    /// The docking controller's phases.
    pub phases: Vec<PhaseChange>,
}

/// What an aPad is doing in its round.
enum State<E: Eyes> {
    Reposition {
        since_s: f64,
    },
    /// Told to surface; waiting for its report.
    Surfacing {
        since_s: f64,
    },
    Dock {
        run: Box<DockingLoop<E>>,
        attempt: RoundAttempt,
    },
    /// Holding a captured aMussel; the attempt is reported once it is let go.
    Charge {
        until_s: f64,
        attempt: Ended,
    },
    Release {
        opened_s: f64,
        free_s: Option<f64>,
        attempt: Option<Ended>,
    },
}

/// An attempt and its camera ticks.
type Ended = (RoundAttempt, Vec<LoopSample>);

/// Repeated docking of the scenario's first aMussel by its first aPad.
pub struct Rounds<K: DockingKit> {
    sim: Simulation,
    kit: K,
    params: RoundsParams,
    apad: ApadId,
    amussel: AmusselId,
    dock: usize,
    /// Where the aPad last let the aMussel go (its home at first), m.
    last_known: [f32; 2],
    first_bearing_deg: f32,
    round: u32,
    /// When the aMussel's last report was heard, and whether it said it was on the surface.
    last_report: Option<(f64, bool)>,
    state: Option<State<K::Eyes>>,
    /// An attempt that ended this tick, and its camera ticks.
    ended: Option<Ended>,
    steps_per_tick: u64,
}

impl<K: DockingKit> Rounds<K> {
    /// Rounds on `sim` with `kit`, docking with `dock`; `None` without an aPad and an aMussel.
    pub fn new(sim: Simulation, kit: K, dock: usize, params: RoundsParams) -> Option<Self> {
        let apad = sim.fleet.apads().first()?;
        let amussel = sim.fleet.amussels().first()?;
        let last_known = amussel.home_m();
        let from = apad.estimate().position_m;
        let first_bearing_deg = (from[1] - last_known[1])
            .atan2(from[0] - last_known[0])
            .to_degrees();
        let steps_per_tick = (TICK_S / f64::from(sim.world.dt_s())).round().max(1.0) as u64;
        Some(Self {
            apad: apad.id(),
            amussel: amussel.id(),
            sim,
            kit,
            params,
            dock,
            last_known,
            first_bearing_deg,
            round: 0,
            last_report: None,
            state: None,
            ended: None,
            steps_per_tick,
        })
    }

    /// The simulation (for logs and the windows).
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }

    /// The attempt that ended in the last tick, with its camera ticks.
    pub fn take_ended(&mut self) -> Option<Ended> {
        self.ended.take()
    }

    /// What the aPad is doing, for logs.
    pub fn state_name(&self) -> &'static str {
        match self.state {
            None | Some(State::Reposition { .. }) => "reposition",
            Some(State::Surfacing { .. }) => "surfacing",
            Some(State::Dock { .. }) => "docking",
            Some(State::Charge { .. }) => "charging",
            Some(State::Release { .. }) => "release",
        }
    }

    /// One camera tick: the round a step further, then the world to the next tick.
    pub fn tick(&mut self) -> Result<(), LoopError> {
        let amussel = self.amussel;
        if let Some(r) = (self.sim.fleet.take_reports().iter()).rfind(|r| r.amussel == amussel) {
            self.last_report = Some((r.time_s, r.surfaced));
        }
        let state = match self.state.take() {
            // The first round docks from where the scenario starts.
            None => self.begin_docking()?,
            Some(state) => self.advance(state)?,
        };
        self.state = Some(state);
        for _ in 0..self.steps_per_tick {
            self.sim.step()?;
        }
        Ok(())
    }

    fn advance(&mut self, state: State<K::Eyes>) -> Result<State<K::Eyes>, LoopError> {
        let t = self.sim.world.time_s();
        Ok(match state {
            State::Reposition { since_s } => {
                let status = self.sim.fleet.apads()[0].status();
                let there = matches!(status, PrimitiveStatus::Arrived | PrimitiveStatus::Holding);
                if there || t - since_s >= self.params.reposition_timeout_s {
                    self.sim
                        .fleet
                        .set_amussel_mode(self.amussel, BuoyancyMode::Surface)?;
                    State::Surfacing { since_s: t }
                } else {
                    State::Reposition { since_s }
                }
            }
            State::Surfacing { since_s } => {
                let up = self.last_report.is_some_and(|(at, up)| up && at > since_s);
                if up || t - since_s >= self.params.surface_timeout_s {
                    self.begin_docking()?
                } else {
                    State::Surfacing { since_s }
                }
            }
            State::Dock {
                mut run,
                mut attempt,
            } => {
                let live = run.control(&mut self.sim)?.is_some();
                if live && !run.done() {
                    return Ok(State::Dock { run, attempt });
                }
                let (outcome, eyes) = run.finish_with_eyes();
                self.kit.recycle(eyes);
                let held = self.sim.fleet.apads()[0].docks()[self.dock]
                    .captured
                    .is_some();
                attempt.end_s = t;
                attempt.final_phase = outcome.final_phase;
                attempt.phases = outcome.timeline;
                attempt.captured = outcome.final_phase == Phase::Docked && held;
                attempt.time_to_dock_s =
                    attempt.captured.then_some(outcome.time_to_dock_s).flatten();
                let samples = outcome.samples;
                if attempt.captured {
                    let hold = self.hold_here();
                    self.sim.fleet.command(self.apad, hold)?;
                    State::Charge {
                        until_s: t + self.params.charge_s,
                        attempt: (attempt, samples),
                    }
                } else if held {
                    // Caught without the controller's say-so: let it go before going on.
                    self.ended = Some((attempt, samples));
                    self.open()?
                } else {
                    // It was last seen near the aPad, which was chasing it: it goes down there.
                    self.ended = Some((attempt, samples));
                    self.sim
                        .fleet
                        .set_amussel_mode(self.amussel, BuoyancyMode::Sink)?;
                    self.last_known = self.sim.fleet.apads()[0].estimate().position_m;
                    State::Release {
                        opened_s: t,
                        free_s: Some(t),
                        attempt: None,
                    }
                }
            }
            State::Charge {
                until_s,
                mut attempt,
            } => {
                if t >= until_s {
                    attempt.0.charged = self
                        .sim
                        .fleet
                        .amussel(self.amussel)
                        .is_some_and(|m| m.charging());
                    let State::Release {
                        opened_s, free_s, ..
                    } = self.open()?
                    else {
                        unreachable!("open() releases")
                    };
                    State::Release {
                        opened_s,
                        free_s,
                        attempt: Some(attempt),
                    }
                } else {
                    State::Charge { until_s, attempt }
                }
            }
            State::Release {
                opened_s,
                mut free_s,
                attempt,
            } => {
                let free = self.sim.fleet.apads()[0].docks()[self.dock]
                    .captured
                    .is_none();
                if free && free_s.is_none() {
                    self.sim
                        .fleet
                        .set_amussel_mode(self.amussel, BuoyancyMode::Sink)?;
                    self.last_known = self.sim.fleet.apads()[0].estimate().position_m;
                    free_s = Some(t);
                }
                // Gone down: given the time to sink, its last report says it is under water.
                let down = self.last_report.is_some_and(|(_, up)| !up);
                let settled = free_s
                    .is_some_and(|f| t - f >= self.params.sink_s.max(RELEASE_SETTLE_S))
                    && down;
                if settled || t - opened_s >= RELEASE_TIMEOUT_S + self.params.sink_s {
                    if attempt.is_some() {
                        // A captured attempt is reported once its aMussel is let go.
                        self.ended = attempt;
                    }
                    self.begin_round()?
                } else {
                    State::Release {
                        opened_s,
                        free_s,
                        attempt,
                    }
                }
            }
        })
    }

    /// Holds station at the aPad's own estimate.
    fn hold_here(&self) -> Primitive {
        let nav = self.sim.fleet.apads()[0].estimate();
        Primitive::Hold {
            target_m: nav.position_m,
            heading_rad: nav.heading_rad,
        }
    }

    /// Opens the dock's shutter to let the aMussel go.
    fn open(&mut self) -> Result<State<K::Eyes>, LoopError> {
        self.sim
            .fleet
            .set_shutter(self.apad, self.dock, ShutterCommand::Open)?;
        Ok(State::Release {
            opened_s: self.sim.world.time_s(),
            free_s: None,
            attempt: None,
        })
    }

    /// The next round: the aPad heads for its stand-off point.
    fn begin_round(&mut self) -> Result<State<K::Eyes>, LoopError> {
        self.round += 1;
        let bearing = (self.first_bearing_deg + GOLDEN_ANGLE_DEG * self.round as f32).to_radians();
        let (s, c) = bearing.sin_cos();
        let target = [
            self.last_known[0] + self.params.standoff_m * c,
            self.last_known[1] + self.params.standoff_m * s,
        ];
        self.sim.fleet.command(
            self.apad,
            Primitive::GoTo {
                target_m: target,
                speed_m_s: self.params.reposition_speed_m_s,
                victory_radius_m: 0.5,
            },
        )?;
        Ok(State::Reposition {
            since_s: self.sim.world.time_s(),
        })
    }

    /// Starts the docking loop towards the release point.
    fn begin_docking(&mut self) -> Result<State<K::Eyes>, LoopError> {
        let params = self.kit.params(self.apad, self.dock, self.last_known);
        let eyes = self.kit.eyes(&self.sim, &params)?;
        let max_s = f64::from(params.docking.timeout_s) + 1.0;
        let sensor = eyes.sensor();
        let run = DockingLoop::with_eyes(&mut self.sim, eyes, &params, max_s)?;
        let world = &self.sim.world;
        let at = self.sim.fleet.apads()[0].estimate().position_m;
        let approach = (self.last_known[1] - at[1]).atan2(self.last_known[0] - at[0]);
        let sun = world.sun();
        let attempt = RoundAttempt {
            round: self.round,
            start_s: world.time_s(),
            end_s: world.time_s(),
            captured: false,
            time_to_dock_s: None,
            final_phase: Phase::Idle,
            sensor,
            sun_relative_deg: wrap_pi(sun.azimuth_deg.to_radians() - approach).to_degrees(),
            sun_elevation_deg: sun.elevation_deg,
            hs_m: world.wavefield().significant_height_m(),
            charged: false,
            phases: Vec::new(),
        };
        Ok(State::Dock {
            run: Box::new(run),
            attempt,
        })
    }
}
