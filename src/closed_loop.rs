//! The closed docking loop: physics at a fixed step; the pan-mounted Kinect rendered every
//! camera tick (RGB by day, IR when the sun is below the horizon); hue/CLAHE thresholding
//! (IR thresholding at night) and the SSD detector → fusion tracker (EKF) → docking
//! controller → the aPad's speed controller, allocation and thrusters. Capture is decided by
//! the dock's prong, shutter and slot sensor contacts in the physics. Ground truth is only
//! logged, never fed back.

use lagoon_bridge::tick::{Battery, DockSensors, Gauges};
use lagoon_camera::home::Home;
use lagoon_camera::render::snapshot::WorldSnapshot;
use lagoon_camera::render::{Frame, RenderError, Renderer, Sensor, label_frame};
use lagoon_camera::vision::detection::{BoxPx, area};
use lagoon_camera::vision::runtime;
use lagoon_camera::vision::{Detector, DetectorWorker, VisionError};
use lagoon_vessels::docks::ShutterCommand;
use lagoon_vessels::fleet::Apad;
use lagoon_vessels::primitives::Primitive;
use lagoon_vessels::{ApadId, VesselError};
use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;
use thiserror::Error;

use crate::invariants::Violation;
use crate::scenario::{CameraSpec, Scenario};
use crate::simulation::{Simulation, StepError};
use lagoon_camera::render::KinectModel;
use lagoon_camera::render::capture::cap_views;
use lagoon_camera::render::capture::world_snapshot;
use lagoon_camera::vision::docking::{DockingVision, DockingVisionParams, Seen};
use lagoon_camera::vision::measurement::{MeasurementConditions, MeasurementModel, ModelVision};
use lagoon_vessels::docking::transit::TransitPlan;
use lagoon_vessels::docking::{
    Command, DockingController, DockingParams, Observation, ParameterSet, Phase, PhaseChange,
};
use std::sync::Arc;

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
    NoApad(ApadId),
    #[error("observer: {0}")]
    Observer(#[from] ObserverError),
    #[error("no renderer free: more aPads dock at once than renderers were lent")]
    NoRenderer,
    /// A watched invariant broke ([`Simulation::watch`]).
    #[error("{0}")]
    Violation(Box<Violation>),
    /// The live ROS bridge failed (`lagoon dock --ros`).
    #[error("{0}")]
    Bridge(String),
}

impl From<StepError> for LoopError {
    fn from(e: StepError) -> Self {
        match e {
            StepError::Vessel(e) => LoopError::Vessels(e),
            StepError::Violation(v) => LoopError::Violation(v),
        }
    }
}

/// Loop settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopParams {
    /// Which aPad docks, and with which dock (0..3).
    pub apad_id: ApadId,
    pub dock: usize,
    /// Camera and tracker period (s); the thesis runs the tracker at 10 Hz.
    pub camera_period_s: f64,
    pub docking: DockingParams,
    /// Thresholders, tracker and the detector's latency.
    pub vision: DockingVisionParams,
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
    /// After a capture, how long the loop goes on holding the aMussel (s), to see whether
    /// the coils stay aligned and it charges. Default 30 s; 0 stops at the capture.
    pub settle_s: f64,
}

impl LoopParams {
    /// Docking as `scenario` says (its `docking`, `docking_parameters` and `camera`
    /// sections and its seed) with its first aPad, `None` when it has none.
    pub fn for_scenario(scenario: &Scenario) -> Option<Self> {
        let apad = scenario.apads.first()?;
        let d = &scenario.docking;
        Some(
            Self {
                reported_m: d.reported_position_m.map(|(x, y)| [x, y]),
                sun_side: d.sun_side,
                settle_s: d.settle_s,
                ..Self::new(apad.id, d.dock, scenario.docking_parameters, scenario.seed)
            }
            .with_latencies(&scenario.camera),
        )
    }

