//! `Scenario` and `Simulation`: scenario files, stepping, poses, batteries, fleet commands
//! and rendered frames.

use lagoon_vessels::ApadId;
use std::path::PathBuf;
use std::sync::Mutex;

use lagoon::scenario::{DEFAULT_DOCK_SCENARIO, DEFAULT_DOCK_SCENARIO_ORIGIN, Scenario};
use lagoon::simulation::Simulation;
use lagoon_camera::render::capture::world_snapshot;
use lagoon_camera::render::{KinectModel, Renderer, Sensor, label_frame};
use lagoon_engine::rapier3d::prelude::RigidBody;
use lagoon_vessels::docks::ShutterCommand;
use lagoon_vessels::primitives::Primitive;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::{OrPy, PyFrame, frame_to_py};

/// A validated scenario file (`Scenario(...)` in RON).
#[pyclass(module = "lagoon._lagoon", name = "Scenario", frozen)]
#[derive(Clone)]
pub struct PyScenario {
    pub inner: Scenario,
    /// The path (or embedded name) errors and dataset names use.
    pub origin: String,
    /// Where relative files of the scenario resolve.
    pub base_dir: PathBuf,
}

impl PyScenario {
    /// This scenario with `seed` in place of its own.
    pub fn with_seed(&self, seed: Option<u64>) -> Scenario {
        let mut s = self.inner.clone();
        if let Some(seed) = seed {
            s.seed = seed;
        }
        s
    }

    /// Builds the world of this scenario with `seed` (or its own).
    pub fn build(&self, seed: Option<u64>) -> PyResult<(Scenario, Simulation)> {
        let scenario = self.with_seed(seed);
        let sim = scenario.build(&self.base_dir, &self.origin).or_py()?;
        Ok((scenario, sim))
    }
}

#[pymethods]
impl PyScenario {
    /// Reads and validates the scenario file at `path`; errors name `file:line:column`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let (inner, origin, base_dir) = Scenario::load_or_embedded(Some(&path), "", "").or_py()?;
        Ok(Self {
            inner,
            origin,
            base_dir,
        })
    }

    /// The built-in docking scenario of `lagoon dock` (`assets/scenarios/dock-calm.ron`).
    #[staticmethod]
    fn default() -> PyResult<Self> {
        let (inner, origin, base_dir) =
            Scenario::load_or_embedded(None, DEFAULT_DOCK_SCENARIO, DEFAULT_DOCK_SCENARIO_ORIGIN)
                .or_py()?;
        Ok(Self {
            inner,
            origin,
            base_dir,
        })
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    #[getter]
    fn origin(&self) -> String {
        self.origin.clone()
    }

    #[getter]
    fn dt_s(&self) -> f32 {
        self.inner.dt_s
    }

    #[getter]
    fn duration_s(&self) -> f32 {
        self.inner.duration_s
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, origin={:?}, seed={})",
            self.inner.name, self.origin, self.inner.seed
        )
    }
}

struct SimInner {
    sim: Simulation,
    /// Started at the first render.
    renderer: Option<Renderer>,
    noise_seed: u64,
    frames: u64,
}

/// A running scenario: world, fleet and logged bodies.
#[pyclass(module = "lagoon._lagoon", name = "Simulation")]
pub struct PySimulation {
    inner: Mutex<SimInner>,
    names: Vec<String>,
}

/// `"rgb"` or `"ir"`.
pub fn parse_sensor(name: &str) -> PyResult<Sensor> {
    match name {
        "rgb" => Ok(Sensor::Rgb),
        "ir" => Ok(Sensor::Ir),
        other => Err(PyValueError::new_err(format!(
            "sensor must be \"rgb\" or \"ir\", got {other:?}"
        ))),
    }
}

pub(crate) fn shutter(closed: bool) -> ShutterCommand {
    if closed {
        ShutterCommand::Close
    } else {
        ShutterCommand::Open
    }
}

