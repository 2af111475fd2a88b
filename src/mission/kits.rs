//! How a physical mission docks: [`MeasuredKit`] (physics fidelity: the docking loop sees
//! through the vision's measurement model) and [`CameraKit`] (pixel fidelity: the rendered
//! Kinect and the real vision, one renderer and detector per aPad that docks at once).

use std::sync::Arc;

use lagoon_camera::render::Renderer;
use lagoon_camera::vision::DetectorWorker;
use lagoon_camera::vision::measurement::MeasurementModel;
use lagoon_vessels::ApadId;
use lagoon_vessels::docking::ParameterSet;

use super::physics::DockingKit;
use crate::closed_loop::{CameraEyes, LoopError, LoopParams, ModelEyes};
use crate::scenario::{CameraSpec, Scenario};
use crate::simulation::Simulation;

/// After a capture, how long the mission's docking loop holds before the order is done
/// (s): long enough for the lock to engage on the coil seat.
pub const MISSION_SETTLE_S: f64 = 2.0;

/// The docking settings a mission scenario gives every attempt.
#[derive(Clone, Copy, Debug)]
struct Settings {
    set: ParameterSet,
    /// The camera section: the vision's latencies.
    camera: CameraSpec,
    sun_side: bool,
    seed: u64,
    attempts: u64,
    /// Log the cap's ground-truth label every tick (for scoring the vision).
    label_frames: bool,
}

impl Settings {
    fn of(scenario: &Scenario) -> Self {
        Self {
            set: scenario.docking_parameters,
            camera: scenario.camera,
            sun_side: scenario.docking.sun_side,
            seed: scenario.seed,
            attempts: 0,
            label_frames: false,
        }
    }

    /// Attempt parameters: a transit to `reported_m`, then docking proper; sensor noise
    /// from the scenario's seed and the attempt's number.
    fn params(&self, apad_id: ApadId, dock: usize, reported_m: [f32; 2]) -> LoopParams {
        LoopParams {
            reported_m: Some(reported_m),
            sun_side: self.sun_side,
            settle_s: MISSION_SETTLE_S,
            label_frames: self.label_frames,
            ..LoopParams::new(
                apad_id,
                dock,
                self.set,
                self.seed ^ self.attempts.wrapping_mul(0x9E37_79B9_7F4A_7C15),
            )
        }
        .with_latencies(&self.camera)
    }
}

/// Physics fidelity: every attempt sees through the measurement model.
pub struct MeasuredKit {
    model: Arc<MeasurementModel>,
    settings: Settings,
}

impl MeasuredKit {
    /// Docking as `scenario` says, seeing through `model`.
    pub fn new(scenario: &Scenario, model: Arc<MeasurementModel>) -> Self {
        Self {
            model,
            settings: Settings::of(scenario),
        }
    }
}

impl MeasuredKit {
    /// Every attempt logs the cap's ground truth each tick (from the poses), for scoring.
    pub fn labelled(mut self) -> Self {
        self.settings.label_frames = true;
        self
    }
}

impl DockingKit for MeasuredKit {
    type Eyes = ModelEyes;

    fn params(&self, apad_id: ApadId, dock: usize, reported_m: [f32; 2]) -> LoopParams {
        self.settings.params(apad_id, dock, reported_m)
    }

    fn eyes(&mut self, sim: &Simulation, params: &LoopParams) -> Result<ModelEyes, LoopError> {
        self.settings.attempts += 1;
        Ok(ModelEyes::new(sim, params, Arc::clone(&self.model)))
    }
}

/// Pixel fidelity: every attempt renders the Kinect and runs the real vision, on one of the
/// renderers (and detectors) lent to the kit; as many aPads can dock at once as it holds.
pub struct CameraKit<'r> {
    free: Vec<(&'r mut Renderer, Option<&'r mut DetectorWorker>)>,
    settings: Settings,
}

impl<'r> CameraKit<'r> {
    /// Docking as `scenario` says, with these renderers and detectors.
    pub fn new(
        scenario: &Scenario,
        lent: Vec<(&'r mut Renderer, Option<&'r mut DetectorWorker>)>,
    ) -> Self {
        Self {
            free: lent,
            settings: Settings::of(scenario),
        }
    }
}

impl CameraKit<'_> {
    /// Every attempt renders the ID passes and logs the cap's label each tick, for scoring.
    pub fn labelled(mut self) -> Self {
        self.settings.label_frames = true;
        self
    }
}

impl<'r> DockingKit for CameraKit<'r> {
    type Eyes = CameraEyes<'r>;

    fn params(&self, apad_id: ApadId, dock: usize, reported_m: [f32; 2]) -> LoopParams {
        self.settings.params(apad_id, dock, reported_m)
    }

    fn eyes(&mut self, sim: &Simulation, params: &LoopParams) -> Result<CameraEyes<'r>, LoopError> {
        self.settings.attempts += 1;
        let (renderer, detector) = self.free.pop().ok_or(LoopError::NoRenderer)?;
        CameraEyes::new(sim, renderer, detector, params)
    }

    fn recycle(&mut self, eyes: CameraEyes<'r>) {
        self.free.push(eyes.into_parts());
    }
}