    /// Docking aPad `apad_id` with `dock` under Table 2.2's `set`: the camera and tracker at
    /// 10 Hz, default thresholders, sensor noise from `noise_seed` and vision without
    /// latency. The camera's conditions are the simulation's ([`Simulation::camera`]).
    pub fn new(apad_id: ApadId, dock: usize, set: ParameterSet, noise_seed: u64) -> Self {
        Self {
            apad_id,
            dock,
            camera_period_s: 0.1,
            docking: set.docking(),
            vision: DockingVisionParams::for_set(set),
            noise_seed,
            label_frames: false,
            reported_m: None,
            sun_side: false,
            settle_s: 30.0,
        }
    }

    /// These settings with the detector's and the thresholder's latencies of `camera`
    /// (simulated time per frame).
    pub fn with_latencies(mut self, camera: &CameraSpec) -> Self {
        self.vision.detector_latency_s = camera.detector_latency_s;
        self.vision.thresholder_latency_s = camera.thresholder_latency_s;
        self
    }
}

/// One camera tick of the log. Image positions are normalised upright coordinates `[e_x,
/// e_y]`; boxes are raw-frame pixels. Everything but [`LoopSample::truth`] is what the
/// aPad itself sensed, estimated or commanded.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LoopSample {
    pub time_s: f64,
    pub phase: Phase,
    /// Which camera the loop docks with (IR at night). After the capture nothing is
    /// rendered (the controller holds and needs no camera) and the finds are empty.
    pub sensor: Sensor,
    /// The aPad's navigation estimate: position (m, world) and heading (rad, from east
    /// counter-clockwise).
    pub estimate_m: [f32; 2],
    pub estimate_heading_rad: f32,
    /// What the vision found and the tracker made of it.
    #[serde(flatten)]
    pub vision: SampleVision,
    /// What the controller commanded.
    #[serde(flatten)]
    pub command: SampleCommand,
    /// The aPad's own gauges at the tick: its pack and its docks' sensors (logged; the ROS
    /// outputs publish them).
    pub gauges: Gauges,
    /// Ground truth, for logs and scoring only: nothing in the loop reads it back.
    pub truth: SampleTruth,
}

/// The vision's finds at a tick of a [`LoopSample`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SampleVision {
    /// The thresholder's find (hue/CLAHE by day, IR at night).
    pub threshold_box: Option<BoxPx>,
    pub threshold: Option<[f64; 2]>,
    /// The detector's best find, when a detector runs, and its confidence in [0, 1] (the
    /// thresholder's finds have none: it decides yes or no).
    pub detector_box: Option<BoxPx>,
    pub detector: Option<[f64; 2]>,
    pub detector_score: Option<f32>,
    /// Tracker output: position, velocity (units/s) and position variances (units²).
    pub tracked: Option<[f64; 2]>,
    pub tracked_velocity: Option<[f64; 2]>,
    pub tracked_variance: Option<[f64; 2]>,
}

/// The docking controller's command at a tick of a [`LoopSample`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SampleCommand {
    /// The body-frame speed reference `[u v r]` (m/s, m/s, rad/s); `None` = hold position.
    pub nu_ref: Option<[f32; 3]>,
    /// The shutter is commanded closed.
    pub shutter_closing: bool,
}

/// What `apad`'s own pack gauge and dock sensors read now.
pub fn gauges_of(apad: &Apad) -> Gauges {
    let pack = apad.battery();
    Gauges {
        battery: Battery {
            charge: f64::from(pack.charge()),
            voltage_v: f64::from(pack.voltage_v()),
        },
        docks: apad.docks().map(|d| DockSensors {
            index: d.index,
            slot_occupied: d.slot.is_some(),
            latched: d.latched,
            shutter_closed: d.command == ShutterCommand::Close,
            shutter_moving: d.shutter_moving,
        }),
    }
}

/// Ground truth at one camera tick, logged and scored, never fed back.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SampleTruth {
    /// aPad position (m, world) and heading (rad, from east counter-clockwise).
    pub apad_m: [f32; 2],
    pub heading_rad: f32,
    /// Position of the nearest aMussel (m, world) and its horizontal distance from the
    /// aPad (m).
    pub nearest_amussel_m: [f32; 2],
    pub nearest_amussel_distance_m: f32,
    /// The captured aMussel charges: its receiver coils sit over the dock's coils.
    pub charging: bool,
    /// Only when [`LoopParams::label_frames`]: the label of the cap covering most of the
    /// frame, if any cap's projection touches it (from the renderer's ID passes; with
    /// [`ModelEyes`], from the poses).
    pub cap: Option<CapTruth>,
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