impl PySimulation {
    fn lock(&self) -> std::sync::MutexGuard<'_, SimInner> {
        crate::lock(&self.inner)
    }

    /// `f` of every logged body, in the order of `body_names`.
    fn per_body<const N: usize>(&self, f: impl Fn(&RigidBody) -> [f32; N]) -> Vec<[f32; N]> {
        let g = self.lock();
        let bodies = &g.sim.world.physics().bodies;
        g.sim.tracked.iter().map(|t| f(&bodies[t.handle])).collect()
    }
}

#[pymethods]
impl PySimulation {
    /// Builds `scenario`'s world with `seed` (default: the scenario's own).
    #[new]
    #[pyo3(signature = (scenario, seed = None))]
    fn new(py: Python<'_>, scenario: &PyScenario, seed: Option<u64>) -> PyResult<Self> {
        let (scenario, sim) = py.detach(|| scenario.build(seed))?;
        let names = sim.tracked.iter().map(|t| t.name.clone()).collect();
        Ok(Self {
            inner: Mutex::new(SimInner {
                sim,
                renderer: None,
                noise_seed: scenario.seed,
                frames: 0,
            }),
            names,
        })
    }

    /// Advances `n` fixed steps (vessels act, then the world integrates), GIL released.
    #[pyo3(signature = (n = 1))]
    fn step(&self, py: Python<'_>, n: u64) -> PyResult<()> {
        py.detach(|| {
            let mut g = self.lock();
            (0..n).try_for_each(|_| g.sim.step())
        })
        .or_py()
    }

    #[getter]
    fn time_s(&self) -> f64 {
        self.lock().sim.world.time_s()
    }

    #[getter]
    fn dt_s(&self) -> f32 {
        self.lock().sim.world.dt_s()
    }

    /// Logged bodies: aPads (`apad<id>`), aMussels (`amussel<id>`), objects, in that order.
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Every logged body's pose `[x, y, z, qx, qy, qz, qw]` (m, world ENU; unit quaternion).
    fn poses(&self) -> Vec<[f32; 7]> {
        self.per_body(|b| {
            let (p, q) = (b.translation(), b.rotation());
            [p.x, p.y, p.z, q.x, q.y, q.z, q.w]
        })
    }

    /// Every logged body's velocity `[vx, vy, vz, wx, wy, wz]` (m/s, rad/s, world).
    fn velocities(&self) -> Vec<[f32; 6]> {
        self.per_body(|b| {
            let (v, w) = (b.linvel(), b.angvel());
            [v.x, v.y, v.z, w.x, w.y, w.z]
        })
    }

    /// aPad ids, aMussel ids.
    fn ids(&self) -> (Vec<u32>, Vec<u32>) {
        let g = self.lock();
        (
            g.sim.fleet.apads().iter().map(|a| a.id().0).collect(),
            g.sim.fleet.amussels().iter().map(|m| m.id().0).collect(),
        )
    }

    /// aPad states of charge; aMussel primary and secondary cell levels (0..1).
    fn batteries(&self) -> (Vec<f32>, Vec<[f32; 2]>) {
        let g = self.lock();
        (
            g.sim
                .fleet
                .apads()
                .iter()
                .map(|a| a.battery().charge())
                .collect(),
            g.sim
                .fleet
                .amussels()
                .iter()
                .map(|m| [m.batteries().primary, m.batteries().secondary])
                .collect(),
        )
    }

