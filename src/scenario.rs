//! Scenario files: RON, typed, validated, with errors that point at file:line:column.
//!
//! A scenario keeps the physical world (`world: World(...)`, see
//! [`lagoon_engine::WorldConfig`]) apart from what is put in it and how long it runs.
//! Top-level struct name `Scenario(...)`. Unknown fields are errors; omitted ones
//! take the documented defaults. Relative file paths inside the world section are
//! relative to the scenario file.

use lagoon_fields::{FieldError, locate};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use lagoon_engine::{EngineError, SeabedSpec, World, WorldConfig, WorldParams};
use lagoon_vessels::buoyancy_engine::BuoyancyMode;
use lagoon_vessels::scenario::validate_fleet;
use lagoon_vessels::{AmusselSpec, ApadSpec, FaultSpec, Fleet, VesselError};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use lagoon_camera::render::snapshot::{Environment, MAX_MUSSELS, MAX_WAVE_COMPONENTS};
use lagoon_engine::rng::RngStreams;

use crate::foxglove_log::{LogClock, StartUtc};
use crate::invariants::Bounds;
use crate::objects::ObjectSpec;
use crate::simulation::{Simulation, Tracked};
use crate::timeline::{self, Timeline, TimelineEntry};
use lagoon_planner::geometry::Point;
use lagoon_planner::mission::StartState;
use lagoon_planner::scenario::PlannerScenario;
use lagoon_vessels::docking::ParameterSet;

/// The embedded default scenario (`assets/scenarios/default.ron`).
pub const DEFAULT_SCENARIO: &str = include_str!("../assets/scenarios/default.ron");
/// Name under which the embedded default scenario reports errors.
pub const DEFAULT_SCENARIO_ORIGIN: &str = "assets/scenarios/default.ron";
/// The embedded default docking scenario (`assets/scenarios/dock-calm.ron`).
pub const DEFAULT_DOCK_SCENARIO: &str = include_str!("../assets/scenarios/dock-calm.ron");
/// Name under which the embedded docking scenario reports errors.
pub const DEFAULT_DOCK_SCENARIO_ORIGIN: &str = "assets/scenarios/dock-calm.ron";

/// A scenario: world, contents, timing and seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Human-readable name.
    pub name: String,
    /// Seed of every random stream.
    #[serde(default)]
    pub seed: u64,
    /// Fixed physics step (s).
    #[serde(default = "default_dt")]
    pub dt_s: f32,
    /// Simulated duration of a run (s).
    #[serde(default = "default_duration")]
    pub duration_s: f32,
    /// The UTC instant the run starts at (RFC 3339, e.g. `"2018-10-11T12:43:07.349Z"`, the
    /// default): the epoch of the logs' times (see [`crate::foxglove_log::clock`]).
    #[serde(default)]
    pub start_utc: StartUtc,
    /// Trajectory log rate (Hz).
    #[serde(default = "default_log_rate")]
    pub log_rate_hz: f32,
    /// The physical world.
    pub world: WorldConfig,
    /// aPads (see [`lagoon_vessels::ApadSpec`]).
    #[serde(default)]
    pub apads: Vec<ApadSpec>,
    /// aMussels (see [`lagoon_vessels::AmusselSpec`]).
    #[serde(default)]
    pub amussels: Vec<AmusselSpec>,
    /// Scripted faults (see [`lagoon_vessels::FaultSpec`]).
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
    /// Passive floating or sunken objects.
    #[serde(default)]
    pub objects: Vec<ObjectSpec>,
    /// Table 2.2's parameter set for docking in this water (`Calm` or `Turbulent`).
    #[serde(default)]
    pub docking_parameters: ParameterSet,
    /// The docking camera's conditions and the detector's compute time.
    #[serde(default)]
    pub camera: CameraSpec,
    /// How `lagoon dock` docks: which dock, what the aPad is told, whether the detector
    /// runs (a failed campaign trial records all of it, so it replays exactly).
    #[serde(default)]
    pub docking: DockingSpec,
    /// A planner mission on this world (`mission: PlannerScenario(...)`): its aPad start
    /// positions, aMussel placement, batteries, drift, θ, thresholds and length make the
    /// fleet, so `apads` and `amussels` stay empty; `lagoon mission` runs it at any fidelity.
    #[serde(default)]
    pub mission: Option<PlannerScenario>,
    /// A shore charger the mission's aPads go to when their own packs run low (see
    /// [`ShoreCharger`]); missions only.
    #[serde(default)]
    pub shore_charger: Option<ShoreCharger>,
    /// What changes during the run, and when (see [`crate::timeline`]): sea state, wind,
    /// current, sun, camera conditions, faults, debris.
    #[serde(default)]
    pub timeline: Vec<TimelineEntry>,
    /// The bounds of the invariants a stress run checks every step (see
    /// [`crate::invariants::Bounds`]).
    #[serde(default)]
    pub invariants: Bounds,
    /// Check the invariants within [`Scenario::invariants`] every step of the simulation
    /// [`Scenario::build`] makes (the stress runs set it); not part of the file.
    #[serde(skip)]
    pub watch: bool,
    /// The text the scenario was parsed from, so that checks at [`Scenario::build`] point at
    /// file:line:column too; not part of the scenario's value.
    #[serde(skip)]
    source: SourceText,
}