/// Why an observer stopped the loop.
#[derive(Debug, Error)]
pub enum ObserverError {
    /// The user asked the run to stop (Ctrl-C, SIGTERM).
    #[error("interrupted")]
    Interrupted,
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// Anything else the observer could not do, e.g. encode a log message.
    #[error("{0}")]
    Other(String),
}

/// Sees every camera tick as the loop runs: the log written, and the frame rendered
/// (`None` once the loop stops rendering after a capture).
pub trait LoopObserver {
    fn tick(&mut self, sample: &LoopSample, frame: Option<&Frame>) -> Result<(), ObserverError>;
}

/// Observes nothing.
impl LoopObserver for () {
    fn tick(&mut self, _: &LoopSample, _: Option<&Frame>) -> Result<(), ObserverError> {
        Ok(())
    }
}

/// Forwards every tick to `inner` and stops the loop with [`ObserverError::Interrupted`]
/// once `flag` is set (by SIGINT or SIGTERM).
pub struct Interruptible<'a> {
    pub inner: &'a mut dyn LoopObserver,
    pub flag: &'a AtomicBool,
}

impl LoopObserver for Interruptible<'_> {
    fn tick(&mut self, sample: &LoopSample, frame: Option<&Frame>) -> Result<(), ObserverError> {
        if self.flag.load(Ordering::Relaxed) {
            return Err(ObserverError::Interrupted);
        }
        self.inner.tick(sample, frame)
    }
}

/// What the loop renders with, sees with and reports to.
pub struct LoopIo<'a> {
    pub renderer: &'a mut Renderer,
    /// The SSD detector on its thread; `None` runs the thresholder alone.
    pub detector: Option<&'a mut DetectorWorker>,
    pub observer: &'a mut dyn LoopObserver,
}

/// The committed detector of Lagoon's home ([`Home`]) with ONNX Runtime as
/// [`runtime::find_library`] finds it, one intra-op thread, on a thread of its own.
pub fn load_detector() -> Result<DetectorWorker, VisionError> {
    let home = Home::locate()?;
    let library = runtime::find_library(None, &home.dir)?;
    DetectorWorker::spawn(Detector::load(
        &Detector::default_model(&home.dir),
        &library,
        1,
    )?)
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
    /// The captured aMussel charges at the end: its receiver coils sit over the dock's
    /// coils.
    pub charging: bool,
    /// After a capture: how long the loop went on holding the aMussel (s) and the fraction
    /// of those camera ticks it charged.
    pub settled_s: f64,
    pub charging_fraction: Option<f64>,
    /// Frames rendered (none are rendered while settling).
    pub frames: u64,
    pub samples: Vec<LoopSample>,
}

impl DockOutcome {
    /// Docked, and charging over at least [`CHARGING_FRACTION_MIN`] of the settling time.
    pub fn docked_and_charging(&self) -> bool {
        self.success
            && self
                .charging_fraction
                .is_some_and(|f| f >= CHARGING_FRACTION_MIN)
    }
}

/// Fraction of the settling ticks the captured aMussel must charge for "docked and
/// charging".
pub const CHARGING_FRACTION_MIN: f64 = 0.9;

/// What the docking loop sees with: each camera tick, the vision's finds and the tracker's
/// estimate from the aPad's camera, and, when it renders, the frame and the world it shows.
pub trait Eyes {
    /// The camera the loop docks with (IR at night).
    fn sensor(&self) -> Sensor;
    /// Looks from aPad `apad` at time `t` (s).
    fn look(
        &mut self,
        sim: &Simulation,
        apad: ApadId,
        t: f64,
        pan_moving: bool,
    ) -> Result<Look, LoopError>;
}

/// One camera tick of an [`Eyes`].
#[derive(Default)]
pub struct Look {
    pub seen: Seen,
    /// The frame rendered and the world it shows, when the eyes render.
    pub view: Option<(WorldSnapshot, Frame)>,
    /// The largest cap's ground-truth label, with [`LoopParams::label_frames`].
    pub cap: Option<CapTruth>,
}

