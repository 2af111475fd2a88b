//! The closed docking loop: physics at a fixed step; the pan-mounted Kinect rendered every
//! camera tick (RGB by day, IR when the sun is below the horizon); hue/CLAHE thresholding
//! (IR thresholding at night) and the SSD detector → fusion tracker (EKF) → docking
//! controller → the aPad's speed controller, allocation and thrusters. Capture is decided by
//! the dock's prong, shutter and slot sensor contacts in the physics. Ground truth is only
//! logged, never fed back.

use lagoon_camera::render::snapshot::{Environment, WorldSnapshot};
use lagoon_camera::render::{Frame, RenderError, Renderer, Sensor, label_frame};
use lagoon_camera::vision::detection::BoxPx;
use lagoon_camera::vision::runtime;
use lagoon_camera::vision::{Detector, HueParams, IrParams, TrackerParams, VisionError};
use lagoon_vessels::VesselError;
use lagoon_vessels::docks::ShutterCommand;
use lagoon_vessels::primitives::Primitive;
use serde::Serialize;
use thiserror::Error;

use crate::docking::{
    DockingController, DockingParams, Observation, ParameterSet, Phase, PhaseChange,
};
use crate::loop_vision::{LoopVision, Seen};
use crate::simulation::Simulation;
use crate::snapshot::world_snapshot;
use crate::transit::TransitPlan;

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
    #[error("writing the loop's log: {0}")]
    Log(#[from] std::io::Error),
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
    pub ir: IrParams,
    /// Seed of the sensor-noise stream.
    pub noise_seed: u64,
    /// Render the ground-truth passes and log the cap's label each tick
    /// ([`LoopSample::truth`]); costs render time, never reaches the controller.
    pub label_frames: bool,
    /// The target's reported position (m, world), e.g. its last GPS fix: the aPad transits
    /// towards it before docking proper. `None` starts with Pan and Search.
    pub reported_m: Option<[f32; 2]>,
    /// With a reported position, choose the approach side that keeps a low sun behind the
    /// camera ([`TransitPlan`]).
    pub sun_side: bool,
}

impl LoopParams {
    /// Docking aPad `apad_id` with `dock` under Table 2.2's `set`: the camera and tracker at
    /// 10 Hz, default thresholders, sensor noise from `noise_seed`.
    pub fn new(apad_id: u32, dock: usize, set: ParameterSet, noise_seed: u64) -> Self {
        Self {
            apad_id,
            dock,
            camera_period_s: 0.1,
            docking: set.docking(),
            tracker: set.tracker(),
            hue: HueParams::default(),
            // The own-vessel mask removes the lit prongs that the area and near-edge limits
            // guard against; a cap near the slot under the illuminator blooms past
            // 12 000 px, its glow on the water reaching the bottom edge.
            ir: IrParams {
                max_area_px: 60_000,
                near_edge_px: -1.0,
                ..IrParams::default()
            },
            noise_seed,
            label_frames: false,
            reported_m: None,
            sun_side: false,
        }
    }
}

/// One camera tick of the log. Image positions are normalised upright coordinates `[e_x,
/// e_y]`; boxes are raw-frame pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LoopSample {
    pub time_s: f64,
    /// aPad position (m, world) and heading (rad, from east counter-clockwise).
    pub apad_m: [f32; 2],
    pub heading_rad: f32,
    pub phase: Phase,
    /// Which camera the frame came from (IR at night).
    pub sensor: Sensor,
    /// The thresholder's find (hue/CLAHE by day, IR at night).
    pub threshold_box: Option<BoxPx>,
    pub threshold: Option<[f64; 2]>,
    /// The detector's best find, when a detector runs.
    pub detector_box: Option<BoxPx>,
    pub detector: Option<[f64; 2]>,
    /// Tracker output: position, velocity (units/s) and position variances (units²).
    pub tracked: Option<[f64; 2]>,
    pub tracked_velocity: Option<[f64; 2]>,
    pub tracked_variance: Option<[f64; 2]>,
    /// The controller's body-frame speed reference `[u v r]` (m/s, m/s, rad/s); `None` =
    /// hold position.
    pub nu_ref: Option<[f32; 3]>,
    /// The shutter is commanded closed.
    pub shutter_closing: bool,
    /// Ground truth, logged only: position of the nearest aMussel (m, world) and its
    /// horizontal distance from the aPad (m).
    pub nearest_amussel_m: [f32; 2],
    pub nearest_amussel_distance_m: f32,
    /// Ground truth, logged only when [`LoopParams::label_frames`]: the label of the cap
    /// covering most of the frame, if any cap's projection touches it.
    pub truth: Option<CapTruth>,
}

/// A cap's ground-truth label in one frame (from the renderer's ID passes).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CapTruth {
    /// Cap-centre projection, normalised upright coordinates `[e_x, e_y]`.
    pub centre: [f32; 2],
    /// Pixels it would cover with nothing in front, and the fraction of them that show
    /// (waves, the hull and being under water hide the rest).
    pub unoccluded_pixels: u32,
    pub visible_fraction: f32,
}

impl CapTruth {
    /// The label of the cap covering most of `frame` (rendered with its ID passes from
    /// `snapshot`), if any cap's projection touches it.
    fn largest(snapshot: &WorldSnapshot, frame: &Frame) -> Option<Self> {
        label_frame(snapshot, frame)?
            .caps
            .iter()
            .max_by_key(|c| c.unoccluded_pixels)
            .map(|c| Self {
                centre: c.upright_centre,
                unoccluded_pixels: c.unoccluded_pixels,
                visible_fraction: c.visible_fraction,
            })
    }
}

