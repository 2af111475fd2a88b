//! The closed docking loop: physics at a fixed step; the pan-mounted Kinect rendered every
//! camera tick; hue/CLAHE thresholding → fusion tracker (EKF) → docking controller → the
//! aPad's speed controller, allocation and thrusters. Capture is decided by the dock's prong,
//! shutter and slot sensor contacts in the physics. Ground truth is only logged, never fed
//! back.

use lagoon_camera::render::snapshot::Environment;
use lagoon_camera::render::{RenderError, Renderer, Sensor};
use lagoon_camera::vision::fusion::hue_measurement;
use lagoon_camera::vision::{
    HueParams, HueThresholder, Tracker, TrackerInput, TrackerParams, VisionError,
};
use lagoon_vessels::VesselError;
use lagoon_vessels::primitives::Primitive;
use serde::Serialize;
use thiserror::Error;

use crate::docking::{DockingController, DockingParams, Observation, Phase, PhaseChange};
use crate::simulation::Simulation;
use crate::snapshot::world_snapshot;

/// Why the loop could not run.
#[derive(Debug, Error)]
pub enum LoopError {
    #[error(transparent)]
    Vessels(#[from] VesselError),
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error(transparent)]
    Vision(#[from] VisionError),
    #[error("the scenario has no aPad with id {0}")]
    NoApad(u32),
}

/// Loop settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopParams {
    /// Which aPad docks, and with which dock (0..3).
    pub apad_id: u32,
    pub dock: usize,
    /// Camera and tracker period (s); the thesis runs the tracker at 10 Hz.
    pub camera_period_s: f64,
    pub docking: DockingParams,
    pub tracker: TrackerParams,
    pub hue: HueParams,
    /// Seed of the sensor-noise stream.
    pub noise_seed: u64,
}

/// One camera tick of the log.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LoopSample {
    pub time_s: f64,
    /// aPad position (m, world) and heading (rad, from east counter-clockwise).
    pub apad_m: [f32; 2],
    pub heading_rad: f32,
    pub phase: Phase,
    /// Hue thresholder measurement and tracker output (normalised image coordinates).
    pub hue: Option<[f64; 2]>,
    pub tracked: Option<[f64; 2]>,
    /// Ground-truth horizontal distance from the aPad to the nearest aMussel (m), logged only.
    pub nearest_amussel_m: f32,
}

/// The outcome of one docking attempt.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DockOutcome {
    /// Captured and locked.
    pub success: bool,
    /// From the start to the capture (s).
    pub time_to_dock_s: Option<f64>,
    /// The final phase, e.g. `Failed(Timeout)`.
    pub final_phase: Phase,
    pub timeline: Vec<PhaseChange>,
    /// The last tracked cap position.
    pub last_tracked: Option<[f64; 2]>,
    pub frames: u64,
    pub samples: Vec<LoopSample>,
}

/// Runs one docking attempt from the simulation's current state until capture, failure
/// or `max_time_s` of simulated time (rounded to whole camera periods).
pub fn dock(
    sim: &mut Simulation,
    renderer: &mut Renderer,
    params: &LoopParams,
    max_time_s: f64,
) -> Result<DockOutcome, LoopError> {
    let apad_index = sim
        .fleet
        .apads()
        .iter()
        .position(|a| a.id() == params.apad_id)
        .ok_or(LoopError::NoApad(params.apad_id))?;
    let mut hue = HueThresholder::new(params.hue)?;
    let mut tracker = Tracker::new(params.tracker);
    let mut controller = DockingController::new(params.docking, params.dock);
    let start_s = sim.world.time_s();
    sim.fleet.pan_to_dock(params.apad_id, params.dock)?;
    controller.start(start_s);
    let steps_per_frame = (params.camera_period_s / f64::from(sim.world.dt_s()))
        .round()
        .max(1.0) as u64;
    let mut samples = Vec::new();
    let mut frames = 0u64;
    let mut last_tracked = None;
    let mut hold_at: Option<Primitive> = None;
    let max_frames = (max_time_s / params.camera_period_s).round() as u64;
    while frames < max_frames {
        let t = sim.world.time_s();
        let apad = &sim.fleet.apads()[apad_index];
        let pan_moving = apad.pan().moving();
        let captured = apad.docks()[params.dock].captured.is_some();
        let snapshot = world_snapshot(sim, apad_index, Environment::default(), Vec::new());
        let frame = renderer.render(&snapshot, Sensor::Rgb, params.noise_seed ^ frames, false)?;
        frames += 1;
        let seen = hue.detect(&frame.pixels)?.map(|d| d.centre());
        let tracked = tracker
            .step(&TrackerInput {
                time_s: t,
                pan_moving,
                hue: seen.map(hue_measurement),
                detector: None,
            })
            .map(|o| o.position);
        last_tracked = tracked.or(last_tracked);
        let command = controller.update(&Observation {
            time_s: t,
            target: tracked.map(|[x, y]| [x as f32, y as f32]),
            pan_moving,
            captured,
        });
        let pose = apad
            .pose(&sim.world)
            .ok_or(LoopError::NoApad(params.apad_id))?;
        let apad_m = [pose.translation.x, pose.translation.y];
        let heading_rad = lagoon_vessels::fleet::heading_rad(pose.rotation);
        samples.push(LoopSample {
            time_s: t,
            apad_m,
            heading_rad,
            phase: controller.phase(),
            hue: seen,
            tracked,
            nearest_amussel_m: nearest_amussel_m(sim, apad_m),
        });
        let primitive = match command.nu_ref {
            Some(nu) => {
                hold_at = None;
                Primitive::Velocity { nu }
            }
            None => *hold_at.get_or_insert(Primitive::Hold {
                target_m: apad_m,
                heading_rad,
            }),
        };
        sim.fleet.command(params.apad_id, primitive)?;
        sim.fleet
            .set_shutter(params.apad_id, params.dock, command.shutter)?;
        if matches!(controller.phase(), Phase::Docked | Phase::Failed(_)) {
            break;
        }
        for _ in 0..steps_per_frame {
            sim.step()?;
        }
    }
    let docked_at = controller
        .timeline()
        .iter()
        .find(|c| c.phase == Phase::Docked)
        .map(|c| c.time_s - start_s);
    Ok(DockOutcome {
        success: docked_at.is_some(),
        time_to_dock_s: docked_at,
        final_phase: controller.phase(),
        timeline: controller.timeline().to_vec(),
        last_tracked,
        frames,
        samples,
    })
}

fn nearest_amussel_m(sim: &Simulation, apad_m: [f32; 2]) -> f32 {
    sim.fleet
        .amussels()
        .iter()
        .filter_map(|m| m.pose(&sim.world))
        .map(|p| (p.translation.x - apad_m[0]).hypot(p.translation.y - apad_m[1]))
        .fold(f32::INFINITY, f32::min)
}
