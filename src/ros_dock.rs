//! `lagoon dock --ros`: the docking loop on a ROS 1 master. Every camera tick is published
//! through the [`Ros1Bridge`] after it is acted on; with an external controller its `Twist`
//! replaces the docking controller's speed reference from the next tick on (the answer to
//! the state it saw: one camera period of latency, as on the robot). Lock-step runs wait
//! for each answer; free-running ones pace the ticks against the wall clock.

use std::time::{Duration, Instant};

use lagoon_bridge::ros1::{Ros1Bridge, Ros1Error};
use lagoon_vessels::docking::Command;
use lagoon_vessels::docks::ShutterCommand;

use crate::closed_loop::{DockOutcome, DockingLoop, LoopError, LoopIo, LoopParams};
use crate::dock_log::ros_tick::tick_state;
use crate::simulation::Simulation;

impl From<Ros1Error> for LoopError {
    fn from(e: Ros1Error) -> Self {
        LoopError::Bridge(e.to_string())
    }
}

/// Runs one docking attempt (as [`crate::closed_loop::dock`]) published on `bridge`;
/// `realtime_factor` paces free-running ticks (simulated per wall second; `None`: as fast
/// as they come).
pub fn dock_over_ros(
    sim: &mut Simulation,
    io: LoopIo<'_>,
    params: &LoopParams,
    max_time_s: f64,
    bridge: &mut Ros1Bridge,
    realtime_factor: Option<f64>,
) -> Result<DockOutcome, LoopError> {
    let (mut run, observer) = DockingLoop::with_io(sim, io, params, max_time_s)?;
    let start = (Instant::now(), sim.world.time_s());
    while let Some(sensed) = run.sense(sim)? {
        let command = if bridge.external() {
            // No speed reference yet: hold position on the estimate. (In lock step this waits
            // for the answer; a shutter command sent before it counts for this tick.)
            let nu_ref = bridge.command()?.map(|nu| nu.map(|c| c as f32));
            let shutter = match bridge.shutter() {
                Some(true) => ShutterCommand::Close,
                Some(false) => ShutterCommand::Open,
                None => sensed.command.shutter,
            };
            Command { nu_ref, shutter }
        } else {
            sensed.command
        };
        let out = run.act(sim, sensed, command)?;
        let tick = tick_state(out.sample, out.frame.as_ref());
        bridge.publish(&tick)?;
        observer.tick(out.sample, out.frame.as_ref())?;
        if let Some(factor) = realtime_factor {
            let due = (sim.world.time_s() - start.1) / factor;
            let wait = Duration::from_secs_f64(due.max(0.0)).saturating_sub(start.0.elapsed());
            std::thread::sleep(wait);
        }
    }
    // In lock step, wait for the answer to the last state too: the controller has then seen
    // every tick before the node goes away.
    bridge.command()?;
    Ok(run.finish())
}