/// Sees every camera tick as the loop runs: the log written, the frame rendered.
pub trait LoopObserver {
    fn tick(&mut self, sample: &LoopSample, frame: &Frame) -> std::io::Result<()>;
}

/// Observes nothing.
impl LoopObserver for () {
    fn tick(&mut self, _: &LoopSample, _: &Frame) -> std::io::Result<()> {
        Ok(())
    }
}

/// What the loop renders with, sees with and reports to.
pub struct LoopIo<'a> {
    pub renderer: &'a mut Renderer,
    /// The SSD detector; `None` runs the thresholder alone.
    pub detector: Option<&'a mut Detector>,
    pub observer: &'a mut dyn LoopObserver,
}

/// The committed detector with ONNX Runtime from the repository's `.venv` (or
/// `ORT_DYLIB_PATH`), on one thread.
pub fn load_detector() -> Result<Detector, VisionError> {
    let root = runtime::repo_root();
    let library = runtime::find_library(None, &root)?;
    Detector::load(&Detector::default_model(&root), &library, 1)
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
    /// The captured aMussel charges: its receiver coils sit over the dock's coils.
    pub charging: bool,
    pub frames: u64,
    pub samples: Vec<LoopSample>,
}

/// Runs one docking attempt from the simulation's current state until capture, failure
/// or `max_time_s` of simulated time (rounded to whole camera periods).
pub fn dock(
    sim: &mut Simulation,
    io: LoopIo<'_>,
    params: &LoopParams,
    max_time_s: f64,
) -> Result<DockOutcome, LoopError> {
    let LoopIo {
        renderer,
        detector,
        observer,
    } = io;
    let apad_index = sim
        .fleet
        .apads()
        .iter()
        .position(|a| a.id() == params.apad_id)
        .ok_or(LoopError::NoApad(params.apad_id))?;
    let sun = sim.world.config().sun;
    let sensor = if sun.elevation_deg < 0.0 {
        Sensor::Ir
    } else {
        Sensor::Rgb
    };
    let mut vision = LoopVision::new(sensor, params, detector)?;
    let mut controller = DockingController::new(params.docking, params.dock);
    let start_s = sim.world.time_s();
    sim.fleet.pan_to_dock(params.apad_id, params.dock)?;
    let mut transit = params.reported_m.map(|target_m| {
        let nav = sim.fleet.apads()[apad_index].estimate();
        TransitPlan::new(
            nav.position_m,
            target_m,
            params.docking.transit_stop_m,
            params
                .sun_side
                .then_some((sun.azimuth_deg, sun.elevation_deg)),
        )
    });
    controller.start(start_s, transit.is_some());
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
        let dock_state = apad.docks()[params.dock];
        let (in_slot, captured) = (dock_state.slot.is_some(), dock_state.captured.is_some());
        let snapshot = world_snapshot(sim, apad_index, Environment::default(), Vec::new());
        let frame = renderer.render(
            &snapshot,
            sensor,
            params.noise_seed ^ frames,
            params.label_frames || vision.wants_id_passes(pan_moving),
        )?;
        let truth = params
            .label_frames
            .then(|| CapTruth::largest(&snapshot, &frame))
            .flatten();
        frames += 1;
        let Seen {
            threshold,
            detector: found,
            tracked: output,
        } = vision.see(&frame, t, pan_moving)?;
        let tracked = output.map(|o| o.position);
        last_tracked = tracked.or(last_tracked);
        let nav = apad.estimate();
        let command = controller.update(&Observation {
            time_s: t,
            target: tracked.map(|[x, y]| [x as f32, y as f32]),
            pan_moving,
            in_slot,
            captured,
            transit: transit
                .as_mut()
                .map(|plan| plan.goal(nav.position_m, nav.heading_rad)),
        });
        let pose = apad
            .pose(&sim.world)
            .ok_or(LoopError::NoApad(params.apad_id))?;
        let apad_m = [pose.translation.x, pose.translation.y];
        let heading_rad = lagoon_vessels::fleet::heading_rad(pose.rotation);
        let (nearest_amussel_m, nearest_amussel_distance_m) = nearest_amussel(sim, apad_m);
        let sample = LoopSample {
            time_s: t,
            apad_m,
            heading_rad,
            phase: controller.phase(),
            sensor,
            threshold_box: threshold.map(|d| d.bbox_px),
            threshold: threshold.map(|d| d.centre()),
            detector_box: found.map(|d| d.bbox_px),
            detector: found.map(|d| d.centre()),
            tracked,
            tracked_velocity: output.map(|o| o.velocity),
            tracked_variance: output.map(|o| o.variance),
            nu_ref: command.nu_ref,
            shutter_closing: command.shutter == ShutterCommand::Close,
            nearest_amussel_m,
            nearest_amussel_distance_m,
            truth,
        };
        observer.tick(&sample, &frame)?;
        samples.push(sample);
        let primitive = match command.nu_ref {
            Some(nu) => {
                hold_at = None;
                Primitive::VelocityThroughWater { nu }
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
        charging: sim.fleet.amussels().iter().any(|m| m.charging()),
        frames,
        samples,
    })
}

/// The nearest aMussel's position (m, world) and horizontal distance from `apad_m` (m).
fn nearest_amussel(sim: &Simulation, apad_m: [f32; 2]) -> ([f32; 2], f32) {
    sim.fleet
        .amussels()
        .iter()
        .filter_map(|m| m.pose(&sim.world))
        .map(|p| {
            let at = [p.translation.x, p.translation.y];
            (at, (at[0] - apad_m[0]).hypot(at[1] - apad_m[1]))
        })
        .fold(([f32::NAN; 2], f32::INFINITY), |best, c| {
            if c.1 < best.1 { c } else { best }
        })
}