/// The camera of the pixel loop: the Kinect rendered with the scenario's conditions, then
/// the docking vision (thresholder, detector, tracker) on the frame.
pub struct CameraEyes<'a> {
    renderer: &'a mut Renderer,
    vision: DockingVision<'a>,
    noise_seed: u64,
    label_frames: bool,
    frames: u64,
}

impl<'a> CameraEyes<'a> {
    /// Renders with `renderer` for the world's sun (IR at night, switching as the sun
    /// crosses the horizon) in the simulation's camera conditions, and sees with the docking
    /// vision under `params` (and the detector, if any).
    pub fn new(
        sim: &Simulation,
        renderer: &'a mut Renderer,
        detector: Option<&'a mut DetectorWorker>,
        params: &LoopParams,
    ) -> Result<Self, LoopError> {
        Ok(Self {
            vision: DockingVision::new(sensor_for(sim), &params.vision, detector)?,
            renderer,
            noise_seed: params.noise_seed,
            label_frames: params.label_frames,
            frames: 0,
        })
    }
}

impl<'a> CameraEyes<'a> {
    /// Ends the attempt, giving back the renderer and the (idle) detector.
    pub fn into_parts(self) -> (&'a mut Renderer, Option<&'a mut DetectorWorker>) {
        (self.renderer, self.vision.into_detector())
    }
}

impl Eyes for CameraEyes<'_> {
    fn sensor(&self) -> Sensor {
        self.vision.sensor()
    }

    fn look(
        &mut self,
        sim: &Simulation,
        apad: ApadId,
        t: f64,
        pan_moving: bool,
    ) -> Result<Look, LoopError> {
        self.vision.set_sensor(sensor_for(sim));
        let sensor = self.vision.sensor();
        let snapshot = world_snapshot(
            &sim.world,
            &sim.fleet,
            apad,
            (self.renderer.kinect(), sensor),
            sim.camera,
            sim.distractors(),
        )?;
        let mut frame = self.renderer.render(
            &snapshot,
            sensor,
            self.noise_seed ^ self.frames,
            self.label_frames || self.vision.wants_id_passes(pan_moving),
        )?;
        // A camera dropout: the Kinect delivers black frames.
        if sim.fleet.apad(apad).is_some_and(|a| a.camera_dark(t)) {
            frame.pixels.fill(0);
        }
        self.frames += 1;
        let cap = self
            .label_frames
            .then(|| CapTruth::largest(&snapshot, &frame))
            .flatten();
        let seen = self.vision.see(&frame, t, pan_moving)?;
        Ok(Look {
            seen,
            view: Some((snapshot, frame)),
            cap,
        })
    }
}

/// The eyes of the physics fidelity: no rendering; what the Kinect would see of every cap
/// ([`cap_views`], from the poses) goes through the vision's measurement model
/// ([`ModelVision`]: detection probability, noise and false finds fitted from the real
/// vision on rendered frames) into the same tracker.
pub struct ModelEyes {
    vision: ModelVision,
    kinect: KinectModel,
    label_frames: bool,
}

impl ModelEyes {
    /// Model eyes for the world's sun (IR at night, switching as the sun crosses the
    /// horizon) and sea state now, with `params`' tracker, detector latency and noise seed.
    pub fn new(sim: &Simulation, params: &LoopParams, model: Arc<MeasurementModel>) -> Self {
        Self {
            vision: ModelVision::new(sensor_for(sim), &params.vision, model, params.noise_seed),
            kinect: KinectModel::default(),
            label_frames: params.label_frames,
        }
    }
}

impl Eyes for ModelEyes {
    fn sensor(&self) -> Sensor {
        self.vision.sensor()
    }