/// The RON text a scenario was read from. Equal to every other (a scenario's value is its
/// fields, not how it was written) and printed as its length.
#[derive(Clone, Default)]
struct SourceText(Option<Arc<str>>);

impl PartialEq for SourceText {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for SourceText {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let len = self.0.as_ref().map_or(0, |t| t.len());
        write!(f, "SourceText({len} bytes)")
    }
}

/// Highest start accepted for an object's centre (m above still water).
pub const MAX_OBJECT_HEIGHT_M: f32 = 10.0;

/// How the first aPad docks with the scenario's aMussel (`docking: (...)`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DockingSpec {
    /// Which dock (0..3). Default 0.
    pub dock: usize,
    /// The aMussel's position as reported to the aPad (m, world east/north), e.g. its last
    /// GPS fix: the aPad transits towards it before searching. Default none.
    pub reported_position_m: Option<(f32, f32)>,
    /// With a reported position, approach from the side that keeps a low sun behind the
    /// camera. Default false.
    pub sun_side: bool,
    /// Run the SSD detector beside the thresholder. Default true.
    pub detector: bool,
    /// After the capture, hold the aMussel this long to see that it charges (s). Default 30.
    pub settle_s: f64,
}

impl Default for DockingSpec {
    fn default() -> Self {
        Self {
            dock: 0,
            reported_position_m: None,
            sun_side: false,
            detector: true,
            settle_s: 30.0,
        }
    }
}

/// The docking camera's conditions and the vision's compute times (`camera: (...)`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Lighting, water optics and lens conditions (`Environment(...)`, every field); when
    /// omitted, drawn from the scenario's seed the way the detector's training frames draw
    /// them ([`Environment::random`]), so the loop's camera is the one it was trained for.
    #[serde(default)]
    pub environment: Option<Environment>,
    /// Simulated time the detector takes per frame on the aPad's computer (s): its result
    /// arrives this long after the frame, and it works on the newest frame when free.
    /// Default 0.2 s, the original's; 0 gives the result in the frame's own tick.
    #[serde(default = "default_detector_latency")]
    pub detector_latency_s: f64,
    /// Simulated time from a frame to the thresholder's find on it (s): the thresholder
    /// works on every frame, as a pipeline, and its find arrives this long after the frame.
    /// Default 0.1 s, the original's 10 processed frames/s; 0 gives the find in the frame's
    /// own tick.
    #[serde(default = "default_thresholder_latency")]
    pub thresholder_latency_s: f64,
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self {
            environment: None,
            detector_latency_s: default_detector_latency(),
            thresholder_latency_s: default_thresholder_latency(),
        }
    }
}

fn default_detector_latency() -> f64 {
    0.2
}

fn default_thresholder_latency() -> f64 {
    0.1
}

fn default_dt() -> f32 {
    0.01
}
fn default_duration() -> f32 {
    60.0
}
fn default_log_rate() -> f32 {
    10.0
}

