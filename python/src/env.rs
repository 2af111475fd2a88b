//! `DockingCore`: the closed docking loop (`lagoon::closed_loop::DockingLoop` with the
//! rendered Kinect and the real vision) one camera tick at a time, with the command given
//! from Python in place of the docking controller's. `lagoon.gym.DockingEnv` wraps it.

use std::ptr::NonNull;
use std::sync::Mutex;

use lagoon::closed_loop::{
    CameraEyes, DockingLoop, LoopParams, Sensed, load_detector, nearest_amussel, sensor_for,
};
use lagoon::simulation::Simulation;
use lagoon_camera::render::{KinectModel, Renderer, Sensor};
use lagoon_camera::vision::DetectorWorker;
use lagoon_vessels::docking::{Command, Phase};
use lagoon_vessels::docks::ShutterCommand;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

use crate::sim::PyScenario;
use crate::{OrPy, PyFrame, frame_to_py, to_py};

/// One attempt in progress. Declared before the renderer and detector it borrows from
/// [`Core`], and dropped before them.
struct Attempt {
    sim: Simulation,
    run: DockingLoop<CameraEyes<'static>>,
    /// This tick's senses, waiting for the command; `None` once the attempt has ended.
    sensed: Option<Sensed>,
    apad_index: usize,
}

/// The loop's renderer and detector, owned here and lent to each attempt's loop.
struct Core {
    attempt: Option<Attempt>,
    renderer: NonNull<Renderer>,
    detector: Option<NonNull<DetectorWorker>>,
}

// SAFETY: the renderer and detector are owned by `Core` (boxed, freed in `Drop` after the
// attempt that borrows them), both are `Send`, and `Core` is only reached through a `Mutex`.
unsafe impl Send for Core {}

impl Drop for Core {
    fn drop(&mut self) {
        self.attempt = None;
        // SAFETY: from `Box::into_raw` in `DockingCore::new`; no attempt borrows them now.
        unsafe {
            drop(Box::from_raw(self.renderer.as_ptr()));
            if let Some(d) = self.detector {
                drop(Box::from_raw(d.as_ptr()));
            }
        }
    }
}

/// What the aPad sensed at a tick, the controller's command, and the episode's state.
#[derive(IntoPyObject)]
pub struct Tick<'py> {
    time_s: f64,
    /// Tracker: position, velocity, variance (normalised upright units).
    tracked: Option<([f64; 2], [f64; 2], [f64; 2])>,
    threshold: Option<[f64; 2]>,
    detector: Option<[f64; 2]>,
    pan_moving: bool,
    in_slot: bool,
    captured: bool,
    /// The docking controller's command: ν* (`None` = hold) and the shutter closed.
    controller_nu: Option<[f32; 3]>,
    controller_close: bool,
    frame: Option<PyFrame<'py>>,
    /// The attempt has ended (no more commands).
    done: bool,
    phase: String,
    /// Ground truth, for the reward only: the nearest aMussel's horizontal distance (m).
    distance_m: f32,
}

/// The closed docking loop for a learning agent.
#[pyclass(module = "lagoon._lagoon")]
pub struct DockingCore {
    core: Mutex<Core>,
    scenario: PyScenario,
    sensor: Sensor,
}

fn phase_name(phase: Phase) -> String {
    match phase {
        Phase::Failed(f) => format!("Failed({f:?})"),
        p => format!("{p:?}"),
    }
}

impl Attempt {
    fn tick<'py>(&self, py: Python<'py>, with_frame: bool) -> Tick<'py> {
        let pose = self.sim.fleet.apads()[self.apad_index].pose(&self.sim.world);
        let distance_m = pose.map_or(f32::NAN, |p| {
            nearest_amussel(&self.sim, [p.translation.x, p.translation.y]).1
        });
        let phase = phase_name(self.run.phase());
        let Some(s) = &self.sensed else {
            return Tick {
                time_s: self.sim.world.time_s(),
                tracked: None,
                threshold: None,
                detector: None,
                pan_moving: false,
                in_slot: false,
                captured: false,
                controller_nu: None,
                controller_close: false,
                frame: None,
                done: true,
                phase,
                distance_m,
            };
        };
        Tick {
            time_s: s.time_s,
            tracked: s.seen.tracked.map(|o| (o.position, o.velocity, o.variance)),
            threshold: s.seen.threshold.map(|d| d.centre()),
            detector: s.seen.detector.map(|d| d.centre()),
            pan_moving: s.pan_moving,
            in_slot: s.in_slot,
            captured: s.captured,
            controller_nu: s.command.nu_ref,
            controller_close: s.command.shutter == ShutterCommand::Close,
            frame: if with_frame {
                s.frame().map(|f| frame_to_py(py, f))
            } else {
                None
            },
            done: false,
            phase,
            distance_m,
        }
    }
}