    fn look(
        &mut self,
        sim: &Simulation,
        apad: ApadId,
        t: f64,
        pan_moving: bool,
    ) -> Result<Look, LoopError> {
        self.vision.set_sensor(sensor_for(sim));
        let caps = cap_views(
            &sim.world,
            &sim.fleet,
            apad,
            &self.kinect,
            self.vision.sensor(),
        )?;
        let conditions = MeasurementConditions {
            hs_m: sim.world.wavefield().significant_height_m(),
            sun_elevation_deg: sim.world.sun().elevation_deg,
            // A camera dropout: black frames show nothing.
            dark: sim.fleet.apad(apad).is_some_and(|a| a.camera_dark(t)),
        };
        // With labels: the cap covering most of the frame by its projection from the poses
        // (all of it visible when its tape is above the water), as the ID passes give it.
        let cap = self
            .label_frames
            .then(|| {
                caps.iter()
                    .filter(|c| c.in_frame)
                    .filter_map(|c| Some((c, c.centre?, area(&c.projected_bbox_px?))))
                    .max_by(|a, b| a.2.total_cmp(&b.2))
                    .map(|(c, centre, pixels)| CapTruth {
                        centre,
                        unoccluded_pixels: pixels.round() as u32,
                        visible_fraction: if c.above_water { 1.0 } else { 0.0 },
                    })
            })
            .flatten();
        Ok(Look {
            seen: self.vision.see(&caps, &conditions, t, pan_moving),
            cap,
            ..Look::default()
        })
    }
}

/// The camera the world's sun calls for: RGB by day, IR when the sun is below the horizon.
pub fn sensor_for(sim: &Simulation) -> Sensor {
    if sim.world.sun().elevation_deg < 0.0 {
        Sensor::Ir
    } else {
        Sensor::Rgb
    }
}

/// One docking attempt, a camera tick at a time: [`DockingLoop::new`] pans the camera and
/// starts the controller, every [`DockingLoop::tick`] looks with the [`Eyes`] (by default
/// the rendered Kinect and the vision), commands the aPad and steps the physics to the next
/// tick, [`DockingLoop::finish`] gives the outcome. Campaigns and missions drive the same
/// loop; a mission with several aPads calls [`DockingLoop::control`] (no physics step) and
/// steps the shared world itself.
pub struct DockingLoop<E: Eyes> {
    eyes: E,
    controller: DockingController,
    transit: Option<TransitPlan>,
    /// The controller's re-approaches the transit plan has been replaced for.
    reapproaches_planned: u32,
    params: LoopParams,
    apad_index: usize,
    start_s: f64,
    steps_per_frame: u64,
    /// Camera ticks before the attempt times out, and those after a capture.
    max_ticks: u64,
    settle_ticks: u64,
    ticks: u64,
    frames: u64,
    docked_ticks: u64,
    charging_ticks: u64,
    last_tracked: Option<[f64; 2]>,
    hold_at: Option<Primitive>,
    samples: Vec<LoopSample>,
    done: bool,
}

/// What one tick of the loop produced.
pub struct TickOutput<'s> {
    pub sample: &'s LoopSample,
    /// The frame rendered this tick and the world it shows (the truth the renderer saw);
    /// `None` while settling after a capture, and from eyes that do not render.
    pub frame: Option<Frame>,
    pub snapshot: Option<WorldSnapshot>,
}

/// What [`DockingLoop::sense`] found at one camera tick: what the aPad sensed (never the
/// truth) and the command its docking controller would give.
pub struct Sensed {
    /// Simulated time of the tick (s).
    pub time_s: f64,
    /// The vision's finds and the tracker's estimate (empty after the capture).
    pub seen: Seen,
    /// The pan servo is turning the Kinect.
    pub pan_moving: bool,
    /// The chosen dock's slot sensor sees an aMussel, and it is latched behind the shutter.
    pub in_slot: bool,
    pub captured: bool,
    /// The docking controller's command.
    pub command: Command,
    view: Option<(WorldSnapshot, Frame)>,
    cap: Option<CapTruth>,
    nav: lagoon_vessels::navigation::NavEstimate,
    docked: bool,
}

impl Sensed {
    /// The frame rendered this tick, when the eyes render (none after the capture).
    pub fn frame(&self) -> Option<&Frame> {
        self.view.as_ref().map(|(_, frame)| frame)
    }
}