    /// Gives aPad `apad_id` a motion primitive (see `lagoon.Simulation.command`).
    #[pyo3(signature = (apad_id, primitive, *, nu = None, tau = None, target_m = None,
        heading_rad = 0.0, speed_m_s = 0.3, victory_radius_m = 0.5, from_m = None,
        radius_m = 3.0))]
    #[allow(clippy::too_many_arguments)]
    fn command(
        &self,
        apad_id: u32,
        primitive: &str,
        nu: Option<[f32; 3]>,
        tau: Option<[f32; 3]>,
        target_m: Option<[f32; 2]>,
        heading_rad: f32,
        speed_m_s: f32,
        victory_radius_m: f32,
        from_m: Option<[f32; 2]>,
        radius_m: f32,
    ) -> PyResult<()> {
        let need = |v: Option<[f32; 3]>, name: &str| {
            v.ok_or_else(|| PyValueError::new_err(format!("{primitive} needs {name}")))
        };
        let target =
            || target_m.ok_or_else(|| PyValueError::new_err(format!("{primitive} needs target_m")));
        let p = match primitive {
            "idle" => Primitive::Idle,
            "wrench" => Primitive::Wrench {
                tau: need(tau, "tau")?,
            },
            "velocity" => Primitive::Velocity {
                nu: need(nu, "nu")?,
            },
            "velocity_through_water" => Primitive::VelocityThroughWater {
                nu: need(nu, "nu")?,
            },
            "goto" => Primitive::GoTo {
                target_m: target()?,
                speed_m_s,
                victory_radius_m,
            },
            "hold" => Primitive::Hold {
                target_m: target()?,
                heading_rad,
            },
            "loiter" => Primitive::Loiter {
                target_m: target()?,
                radius_m,
                speed_m_s,
            },
            "line_follow" => Primitive::LineFollow {
                from_m: from_m.ok_or_else(|| PyValueError::new_err("line_follow needs from_m"))?,
                to_m: target()?,
                speed_m_s,
                victory_radius_m,
            },
            other => {
                return Err(PyValueError::new_err(format!(
                    "primitive must be one of idle, wrench, velocity, velocity_through_water, goto, hold, loiter, line_follow; got {other:?}"
                )));
            }
        };
        self.lock().sim.fleet.command(ApadId(apad_id), p).or_py()
    }

    /// Every aPad holds the position and heading it believes it has.
    fn hold_station(&self) -> PyResult<()> {
        self.lock().sim.hold_station().or_py()
    }

    /// Commands aPad `apad_id`'s dock `dock` (0..3) shutter closed or open.
    fn set_shutter(&self, apad_id: u32, dock: usize, closed: bool) -> PyResult<()> {
        self.lock()
            .sim
            .fleet
            .set_shutter(ApadId(apad_id), dock, shutter(closed))
            .or_py()
    }

    /// Turns aPad `apad_id`'s Kinect pan towards dock `dock` (0..3).
    fn pan_to_dock(&self, apad_id: u32, dock: usize) -> PyResult<()> {
        self.lock()
            .sim
            .fleet
            .pan_to_dock(ApadId(apad_id), dock)
            .or_py()
    }

    /// Renders the Kinect of the `apad`-th aPad (GIL released): the frame and, with
    /// `ground_truth`, the labels as JSON.
    #[pyo3(signature = (sensor = "rgb", ground_truth = false, apad = 0))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        sensor: &str,
        ground_truth: bool,
        apad: usize,
    ) -> PyResult<(PyFrame<'py>, Option<String>)> {
        let sensor = parse_sensor(sensor)?;
        let (frame, labels) = py.detach(|| -> PyResult<_> {
            let mut g = self.lock();
            let g = &mut *g;
            if apad >= g.sim.fleet.apads().len() {
                return Err(PyValueError::new_err(format!(
                    "apad {apad} out of range: the scenario has {} aPads",
                    g.sim.fleet.apads().len()
                )));
            }
            if g.renderer.is_none() {
                g.renderer = Some(Renderer::new(KinectModel::default()).or_py()?);
            }
            let renderer = g.renderer.as_mut().expect("started above");
            let snapshot = world_snapshot(
                &g.sim.world,
                &g.sim.fleet,
                g.sim.fleet.apads()[apad].id(),
                (renderer.kinect(), sensor),
                g.sim.camera,
                g.sim.distractors(),
            )
            .or_py()?;
            let frame = renderer
                .render(&snapshot, sensor, g.noise_seed ^ g.frames, ground_truth)
                .or_py()?;
            g.frames += 1;
            let labels = if ground_truth {
                let labels = label_frame(&snapshot, &frame);
                Some(serde_json::to_string(&labels).map_err(|e| crate::to_py(&e))?)
            } else {
                None
            };
            Ok((frame, labels))
        })?;
        Ok((frame_to_py(py, &frame), labels))
    }
}