impl DockingCore {
    fn lock(&self) -> std::sync::MutexGuard<'_, Core> {
        crate::lock(&self.core)
    }

    /// The tick the attempt has sensed (after `reset` or `step`).
    fn current<'py>(&self, py: Python<'py>, with_frame: bool) -> PyResult<Tick<'py>> {
        let core = self.lock();
        let attempt = core
            .attempt
            .as_ref()
            .ok_or_else(|| PyRuntimeError::new_err("call reset() before step()"))?;
        Ok(attempt.tick(py, with_frame))
    }
}

#[pymethods]
impl DockingCore {
    /// Starts the renderer and (with `detector`; default: the scenario's
    /// `docking.detector`, as `lagoon dock`) the SSD detector for `scenario`'s attempts.
    #[new]
    #[pyo3(signature = (scenario, detector = None))]
    fn new(py: Python<'_>, scenario: &PyScenario, detector: Option<bool>) -> PyResult<Self> {
        let detector = detector.unwrap_or(scenario.inner.docking.detector);
        let (renderer, detector, sensor) = py.detach(|| -> PyResult<_> {
            let (_, sim) = scenario.build(None)?;
            let renderer = Renderer::new(KinectModel::default()).or_py()?;
            let detector = detector.then(load_detector).transpose().or_py()?;
            Ok((renderer, detector, sensor_for(&sim)))
        })?;
        Ok(Self {
            core: Mutex::new(Core {
                attempt: None,
                renderer: NonNull::from(Box::leak(Box::new(renderer))),
                detector: detector.map(|d| NonNull::from(Box::leak(Box::new(d)))),
            }),
            scenario: scenario.clone(),
            sensor,
        })
    }

    /// The camera the loop docks with: `"rgb"`, or `"ir"` at night.
    #[getter]
    fn sensor(&self) -> &'static str {
        self.sensor.name()
    }

    /// The episode length (s): the scenario's `duration_s`.
    #[getter]
    fn max_time_s(&self) -> f32 {
        self.scenario.inner.duration_s
    }

    /// Starts a new attempt with the scenario under `seed` and senses its first tick.
    #[pyo3(signature = (seed, with_frame = false))]
    fn reset<'py>(&self, py: Python<'py>, seed: u64, with_frame: bool) -> PyResult<Tick<'py>> {
        let core = &self.core;
        let scenario = &self.scenario;
        py.detach(|| -> PyResult<()> {
            let mut core = crate::lock(core);
            core.attempt = None; // gives the renderer and detector back
            let (scenario_s, mut sim) = scenario.build(Some(seed))?;
            let params = LoopParams {
                settle_s: 0.0,
                ..LoopParams::for_scenario(&scenario_s).ok_or_else(|| {
                    PyRuntimeError::new_err(format!(
                        "{}: the scenario has no aPad",
                        scenario.origin
                    ))
                })?
            };
            // SAFETY: the attempt is dropped before these are freed (`Core::drop`) and is
            // the only borrower: the previous attempt was dropped above.
            let renderer: &'static mut Renderer = unsafe { &mut *core.renderer.as_ptr() };
            let detector = core.detector.map(|d| unsafe { &mut *d.as_ptr() });
            let mut run = DockingLoop::new(
                &mut sim,
                renderer,
                detector,
                &params,
                f64::from(scenario_s.duration_s),
            )
            .or_py()?;
            let apad_index = sim
                .fleet
                .apads()
                .iter()
                .position(|a| a.id() == params.apad_id)
                .unwrap_or(0);
            let sensed = run.sense(&mut sim).or_py()?;
            core.attempt = Some(Attempt {
                sim,
                run,
                sensed,
                apad_index,
            });
            Ok(())
        })?;
        self.current(py, with_frame)
    }

    /// Carries out the command (ν* = `[u, v, r]`, or `None` to hold at the navigation
    /// estimate; the shutter closed or open) for one camera tick, steps the physics, and
    /// senses the next tick.
    #[pyo3(signature = (nu, close, with_frame = false))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        nu: Option<[f32; 3]>,
        close: bool,
        with_frame: bool,
    ) -> PyResult<Tick<'py>> {
        py.detach(|| -> PyResult<()> {
            let mut core = self.lock();
            let attempt = core
                .attempt
                .as_mut()
                .ok_or_else(|| PyRuntimeError::new_err("call reset() before step()"))?;
            let sensed = attempt
                .sensed
                .take()
                .ok_or_else(|| PyRuntimeError::new_err("the episode has ended: call reset()"))?;
            let command = Command {
                nu_ref: nu,
                shutter: crate::sim::shutter(close),
            };
            attempt
                .run
                .act(&mut attempt.sim, sensed, command)
                .map_err(|e| to_py(&e))?;
            attempt.sensed = attempt.run.sense(&mut attempt.sim).or_py()?;
            Ok(())
        })?;
        self.current(py, with_frame)
    }
}
