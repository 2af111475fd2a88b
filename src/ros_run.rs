//! `lagoon run --ros`: the physics run on a ROS 1 master through
//! [`lagoon_bridge::ros1::fleet`]. Each logged step every aPad's own estimate, pack gauge and
//! true pose, every aMussel's battery and true pose, and every other tracked body's true
//! frame, are published; the latest command each aPad got since is carried out (a speed
//! reference, a go-to, a hold). Free running, the run is paced at a real-time factor; in lock
//! step it waits for every aPad's answer instead.

use lagoon_vessels::ApadId;
use std::time::{Duration, Instant};

use lagoon_bridge::ros1::fleet::{AmusselState, ApadState, FleetBridge, FleetCommand, FleetTick};
use lagoon_bridge::tick::PlanarPose;
use lagoon_vessels::primitives::Primitive;

use crate::closed_loop::gauges_of;
use crate::physics_run::RunError;
use crate::simulation::Simulation;

/// Where a go-to counts as arrived (m); it then holds there.
pub const GOAL_RADIUS_M: f32 = 0.3;

/// A physics run served on ROS 1.
pub struct RosRun {
    bridge: FleetBridge,
    /// Simulated seconds per wall second; `None`: as fast as the answers come (lock step).
    realtime_factor: Option<f64>,
    goal_speed_m_s: f32,
    /// Wall clock and simulated time at the first tick.
    start: Option<(Instant, f64)>,
}

impl RosRun {
    /// Serves on `bridge` at `realtime_factor` simulated seconds per wall second (`None`: not
    /// paced); a go-to goes at `goal_speed_m_s`.
    pub fn new(bridge: FleetBridge, realtime_factor: Option<f64>, goal_speed_m_s: f32) -> Self {
        Self {
            bridge,
            realtime_factor,
            goal_speed_m_s,
            start: None,
        }
    }

    /// One control tick: publish, take the commands (in lock step, wait for them), wait for
    /// the wall clock.
    pub fn tick(&mut self, sim: &mut Simulation) -> Result<(), RunError> {
        let failed = |e: lagoon_bridge::ros1::Ros1Error| RunError::Control(e.to_string());
        self.bridge.publish(&fleet_tick(sim)).map_err(failed)?;
        for (id, command) in self.bridge.commands().map_err(failed)? {
            let primitive = match command {
                FleetCommand::Velocity(nu) => Primitive::Velocity {
                    nu: nu.map(|v| v as f32),
                },
                FleetCommand::GoTo(target) => Primitive::GoTo {
                    target_m: target.map(|v| v as f32),
                    speed_m_s: self.goal_speed_m_s,
                    victory_radius_m: GOAL_RADIUS_M,
                },
                FleetCommand::Hold {
                    target_m,
                    heading_rad,
                } => Primitive::Hold {
                    target_m: target_m.map(|v| v as f32),
                    heading_rad: heading_rad as f32,
                },
            };
            sim.fleet
                .command(ApadId(id), primitive)
                .map_err(|e| RunError::Control(e.to_string()))?;
        }
        if let Some(factor) = self.realtime_factor {
            pace(&mut self.start, sim.world.time_s(), factor);
        }
        Ok(())
    }
}

/// Sleeps until `now_s` is due at `factor` simulated seconds per wall second since `start`
/// (wall clock and simulated time, set on the first call).
pub fn pace(start: &mut Option<(Instant, f64)>, now_s: f64, factor: f64) {
    let (wall, start_s) = *start.get_or_insert((Instant::now(), now_s));
    let due = Duration::from_secs_f64(((now_s - start_s) / factor).max(0.0));
    std::thread::sleep(due.saturating_sub(wall.elapsed()));
}

/// What the fleet looks like now, as the bridge publishes it.
pub fn fleet_tick(sim: &Simulation) -> FleetTick {
    let world = &sim.world;
    let truth = |p: Option<lagoon_engine::rapier3d::math::Pose>| {
        p.map(|p| {
            let (t, q) = (p.translation, p.rotation);
            (
                [t.x, t.y, t.z].map(f64::from),
                [q.x, q.y, q.z, q.w].map(f64::from),
            )
        })
    };
    let apads: Vec<ApadState> = sim
        .fleet
        .apads()
        .iter()
        .map(|a| {
            let e = a.estimate();
            ApadState {
                id: a.id().0,
                estimate: PlanarPose {
                    x_m: f64::from(e.position_m[0]),
                    y_m: f64::from(e.position_m[1]),
                    heading_rad: f64::from(e.heading_rad),
                },
                truth: truth(a.pose(world)),
                battery: gauges_of(a).battery,
            }
        })
        .collect();
    let amussels = sim
        .fleet
        .amussels()
        .iter()
        .map(|m| AmusselState {
            id: m.id().0,
            truth: truth(m.pose(world)),
            battery: f64::from(m.batteries().primary),
        })
        .collect();
    let vessel_handles: Vec<_> = (sim.fleet.apads().iter().map(|a| a.handle()))
        .chain(sim.fleet.amussels().iter().map(|m| m.handle()))
        .collect();
    let bodies = sim
        .tracked
        .iter()
        .filter(|b| !vessel_handles.contains(&b.handle))
        .filter_map(|b| {
            let (p, q) = truth(
                world
                    .physics()
                    .bodies
                    .get(b.handle)
                    .map(|rb| *rb.position()),
            )?;
            Some((b.name.clone(), p, q))
        })
        .collect();
    FleetTick {
        time_ns: world.time_ns(),
        apads,
        amussels,
        bodies,
    }
}