impl<'a> DockingLoop<CameraEyes<'a>> {
    /// Starts an attempt from the simulation's current state with the rendered Kinect and
    /// the docking vision, ending at capture plus `params.settle_s`, failure or
    /// `max_time_s` of simulated time (rounded to whole camera periods).
    pub fn new(
        sim: &mut Simulation,
        renderer: &'a mut Renderer,
        detector: Option<&'a mut DetectorWorker>,
        params: &LoopParams,
        max_time_s: f64,
    ) -> Result<Self, LoopError> {
        let eyes = CameraEyes::new(sim, renderer, detector, params)?;
        Self::with_eyes(sim, eyes, params, max_time_s)
    }
}

impl<'a> DockingLoop<CameraEyes<'a>> {
    /// [`DockingLoop::new`] with `io`'s renderer and detector; `io`'s observer comes back for
    /// the caller to show the ticks to.
    pub fn with_io(
        sim: &mut Simulation,
        io: LoopIo<'a>,
        params: &LoopParams,
        max_time_s: f64,
    ) -> Result<(Self, &'a mut dyn LoopObserver), LoopError> {
        let run = Self::new(sim, io.renderer, io.detector, params, max_time_s)?;
        Ok((run, io.observer))
    }
}

impl<E: Eyes> DockingLoop<E> {
    /// Starts an attempt that sees with `eyes` (see [`DockingLoop::new`]).
    pub fn with_eyes(
        sim: &mut Simulation,
        eyes: E,
        params: &LoopParams,
        max_time_s: f64,
    ) -> Result<Self, LoopError> {
        let apad_index = sim
            .fleet
            .apads()
            .iter()
            .position(|a| a.id() == params.apad_id)
            .ok_or(LoopError::NoApad(params.apad_id))?;
        let sun = sim.world.sun();
        let mut controller = DockingController::new(params.docking, params.dock);
        let start_s = sim.world.time_s();
        sim.fleet.pan_to_dock(params.apad_id, params.dock)?;
        let transit = params.reported_m.map(|target_m| {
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
        Ok(Self {
            eyes,
            controller,
            transit,
            reapproaches_planned: 0,
            params: *params,
            apad_index,
            start_s,
            steps_per_frame,
            max_ticks: (max_time_s / params.camera_period_s).round() as u64,
            settle_ticks: (params.settle_s / params.camera_period_s).round() as u64,
            ticks: 0,
            frames: 0,
            docked_ticks: 0,
            charging_ticks: 0,
            last_tracked: None,
            hold_at: None,
            samples: Vec::new(),
            done: false,
        })
    }

    /// The dock this attempt docks with (0..3).
    pub fn dock(&self) -> usize {
        self.params.dock
    }

    /// Physics steps per camera tick.
    pub fn steps_per_tick(&self) -> u64 {
        self.steps_per_frame
    }

    /// Whether the attempt has ended (captured and settled, failed or timed out).
    pub fn done(&self) -> bool {
        self.done
    }

    /// One camera tick: sense (look, until the capture), decide, command, log, then step
    /// the physics to the next tick. `None` once the attempt has ended.
    pub fn tick(&mut self, sim: &mut Simulation) -> Result<Option<TickOutput<'_>>, LoopError> {
        let Some(sensed) = self.sense(sim)? else {
            return Ok(None);
        };
        let command = sensed.command;
        self.act(sim, sensed, command).map(Some)
    }

    /// The tick of [`Self::tick`] without the physics step: the caller steps the world
    /// [`Self::steps_per_tick`] times before the next call. `None` once the attempt has
    /// ended.
    pub fn control(&mut self, sim: &mut Simulation) -> Result<Option<TickOutput<'_>>, LoopError> {
        let Some(sensed) = self.sense(sim)? else {
            return Ok(None);
        };
        let command = sensed.command;
        let view = self.apply(sim, sensed, command)?;
        Ok(Some(self.output(view)))
    }