/// Why a scenario could not be used. Every variant names the file.
#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error("{file}: cannot read scenario")]
    Io {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{file}:{line}:{column}: `{field}`: expected {expected}")]
    Invalid {
        file: String,
        line: usize,
        column: usize,
        field: String,
        expected: String,
    },
    #[error("{file}")]
    World { file: String, source: EngineError },
    #[error("{file}")]
    Vessels { file: String, source: VesselError },
}

impl Scenario {
    /// Reads and validates the scenario at `path`.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_ron_str(&text, &file)
    }

    /// The embedded default scenario.
    pub fn default_scenario() -> Result<Self, ScenarioError> {
        Self::from_ron_str(DEFAULT_SCENARIO, DEFAULT_SCENARIO_ORIGIN)
    }

    /// The scenario at `path`, or the embedded `text` (named `origin`) when `path` is `None`;
    /// with the name errors use and the directory relative files are resolved against.
    pub fn load_or_embedded(
        path: Option<&Path>,
        text: &str,
        origin: &str,
    ) -> Result<(Self, String, PathBuf), ScenarioError> {
        Ok(match path {
            Some(path) => (
                Self::load(path)?,
                path.display().to_string(),
                base_dir_of(path),
            ),
            None => (
                Self::from_ron_str(text, origin)?,
                origin.to_string(),
                PathBuf::from("."),
            ),
        })
    }

    /// Parses and validates scenario text; `origin` names it in errors.
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let mut scenario: Scenario = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(text)
            .map_err(|e| ScenarioError::Syntax {
                file: origin.into(),
                line: e.span.start.line,
                column: e.span.start.col,
                message: e.code.to_string(),
            })?;
        scenario.source = SourceText(Some(Arc::from(text)));
        scenario
            .validate()
            .map_err(|e| scenario.invalid(origin, e))?;
        Ok(scenario)
    }

    /// Refuses what a physical fidelity (`physics`, `pixels`) cannot honour, located in the
    /// scenario's text: the mission's `thruster_failure`, the discrete-event model's speed
    /// factor, which the testbed would silently ignore (its thrusters fail through `faults`);
    /// an aMussel drift beyond the eddies the vessels accept.
    pub fn check_physical(&self, origin: &str) -> Result<(), ScenarioError> {
        match &self.mission {
            Some(m) if m.fleet.thruster_failure.is_some() => Err(self.invalid(
                origin,
                FieldError::new(
                    "mission.fleet.thruster_failure",
                    "none at physics or pixels fidelity (it is the discrete-event model's speed \
                     factor); the testbed's thrusters fail through `faults: [(at_s: .., kind: \
                     ThrusterLoss(apad: .., thruster: .., effectiveness: ..))]`",
                ),
            )),
            Some(m) if m.world.drift_m_s > f64::from(lagoon_vessels::scenario::MAX_EDDY_M_S) => {
                Err(self.invalid(
                    origin,
                    FieldError::new(
                        "mission.world.drift_m_s",
                        format!(
                            "at most {} m/s at physics or pixels fidelity (the aMussels' eddies),                              got {}",
                            lagoon_vessels::scenario::MAX_EDDY_M_S,
                            m.world.drift_m_s
                        ),
                    ),
                ))
            }
            _ => Ok(()),
        }
    }

    /// Refuses what the renderer cannot draw, for the commands that render (`dock`,
    /// `dock-campaign`, `dataset --scenario`, `bench dock`, pixel fidelity), located in the
    /// scenario's text: more than [`MAX_MUSSELS`] aMussels (listed, or a mission's) or a
    /// sea of more than [`MAX_WAVE_COMPONENTS`] components.
    pub fn check_renderable(&self, origin: &str) -> Result<(), ScenarioError> {
        let (field, mussels) = match &self.mission {
            Some(m) => ("mission.world.amussels", m.world.amussels),
            None => ("amussels", self.amussels.len()),
        };
        if mussels > MAX_MUSSELS {
            return Err(self.invalid(
                origin,
                FieldError::new(
                    field,
                    format!("at most {MAX_MUSSELS} aMussels for the renderer, got {mussels}"),
                ),
            ));
        }
        let components = self.world.waves.component_count();
        if components > MAX_WAVE_COMPONENTS {
            return Err(self.invalid(
                origin,
                FieldError::new(
                    "world.waves.components",
                    format!(
                        "at most {MAX_WAVE_COMPONENTS} wave components for the renderer, got \
                         {components}"
                    ),
                ),
            ));
        }
        Ok(())
    }

    /// The error `e` (its path as [`Scenario::validate`] gives it), located in the text the
    /// scenario was read from (line 1, column 1 when it was made in code).
    fn invalid(&self, origin: &str, e: FieldError) -> ScenarioError {
        let FieldError {
            path: field,
            expected,
        } = e;
        let (line, column) = locate(self.source.0.as_deref().unwrap_or(""), &field);
        ScenarioError::Invalid {
            file: origin.into(),
            line,
            column,
            field,
            expected,
        }
    }

    /// Checks every range and consistency rule; returns the field path and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.dt_s.is_finite() && self.dt_s > 0.0 && self.dt_s <= 0.1) {
            return Err(FieldError::new(
                "dt_s",
                format!("a time step in (0, 0.1] s, got {}", self.dt_s),
            ));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 1.0e7) {
            return Err(FieldError::new(
                "duration_s",
                format!("a duration in (0, 1e7] s, got {}", self.duration_s),
            ));
        }
        if !(self.log_rate_hz.is_finite()
            && self.log_rate_hz > 0.0
            && self.log_rate_hz <= 1.0 / self.dt_s)
        {
            return Err(FieldError::new(
                "log_rate_hz",
                format!(
                    "a log rate in (0, 1/dt_s = {}] Hz, got {}",
                    1.0 / self.dt_s,
                    self.log_rate_hz
                ),
            ));
        }
        self.world.validate().map_err(|e| e.within("world"))?;
        self.world
            .waves
            .check_time_step(self.dt_s)
            .map_err(|expected| FieldError::new("dt_s", expected))?;
        if let Some(c) = &self.shore_charger {
            c.validate().map_err(|e| e.within("shore_charger"))?;
            if self.mission.is_none() {
                return Err(FieldError::new(
                    "shore_charger",
                    "none without a `mission` (only a mission's aPads go to it)",
                ));
            }
        }
        match &self.mission {
            None => self.validate_fleet_and_faults(&self.apads, &self.amussels)?,
            Some(mission) => {
                mission.validate().map_err(|e| e.within("mission"))?;
                for (field, n) in [
                    ("apads", self.apads.len()),
                    ("amussels", self.amussels.len()),
                ] {
                    if n > 0 {
                        return Err(FieldError::new(
                            field,
                            "none with a `mission` (its fleet comes from the mission)",
                        ));
                    }
                }
                // The faults name the mission's vessels: aPads 1..=n, aMussels 1..=m.
                let start = StartState {
                    homes: vec![Point::default(); mission.world.amussels],
                    batteries: vec![1.0; mission.world.amussels],
                };
                let (apads, mut amussels) = crate::mission::fleet_specs(mission, &start);
                // Their eddies are the mission's drift, which the discrete-event model takes
                // at any size; `check_physical` bounds it for the fidelities that spawn them.
                amussels.iter_mut().for_each(|m| m.eddy_m_s = 0.0);
                self.validate_fleet_and_faults(&apads, &amussels)?;
            }
        }
        for (entry, object) in self.object_entries() {
            object.validate().map_err(|e| e.within(&entry))?;
        }
        self.check_names()?;
        let flat = match self.world.seabed {
            SeabedSpec::Flat { depth_m } => Some(depth_m),
            // The grid is read by `build`, which checks the depths against it.
            SeabedSpec::Bathymetry { .. } => None,
        };
        self.check_placement(|_, _| flat)?;
        if let Some(environment) = &self.camera.environment {
            environment
                .validate()
                .map_err(|e| e.within("camera.environment"))?;
        }
        self.invariants
            .validate()
            .map_err(|e| e.within("invariants"))?;
        timeline::validate(
            &self.timeline,
            self.dt_s,
            &self.world.waves,
            &self.camera_environment(),
        )?;
        let d = &self.docking;
        if d.dock > 3 {
            return Err(FieldError::new(
                "docking.dock",
                format!("a dock index 0..3, got {}", d.dock),
            ));
        }
        if let Some((x, y)) = d.reported_position_m
            && !(x.is_finite() && y.is_finite())
        {
            return Err(FieldError::new(
                "docking.reported_position_m",
                format!("a finite position (m), got ({x}, {y})"),
            ));
        }
        if !(d.settle_s.is_finite() && (0.0..=3600.0).contains(&d.settle_s)) {
            return Err(FieldError::new(
                "docking.settle_s",
                format!("a time in [0, 3600] s, got {}", d.settle_s),
            ));
        }
        for (field, latency) in [
            ("camera.detector_latency_s", self.camera.detector_latency_s),
            (
                "camera.thresholder_latency_s",
                self.camera.thresholder_latency_s,
            ),
        ] {
            if !(latency.is_finite() && (0.0..=5.0).contains(&latency)) {
                return Err(FieldError::new(
                    field,
                    format!("a latency in [0, 5] s, got {latency}"),
                ));
            }
        }
        Ok(())
    }

    /// The fleet, the scripted faults and the timeline's faults, each naming a vessel of
    /// `apads` and `amussels`.
    fn validate_fleet_and_faults(
        &self,
        apads: &[ApadSpec],
        amussels: &[AmusselSpec],
    ) -> Result<(), FieldError> {
        validate_fleet(apads, amussels, &self.faults)?;
        for (i, fault) in timeline::faults(&self.timeline) {
            // Located at the entry's `set: Fault(...)` rather than a `faults:` list.
            validate_fleet(apads, amussels, std::slice::from_ref(&fault)).map_err(|e| {
                let rest = e.path.strip_prefix("faults[0].kind").unwrap_or("");
                FieldError::new(format!("timeline[{i}].set{rest}"), e.expected)
            })?;
        }
        Ok(())
    }

    /// Every scripted fault: the `faults` list and the timeline's.
    pub fn all_faults(&self) -> Vec<FaultSpec> {
        let scripted = timeline::faults(&self.timeline).map(|(_, f)| f);
        self.faults.iter().cloned().chain(scripted).collect()
    }

    /// Every passive object with the path of its entry: `objects[i]`, then the timeline's
    /// debris (`timeline[i].set`).
    fn object_entries(&self) -> Vec<(String, &ObjectSpec)> {
        let listed = self
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| (format!("objects[{i}]"), o));
        let debris =
            timeline::debris(&self.timeline).map(|(i, o)| (format!("timeline[{i}].set"), o));
        listed.chain(debris).collect()
    }

    /// Every object's name is its own: no other object's, and no vessel's (`apad<id>`,
    /// `amussel<id>`), since the trajectory log names bodies by them.
    fn check_names(&self) -> Result<(), FieldError> {
        let vessels: Vec<String> = (self.apads.iter().map(|a| format!("apad{}", a.id)))
            .chain(self.amussels.iter().map(|m| format!("amussel{}", m.id)))
            .collect();
        let objects = self.object_entries();
        for (i, (entry, object)) in objects.iter().enumerate() {
            let name = &object.name;
            if let Some((other, _)) = objects[..i].iter().find(|(_, o)| &o.name == name) {
                return Err(FieldError::new(
                    format!("{entry}.name"),
                    format!("a name no other object uses, got \"{name}\", already {other}'s"),
                ));
            }
            if vessels.contains(name) {
                return Err(FieldError::new(
                    format!("{entry}.name"),
                    format!("a name no vessel's log uses (apad<id>, amussel<id>), got \"{name}\""),
                ));
            }
        }
        Ok(())
    }

    /// Every body starts where a body can be: aPads, aMussels and objects inside the
    /// world's area polygon; aMussel start and hover depths not below the seabed; objects'
    /// centres not below the seabed nor more than [`MAX_OBJECT_HEIGHT_M`] above still water.
    /// `bed_depth_m(x, y)` is the seabed's depth there (m, positive down), `None` when not
    /// known yet.
    fn check_placement(
        &self,
        bed_depth_m: impl Fn(f32, f32) -> Option<f32>,
    ) -> Result<(), FieldError> {
        let ([x0, y0], [x1, y1]) = self.world.area_bounds();
        let inside = |field: String, (x, y): (f32, f32)| {
            if self.world.contains(x, y) {
                Ok(())
            } else {
                Err(FieldError::new(
                    field,
                    format!(
                        "a position inside the world's area polygon (`world.area`, within \
                         x {x0}..{x1} m, y {y0}..{y1} m), got ({x}, {y})"
                    ),
                ))
            }
        };
        let above_bed =
            |field: String, (x, y): (f32, f32), depth: f32, what: &str| match bed_depth_m(x, y) {
                Some(bed) if depth > bed => Err(FieldError::new(
                    field,
                    format!(
                        "{what} at most the seabed's depth there, {bed} m below still water, got \
                     {depth} m below"
                    ),
                )),
                _ => Ok(()),
            };
        for (i, apad) in self.apads.iter().enumerate() {
            inside(format!("apads[{i}].position_m"), apad.position_m)?;
        }
        for (i, mussel) in self.amussels.iter().enumerate() {
            inside(format!("amussels[{i}].position_m"), mussel.position_m)?;
            if let Some(depth) = mussel.depth_m {
                above_bed(
                    format!("amussels[{i}].depth_m"),
                    mussel.position_m,
                    depth,
                    "a start depth",
                )?;
            }
            if let BuoyancyMode::Hover { depth_m } = mussel.mode {
                above_bed(
                    format!("amussels[{i}].mode"),
                    mussel.position_m,
                    depth_m,
                    "a hover depth",
                )?;
            }
        }
        for (entry, object) in self.object_entries() {
            let field = format!("{entry}.position_m");
            let (x, y, z) = object.position_m;
            inside(field.clone(), (x, y))?;
            if z > MAX_OBJECT_HEIGHT_M {
                return Err(FieldError::new(
                    field,
                    format!(
                        "a centre at most {MAX_OBJECT_HEIGHT_M} m above still water, got z = {z} m"
                    ),
                ));
            }
            above_bed(field, (x, y), -z, "a centre depth")?;
        }
        Ok(())
    }

    /// The docking camera's conditions: the scenario's, or drawn from its seed as the
    /// detector's training frames draw them (with an exposure time, so a turning hull
    /// blurs the frame).
    pub fn camera_environment(&self) -> Environment {
        self.camera.environment.unwrap_or_else(|| {
            let mut rng = RngStreams::new(self.seed).stream("camera.environment");
            Environment::random(&mut rng, self.world.waves.significant_height_m(), true)
        })
    }

    /// The clock of this scenario's logs: UTC from [`Scenario::start_utc`].
    pub fn log_clock(&self) -> LogClock {
        LogClock::new(self.start_utc)
    }

    /// Builds the world, its vessels and objects; `base_dir` resolves relative files.
    pub fn build(&self, base_dir: &Path, origin: &str) -> Result<Simulation, ScenarioError> {
        let params = WorldParams {
            dt_s: self.dt_s,
            seed: self.seed,
        };
        let world_error = |source| ScenarioError::World {
            file: origin.into(),
            source,
        };
        let mut world = World::new(&self.world, params, base_dir).map_err(|e| match e {
            // A field of the world section (or `dt_s`): located like `validate`'s errors.
            EngineError::Invalid(e) => {
                let e = if e.path == "dt_s" {
                    e
                } else {
                    e.within("world")
                };
                self.invalid(origin, e)
            }
            other => world_error(other),
        })?;
        // Against the seabed as built (a bathymetry grid's depth at each body), before any step.
        self.check_placement(|x, y| Some(world.seabed_depth_m(x, y)))
            .map_err(|e| self.invalid(origin, e))?;
        let fleet = Fleet::spawn(&mut world, &self.apads, &self.amussels, &self.all_faults())
            .map_err(|source| ScenarioError::Vessels {
                file: origin.into(),
                source,
            })?;
        let mut tracked: Vec<Tracked> = fleet
            .apads()
            .iter()
            .map(|a| Tracked {
                name: format!("apad{}", a.id()),
                handle: a.handle(),
            })
            .chain(fleet.amussels().iter().map(|m| Tracked {
                name: format!("amussel{}", m.id()),
                handle: m.handle(),
            }))
            .collect();
        let mut drawn = Vec::new();
        for object in &self.objects {
            let handle = object.spawn(&mut world).map_err(world_error)?;
            tracked.push(Tracked {
                name: object.name.clone(),
                handle,
            });
            let (kind, scale) = object.look();
            drawn.push((handle, kind, scale));
        }
        let mut sim = Simulation::new(
            world,
            fleet,
            tracked,
            self.camera_environment(),
            Timeline::new(&self.timeline, base_dir),
        );
        sim.drawn = drawn;
        if self.watch {
            sim.watch(self.invariants);
        }
        Ok(sim)
    }
}