    /// The first half of [`Self::tick`], for a policy of its own (a learning agent): looks
    /// (until the capture) and lets the docking controller decide; `None` once the attempt
    /// has ended. [`Self::act`] then carries out the policy's command in its place.
    pub fn sense(&mut self, sim: &mut Simulation) -> Result<Option<Sensed>, LoopError> {
        if self.done || self.ticks >= self.max_ticks + self.docked_ticks {
            self.done = true;
            return Ok(None);
        }
        let params = self.params;
        let t = sim.world.time_s();
        let apad = &sim.fleet.apads()[self.apad_index];
        let pan_moving = apad.pan().moving();
        let dock_state = apad.docks()[params.dock];
        let (in_slot, captured) = (dock_state.slot.is_some(), dock_state.captured.is_some());
        let nav = *apad.estimate();
        let docked = self.controller.phase() == Phase::Docked;
        // Once captured the controller holds and needs no camera: nothing is seen.
        let look = if docked {
            Look::default()
        } else {
            self.eyes.look(sim, self.params.apad_id, t, pan_moving)?
        };
        let Look { seen, view, cap } = look;
        let tracked = seen.tracked.map(|o| o.position);
        let command = self.controller.update(&Observation {
            time_s: t,
            target: tracked.map(|[x, y]| [x as f32, y as f32]),
            pan_moving,
            in_slot,
            captured,
            transit: self
                .transit
                .as_mut()
                .map(|plan| plan.goal(nav.position_m, nav.heading_rad)),
        });
        if self.controller.reapproaches() > self.reapproaches_planned {
            // A whole search turn found nothing: approach the reported position again,
            // round it if the camera looked into a low sun (the aPad knows the sun's place
            // from its clock and position), closer otherwise.
            self.reapproaches_planned = self.controller.reapproaches();
            if let (Some(plan), Some(target_m)) = (self.transit.as_mut(), params.reported_m) {
                let sun = sim.world.sun();
                *plan = TransitPlan::reapproach(
                    nav.position_m,
                    target_m,
                    params.docking.transit_stop_m,
                    (sun.azimuth_deg, sun.elevation_deg),
                );
            }
        }
        Ok(Some(Sensed {
            time_s: t,
            seen,
            pan_moving,
            in_slot,
            captured,
            command,
            view,
            cap,
            nav,
            docked,
        }))
    }

    /// The second half of [`Self::tick`]: logs the tick with `command` (the controller's,
    /// [`Sensed::command`], or a policy's), commands the aPad and steps the physics to the
    /// next tick (not after the attempt's last tick).
    pub fn act(
        &mut self,
        sim: &mut Simulation,
        sensed: Sensed,
        command: Command,
    ) -> Result<TickOutput<'_>, LoopError> {
        let view = self.apply(sim, sensed, command)?;
        if !self.done {
            for _ in 0..self.steps_per_frame {
                sim.step()?;
            }
        }
        Ok(self.output(view))
    }

    fn output(&self, view: Option<(WorldSnapshot, Frame)>) -> TickOutput<'_> {
        let (snapshot, frame) = view.unzip();
        TickOutput {
            sample: self.samples.last().expect("a tick logs a sample"),
            frame,
            snapshot,
        }
    }

    /// Logs the tick sensed with `command` and commands the aPad; the frame rendered, if
    /// any.
    fn apply(
        &mut self,
        sim: &mut Simulation,
        sensed: Sensed,
        command: Command,
    ) -> Result<Option<(WorldSnapshot, Frame)>, LoopError> {
        let params = self.params;
        let Sensed {
            time_s: t,
            seen,
            view,
            cap,
            nav,
            docked,
            ..
        } = sensed;
        self.frames += u64::from(view.is_some());
        let tracked = seen.tracked.map(|o| o.position);
        self.last_tracked = tracked.or(self.last_tracked);
        let truth = self.truth(sim, cap)?;
        self.ticks += 1;
        if docked {
            self.docked_ticks += 1;
            self.charging_ticks += u64::from(truth.charging);
        }
        let phase = self.controller.phase();
        self.samples.push(LoopSample {
            time_s: t,
            phase,
            sensor: self.eyes.sensor(),
            estimate_m: nav.position_m,
            estimate_heading_rad: nav.heading_rad,
            vision: SampleVision {
                threshold_box: seen.threshold.map(|d| d.bbox_px),
                threshold: seen.threshold.map(|d| d.centre()),
                detector_box: seen.detector.map(|d| d.bbox_px),
                detector: seen.detector.map(|d| d.centre()),
                detector_score: seen.detector.map(|d| d.score),
                tracked,
                tracked_velocity: seen.tracked.map(|o| o.velocity),
                tracked_variance: seen.tracked.map(|o| o.variance),
            },
            command: SampleCommand {
                nu_ref: command.nu_ref,
                shutter_closing: command.shutter == ShutterCommand::Close,
            },
            gauges: gauges_of(&sim.fleet.apads()[self.apad_index]),
            truth,
        });
        // Hold where the aPad believes it is: its navigation estimate, never the truth.
        let primitive = match command.nu_ref {
            Some(nu) => {
                self.hold_at = None;
                Primitive::VelocityThroughWater { nu }
            }
            None => *self.hold_at.get_or_insert(Primitive::Hold {
                target_m: nav.position_m,
                heading_rad: nav.heading_rad,
            }),
        };
        sim.fleet.command(params.apad_id, primitive)?;
        sim.fleet
            .set_shutter(params.apad_id, params.dock, command.shutter)?;
        self.done = match phase {
            Phase::Failed(_) => true,
            Phase::Docked => self.docked_ticks >= self.settle_ticks,
            _ => false,
        };
        Ok(view)
    }

    /// The controller's phase now.
    pub fn phase(&self) -> Phase {
        self.controller.phase()
    }

    /// Ground truth of this tick, for the log.
    fn truth(&self, sim: &Simulation, cap: Option<CapTruth>) -> Result<SampleTruth, LoopError> {
        let pose = sim.fleet.apads()[self.apad_index]
            .pose(&sim.world)
            .ok_or(LoopError::NoApad(self.params.apad_id))?;
        let apad_m = [pose.translation.x, pose.translation.y];
        let (nearest_amussel_m, nearest_amussel_distance_m) = nearest_amussel(sim, apad_m);
        Ok(SampleTruth {
            apad_m,
            heading_rad: lagoon_vessels::fleet::heading_rad(pose.rotation),
            nearest_amussel_m,
            nearest_amussel_distance_m,
            charging: sim.fleet.amussels().iter().any(|m| m.charging()),
            cap,
        })
    }

    /// The samples logged so far.
    pub fn samples(&self) -> &[LoopSample] {
        &self.samples
    }

    /// The outcome of the attempt (at any tick; complete once [`Self::done`]).
    pub fn finish(self) -> DockOutcome {
        self.finish_with_eyes().0
    }

    /// The outcome, and the eyes back (their renderer and detector for the next attempt).
    pub fn finish_with_eyes(self) -> (DockOutcome, E) {
        let docked_at = self
            .controller
            .timeline()
            .iter()
            .find(|c| c.phase == Phase::Docked)
            .map(|c| c.time_s - self.start_s);
        let outcome = DockOutcome {
            success: docked_at.is_some(),
            time_to_dock_s: docked_at,
            final_phase: self.controller.phase(),
            timeline: self.controller.timeline().to_vec(),
            last_tracked: self.last_tracked,
            charging: self.samples.last().is_some_and(|s| s.truth.charging),
            settled_s: self.docked_ticks as f64 * self.params.camera_period_s,
            charging_fraction: (self.docked_ticks > 0)
                .then(|| self.charging_ticks as f64 / self.docked_ticks as f64),
            frames: self.frames,
            samples: self.samples,
        };
        (outcome, self.eyes)
    }
}

/// Runs one docking attempt from the simulation's current state to its end (see
/// [`DockingLoop::new`]), every tick shown to `io.observer`.
pub fn dock(
    sim: &mut Simulation,
    io: LoopIo<'_>,
    params: &LoopParams,
    max_time_s: f64,
) -> Result<DockOutcome, LoopError> {
    let (mut run, observer) = DockingLoop::with_io(sim, io, params, max_time_s)?;
    while let Some(out) = run.tick(sim)? {
        observer.tick(out.sample, out.frame.as_ref())?;
    }
    Ok(run.finish())
}

/// The nearest aMussel's position (m, world) and horizontal distance from `apad_m` (m).
pub fn nearest_amussel(sim: &Simulation, apad_m: [f32; 2]) -> ([f32; 2], f32) {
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