/// Directory that relative paths inside the scenario at `path` are resolved against.
pub fn base_dir_of(path: &Path) -> PathBuf {
    path.parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// A mission's shore charger and when its aPads use it: an aPad whose own pack gauge reads
/// below `recharge_below` when an order ends goes to the charger with whatever it carries, plugs
/// in and holds there until the gauge reads `recharge_to`; then its planner gives the next
/// order. It goes first too when the next order's leg (to an aMussel, or home with one) and
/// the way on to the charger would leave less than `reserve`, at the drain its own gauge has
/// shown while moving ([`crate::mission::range`]); the order follows once it is charged.
/// The planner does not see this (the thesis' planners do not model the aPads' energy), so
/// the time it takes is the physical fidelities' own.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShoreCharger {
    /// The charger itself.
    pub charger: lagoon_vessels::battery::ChargerSpec,
    /// Go and charge below this state of charge (0..1).
    #[serde(default = "ShoreCharger::default_recharge_below")]
    pub recharge_below: f32,
    /// Charge up to this state of charge (0..1), above `recharge_below`.
    #[serde(default = "ShoreCharger::default_recharge_to")]
    pub recharge_to: f32,
    /// Least state of charge (0..1) an aPad plans to reach the charger with, below
    /// `recharge_to`. *assumed*: 0.05.
    #[serde(default = "ShoreCharger::default_reserve")]
    pub reserve: f32,
}

impl ShoreCharger {
    /// A charger moored at `position_m` (m, world east/north) used with the default rule.
    pub fn at(position_m: (f32, f32)) -> Self {
        Self {
            charger: lagoon_vessels::battery::ChargerSpec::at(position_m),
            recharge_below: Self::default_recharge_below(),
            recharge_to: Self::default_recharge_to(),
            reserve: Self::default_reserve(),
        }
    }

    fn default_recharge_below() -> f32 {
        0.3
    }

    fn default_recharge_to() -> f32 {
        0.95
    }

    fn default_reserve() -> f32 {
        0.05
    }

    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        self.charger.validate().map_err(|e| e.within("charger"))?;
        if !(self.recharge_below > 0.0 && self.recharge_below < 1.0) {
            return Err(FieldError::new(
                "recharge_below",
                format!("a state of charge in (0, 1), got {}", self.recharge_below),
            ));
        }
        if !(self.recharge_to > self.recharge_below && self.recharge_to <= 1.0) {
            return Err(FieldError::new(
                "recharge_to",
                format!(
                    "a state of charge in (recharge_below = {}, 1], got {}",
                    self.recharge_below, self.recharge_to
                ),
            ));
        }
        if !(self.reserve >= 0.0 && self.reserve < self.recharge_to) {
            return Err(FieldError::new(
                "reserve",
                format!(
                    "a state of charge in [0, recharge_to = {}), got {}",
                    self.recharge_to, self.reserve
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod shore_charger_tests {
    use super::ShoreCharger;

    #[test]
    fn a_reserve_outside_zero_to_the_charge_target_is_refused_by_name() {
        let with = |reserve: f32| ShoreCharger {
            reserve,
            ..ShoreCharger::at((0.0, 0.0))
        };
        assert_eq!(with(0.0).validate(), Ok(()));
        assert_eq!(with(0.9).validate(), Ok(()));
        for bad in [-0.01, 0.95, 1.0, f32::NAN] {
            let e = with(bad).validate().expect_err("refused");
            assert!(e.to_string().contains("reserve"), "{bad}: {e}");
        }
    }
}
