//! The `World`: rapier sets and pipeline, a fixed-step clock, and the water acting on
//! every registered body.
//!
//! Frames: world ENU (x east, y north, z up), still-water surface at z = 0; body frame
//! x forward, y left, z up. Time advances only through [`World::step`], by `dt_s`.
//!
//! Each step, for every hydro body (see [`HydroBody`]):
//! 1. the sea is sampled once at the body's centre of mass: elevation, slope, orbital
//!    velocity; the surface is taken as the tangent plane there;
//! 2. the hull mesh is cut by that plane: buoyancy `ρ g V` acts up at the centre of buoyancy;
//! 3. damping acts on the velocity relative to the water (current + orbital), wind drag on
//!    the emerged fraction, gravity at the centre of mass, plus the forces callers queued
//!    with [`World::apply_force_at_point`] (thrusters, ...);
//! 4. the sum is scaled per body axis by `m / (m + s A)` (added mass) and handed to rapier,
//!    which integrates it together with contacts and joints.
//!
//! A body with a boundary-element table ([`HydroBody::potential`], see
//! [`crate::potential_flow`]) instead carries its added mass in rapier, so that contacts and
//! joints meet it as the water's forces and the thrusters' do: the diagonal of its
//! infinite-frequency added mass `A∞` is rapier's per-axis translational added mass for
//! surge, sway and heave (a patch of rapier 0.36, `vendor/rapier3d/LAGOON.md`; per world
//! axis, refreshed each step from the body's attitude) and extra inertia for roll, pitch and
//! yaw; its non-contact forces are handed to rapier unscaled, and the couplings act as
//! `−A∞,ij ν̇_j` from the last step's acceleration. To step 3 it adds the radiation memory
//! and the wave excitation the tangent-plane clip lacks, both faded out with depth once the
//! hull is fully under water (`exp(−2 k d)`, `k` the deep-water wavenumber of the body's
//! heave natural frequency, `d` the depth of the top of its bounding sphere). Gravity acts on
//! the dry mass.
//!
//! A sleeping body stays asleep while the net non-contact force on it is negligible; a
//! sleeping body that is fully submerged and heavier than the water it displaces (resting
//! on the seabed) is not evaluated at all until a contact, a queued force or a ballast
//! change wakes it.

use lagoon_fields::FieldError;
use std::collections::HashMap;
use std::f32::consts::{FRAC_PI_2, PI, TAU};
use std::path::Path;
use std::sync::Arc;

use rapier3d::math::{Rotation, Vector};
use rapier3d::parry::utils::Array2;
use rapier3d::prelude::*;

use crate::conditions::{
    CurrentFade, Ramp, SeaFade, SunFade, Transitions, WindFade, WorldChange, validate_change,
};
use crate::config::{MAX_DEPTH_M, MIN_DEPTH_M, SeabedSpec, SunSpec, WorldConfig};
use crate::current::Current;
use crate::error::EngineError;
use crate::grid::Grid2;
use crate::hydrodynamics::{HydroCoefficients, WindExposure};
use crate::hydrostatics::{HullMesh, Plane};
use crate::potential_flow::{self, PotentialFlow, RadiationMemory};
use crate::rng::RngStreams;
use crate::waves::{GRAVITY_M_S2, Wavefield};
use crate::wind::Wind;

/// Friction coefficient of the seabed (silt and sand).
const SEABED_FRICTION: f32 = 0.8;
/// How far the flat seabed extends beyond the scenario's area (m).
const SEABED_MARGIN_M: f32 = 100.0;
/// Half thickness of the flat seabed slab (m).
const SEABED_SLAB_HALF_M: f32 = 5.0;
/// Largest side of one tile of the flat seabed (m). One cuboid hundreds of metres wide
/// against an aMussel's 0.1 m cylinders loses the contact: a 6-hour stress run measured a
/// manifold point 497 m off and a 459 m "overlap" (parry's GJK across a 1 : 5000 size ratio).
const SEABED_TILE_M: f32 = 20.0;

/// A sleeping body wakes when the non-contact force on it exceeds this fraction of its weight.
const WAKE_FORCE_FRACTION: f32 = 1e-3;
/// Sleep thresholds of hydro bodies: marine motion is slow, rapier's game defaults
/// (0.05 m/s, 0.5 rad/s after 0.5 s) would freeze drifting and rolling bodies.
const SLEEP_LINEAR_M_S: f32 = 2e-3;
const SLEEP_ANGULAR_RAD_S: f32 = 5e-3;
const SLEEP_AFTER_S: f32 = 2.0;

/// Step size and seed of a world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldParams {
    /// Fixed physics step (s); must be in (0, 0.1].
    pub dt_s: f32,
    /// Seed of every random stream.
    pub seed: u64,
}

impl Default for WorldParams {
    fn default() -> Self {
        Self {
            dt_s: 0.01,
            seed: 0,
        }
    }
}

/// What makes a rigid body feel the water.
#[derive(Clone, Debug, PartialEq)]
pub struct HydroBody {
    /// Closed hull mesh (body frame) whose submerged part gives buoyancy.
    pub hull: HullMesh,
    /// Damping and added mass (body frame, fully submerged).
    pub coefficients: HydroCoefficients,
    /// Emerged areas exposed to the wind.
    pub wind: WindExposure,
    /// Linear potential flow from a boundary-element table: added mass, radiation memory
    /// and wave excitation. With it, `coefficients` hold only viscous damping (their added
    /// mass must be zero).
    pub potential: Option<Arc<PotentialFlow>>,
}

/// A variable displaced volume inside a hull (a buoyancy engine's piston), body frame.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Ballast {
    /// Extra displaced volume (m³), may be negative.
    pub volume_m3: f32,
    /// Where it acts, body frame (m); it counts while this point is under water.
    pub point_body: Vector,
}

/// What the water did to a body in the last step.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct HydroState {
    /// Submerged volume including ballast (m³).
    pub submerged_volume_m3: f32,
    /// Submerged fraction of the hull volume, 0..1.
    pub submerged_fraction: f32,
    /// Centre of buoyancy, world frame (m).
    pub centre_of_buoyancy: Vector,
    /// Sea surface elevation above the body's centre of mass (m).
    pub surface_elevation_m: f32,
    /// Water velocity at the centre of mass: current, the body's eddy and orbital (m/s,
    /// world).
    pub water_velocity_m_s: Vector,
    /// Net non-contact force handed to rapier (N, world), after the added-mass scaling of a
    /// body without a potential-flow table.
    pub applied_force_n: Vector,
    /// Net non-contact torque about the centre of mass (N·m, world), scaled likewise.
    pub applied_torque_n_m: Vector,
}

#[derive(Clone, Debug)]
struct HydroEntry {
    handle: RigidBodyHandle,
    body: HydroBody,
    ballast: Ballast,
    queued_force: Vector,
    queued_torque: Vector,
    /// The body's own share of the water's horizontal velocity (m/s, world east/north), on
    /// top of the current and the waves' orbital velocity: eddies too small for the
    /// current field ([`World::set_eddy`]).
    eddy_m_s: [f32; 2],
    state: HydroState,
    /// Mass of the colliders (kg): what gravity pulls on.
    dry_mass_kg: f32,
    potential: Option<PotentialState>,
}

impl HydroEntry {
    /// Fully under water and pressed down (by more than 1 % of its weight) after the last
    /// step: resting on the bed.
    fn resting_on_bed(&self) -> bool {
        self.state.submerged_fraction >= 1.0
            && self.state.applied_force_n.z < -0.01 * self.dry_mass_kg * GRAVITY_M_S2
    }
}

/// What a body with a potential-flow table carries from step to step.
#[derive(Clone, Debug)]
struct PotentialState {
    memory: RadiationMemory,
    /// `(ω, k)` bit patterns of the components `remainders` were made for.
    key: Vec<(u32, u32)>,
    remainders: Vec<Vec<[(f32, f32); 6]>>,
    /// `remainders` at the headings of the body yawed by `heading_yaw_rad`.
    at_heading: Vec<[(f32, f32); 6]>,
    heading_yaw_rad: f32,
    /// Body-frame velocity at the last step (m/s, rad/s), for `ν̇`.
    last_nu: Option<[f64; 6]>,
    /// Added mass: the off-diagonal couplings of `A∞`.
    couplings: [[f64; 6]; 6],
    /// The diagonal of `A∞` for surge, sway, heave (kg, body frame), carried by rapier per
    /// world axis ([`translational_added_mass`]).
    translational_added_mass_kg: [f32; 3],
    /// Deep-water wavenumber of the heave natural frequency (rad/m), for the depth fade.
    fade_wavenumber_rad_m: f32,
}

/// Where the seabed is.
#[derive(Clone, Debug)]
enum Seabed {
    Flat(f32),
    Grid(Grid2),
}

impl Seabed {
    fn depth_m(&self, x: f32, y: f32) -> f32 {
        match self {
            Seabed::Flat(d) => *d,
            Seabed::Grid(g) => g.sample(0, x, y),
        }
    }
}

/// Refuses a bathymetry grid with any node outside [`MIN_DEPTH_M`, `MAX_DEPTH_M`] (m) below still
/// water: the engine models no shoreline (no wetting and drying; the waves see one depth,
/// the grid's mean), so a node at or above the surface would leave bodies resting in air.
fn check_bathymetry(grid: &Grid2, file: &str) -> Result<(), EngineError> {
    let [nx, ny] = grid.size;
    for iy in 0..ny {
        for ix in 0..nx {
            let depth = grid.node(ix, iy)[0];
            if !(depth.is_finite() && (MIN_DEPTH_M..=MAX_DEPTH_M).contains(&depth)) {
                let x = grid.origin_m[0] + ix as f32 * grid.spacing_m[0];
                let y = grid.origin_m[1] + iy as f32 * grid.spacing_m[1];
                return Err(EngineError::Invalid(FieldError::new(
                    "seabed.file",
                    format!(
                        "a bathymetry grid every node of which is {MIN_DEPTH_M}..{MAX_DEPTH_M} m \
                         below still water (no shoreline is modelled), got depth_m {depth} at \
                         ({x}, {y}) in {file}"
                    ),
                )));
            }
        }
    }
    Ok(())
}

/// The simulated water world.
pub struct World {
    physics: PhysicsWorld,
    config: WorldConfig,
    wavefield: Wavefield,
    current: Current,
    wind: Wind,
    sun: SunSpec,
    /// Changes of the conditions in progress, and how many were started (each new sea
    /// draws its components from its own stream).
    transitions: Transitions,
    changes: u32,
    seabed: Seabed,
    seabed_collider: ColliderHandle,
    streams: RngStreams,
    hydro: Vec<HydroEntry>,
    hydro_index: HashMap<RigidBodyHandle, usize>,
    dt_s: f32,
    /// The step in whole nanoseconds: the clock counts these, so that simulated time never
    /// drifts (`dt_s` is an f32: 0.01 s is 9 999 999.776 ns).
    dt_ns: u64,
    steps: u64,
    scratch: Vec<f32>,
    /// Per-component wave phases at one body, reused between bodies.
    phases: Vec<(f32, f32)>,
}

impl World {
    /// Builds the world of `config` (validated here); relative file paths in it are resolved
    /// against `base_dir`.
    pub fn new(
        config: &WorldConfig,
        params: WorldParams,
        base_dir: &Path,
    ) -> Result<Self, EngineError> {
        config.validate()?;
        if !(params.dt_s.is_finite() && params.dt_s > 0.0 && params.dt_s <= 0.1) {
            return Err(EngineError::Invalid(FieldError::new(
                "dt_s",
                format!("a time step in (0, 0.1] s, got {}", params.dt_s),
            )));
        }
        config
            .waves
            .check_time_step(params.dt_s)
            .map_err(|expected| EngineError::Invalid(FieldError::new("dt_s", expected)))?;
        let streams = RngStreams::new(params.seed);
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -GRAVITY_M_S2);
        physics.integration_parameters.dt = params.dt_s;
        let (seabed, collider) = match &config.seabed {
            SeabedSpec::Flat { depth_m } => (
                Seabed::Flat(*depth_m),
                flat_seabed_collider(config, *depth_m),
            ),
            SeabedSpec::Bathymetry { file } => {
                let grid = Grid2::from_csv(&base_dir.join(file), &["depth_m"])?;
                check_bathymetry(&grid, file)?;
                let collider = bathymetry_collider(&grid);
                (Seabed::Grid(grid), collider)
            }
        };
        let seabed_collider = physics.colliders.insert(collider);
        let mean_depth = match &seabed {
            Seabed::Flat(d) => *d,
            Seabed::Grid(g) => g.mean(0).max(0.2),
        };
        let wavefield =
            Wavefield::from_spec(&config.waves, mean_depth, &mut streams.stream("waves"));
        let current = Current::from_spec(&config.current, base_dir)?;
        let wind = Wind::new(config.wind, streams.stream("wind"));
        Ok(Self {
            physics,
            config: config.clone(),
            wavefield,
            current,
            wind,
            sun: config.sun,
            transitions: Transitions::default(),
            changes: 0,
            seabed,
            seabed_collider,
            streams,
            hydro: Vec::new(),
            hydro_index: HashMap::new(),
            dt_s: params.dt_s,
            dt_ns: (f64::from(params.dt_s) * 1e9).round() as u64,
            steps: 0,
            scratch: Vec::new(),
            phases: Vec::new(),
        })
    }

    /// Adds a rigid body with its colliders; with `hydro` it floats, is damped and feels
    /// current and wind (rapier's own gravity is then switched off for it and applied here).
    pub fn add_body(
        &mut self,
        body: RigidBodyBuilder,
        colliders: Vec<ColliderBuilder>,
        hydro: Option<HydroBody>,
    ) -> Result<RigidBodyHandle, EngineError> {
        if let Some(h) = &hydro {
            h.coefficients
                .validate()
                .map_err(|expected| EngineError::Invalid(FieldError::new("hydro", expected)))?;
            if h.potential.is_some() && h.coefficients.added_mass.iter().any(|&a| a != 0.0) {
                return Err(EngineError::Invalid(FieldError::new(
                    "hydro.coefficients.added_mass",
                    "zero added mass where a potential-flow table gives it, got ".to_string()
                        + &format!("{:?}", h.coefficients.added_mass),
                )));
            }
        }
        let body = if hydro.is_some() {
            body.gravity_scale(0.0)
        } else {
            body
        };
        let handle = self.physics.bodies.insert(body);
        for collider in colliders {
            self.physics
                .colliders
                .insert_with_parent(collider, handle, &mut self.physics.bodies);
        }
        let mass = self.physics.bodies[handle].mass();
        if !(mass.is_finite() && mass > 0.0) && hydro.is_some() {
            return Err(EngineError::Invalid(FieldError::new(
                "body",
                format!("a positive, finite mass from the colliders' densities, got {mass} kg"),
            )));
        }
        if let Some(body) = hydro {
            let activation = self.physics.bodies[handle].activation_mut();
            activation.normalized_linear_threshold = SLEEP_LINEAR_M_S;
            activation.angular_threshold = SLEEP_ANGULAR_RAD_S;
            activation.time_until_sleep = SLEEP_AFTER_S;
            let potential = body
                .potential
                .as_deref()
                .map(|flow| self.carry_added_mass(handle, flow));
            self.hydro_index.insert(handle, self.hydro.len());
            self.hydro.push(HydroEntry {
                handle,
                body,
                ballast: Ballast::default(),
                queued_force: Vector::ZERO,
                queued_torque: Vector::ZERO,
                eddy_m_s: [0.0; 2],
                state: HydroState::default(),
                dry_mass_kg: mass,
                potential,
            });
        }
        Ok(handle)
    }

    /// Gives `handle` the diagonal of `flow`'s `A∞`: surge, sway and heave as rapier's
    /// per-axis translational added mass (the vendored patch, `vendor/rapier3d/LAGOON.md`),
    /// roll, pitch and yaw as extra inertia about its centre of mass; and returns the rest of
    /// what the step needs. Every force then meets it: the water's, the thrusters', contacts
    /// and joints.
    fn carry_added_mass(
        &mut self,
        handle: RigidBodyHandle,
        flow: &PotentialFlow,
    ) -> PotentialState {
        let a = flow.added_mass_inf();
        let rb = &mut self.physics.bodies[handle];
        let m = f64::from(rb.mass());
        let com = rb.mass_properties().local_mprops.local_com;
        let extra = MassProperties::new(
            com,
            0.0,
            Vector::new(a[3][3] as f32, a[4][4] as f32, a[5][5] as f32),
        );
        rb.set_additional_mass_properties(extra, true);
        rb.recompute_mass_properties_from_colliders(&self.physics.colliders);
        let diagonal = [a[0][0] as f32, a[1][1] as f32, a[2][2] as f32];
        rb.set_translational_added_mass(
            translational_added_mass(diagonal, rb.position().rotation),
            true,
        );
        let mut couplings = a;
        for (i, row) in couplings.iter_mut().enumerate() {
            row[i] = 0.0;
        }
        let omega_n = (flow.stiffness()[2][2] / (m + a[2][2])).sqrt();
        PotentialState {
            memory: flow.memory(f64::from(self.dt_s)),
            key: Vec::new(),
            remainders: Vec::new(),
            at_heading: Vec::new(),
            heading_yaw_rad: f32::NAN,
            last_nu: None,
            couplings,
            translational_added_mass_kg: diagonal,
            fade_wavenumber_rad_m: (omega_n * omega_n / f64::from(GRAVITY_M_S2)) as f32,
        }
    }

    /// Queues a force (N, world) at a world point for the next step only. The body must be
    /// a hydro body, so that the force meets its added mass like the water's.
    pub fn apply_force_at_point(
        &mut self,
        handle: RigidBodyHandle,
        force_n: Vector,
        point: Vector,
    ) -> Result<(), EngineError> {
        let i = *self.hydro_index.get(&handle).ok_or(EngineError::NotHydro)?;
        if !(force_n.is_finite() && point.is_finite()) {
            return Err(EngineError::NonFinite("applied force"));
        }
        let com = self.physics.bodies[handle].center_of_mass();
        let entry = &mut self.hydro[i];
        entry.queued_force += force_n;
        entry.queued_torque += (point - com).cross(force_n);
        self.physics.bodies[handle].wake_up(true);
        Ok(())
    }

    /// Sets a body's variable displaced volume (buoyancy engine) and wakes it.
    pub fn set_ballast(
        &mut self,
        handle: RigidBodyHandle,
        ballast: Ballast,
    ) -> Result<(), EngineError> {
        let i = *self.hydro_index.get(&handle).ok_or(EngineError::NotHydro)?;
        if !(ballast.volume_m3.is_finite() && ballast.point_body.is_finite()) {
            return Err(EngineError::NonFinite("ballast"));
        }
        if self.hydro[i].ballast != ballast {
            self.hydro[i].ballast = ballast;
            self.physics.bodies[handle].wake_up(true);
        }
        Ok(())
    }

    /// Sets the eddy `handle` feels (m/s, world east/north): its own share of the water's
    /// velocity on top of the current, until set again. A change wakes the body unless it
    /// rests on the bed (where friction holds it against so small a flow).
    pub fn set_eddy(
        &mut self,
        handle: RigidBodyHandle,
        eddy_m_s: [f32; 2],
    ) -> Result<(), EngineError> {
        let i = *self.hydro_index.get(&handle).ok_or(EngineError::NotHydro)?;
        if !eddy_m_s.iter().all(|v| v.is_finite()) {
            return Err(EngineError::NonFinite("eddy"));
        }
        let entry = &mut self.hydro[i];
        if entry.eddy_m_s != eddy_m_s {
            entry.eddy_m_s = eddy_m_s;
            if !entry.resting_on_bed() {
                self.physics.bodies[handle].wake_up(true);
            }
        }
        Ok(())
    }

    /// Starts changing the conditions now (see [`crate::conditions`]): to `change` over
    /// `ramp_s` (0: at once). A change of a kind already in progress starts from where that
    /// one has got to. Grid files of a current are resolved against `base_dir`.
    pub fn change(
        &mut self,
        change: &WorldChange,
        ramp_s: f64,
        base_dir: &Path,
    ) -> Result<(), EngineError> {
        validate_change(change)?;
        if !(ramp_s.is_finite() && ramp_s >= 0.0) {
            return Err(FieldError::new("ramp_s", format!("a ramp of ≥ 0 s, got {ramp_s}")).into());
        }
        let ramp = Ramp {
            start_s: self.time_s(),
            duration_s: ramp_s,
        };
        self.changes += 1;
        match change {
            WorldChange::Sea(spec) => {
                spec.check_time_step(self.dt_s)
                    .map_err(|expected| FieldError::new("Sea", expected))?;
                let mut rng = self
                    .streams
                    .stream(&format!("waves.change{}", self.changes));
                let to = Wavefield::from_spec(spec, self.wavefield.water_depth_m(), &mut rng);
                self.transitions.sea = Some(SeaFade {
                    from: self.wavefield.components().to_vec(),
                    to: to.components().to_vec(),
                    ramp,
                });
            }
            WorldChange::Wind(spec) => {
                let from = self.wind.spec();
                self.transitions.wind = Some(WindFade {
                    from,
                    to: *spec,
                    ramp,
                });
            }
            WorldChange::Current(spec) => {
                let to = Current::from_spec(spec, base_dir)?;
                let from = std::mem::replace(&mut self.current, to);
                let from = match self.transitions.current.take() {
                    // Mid-ramp: start from the blend as it stands, frozen into the old field
                    // weighted by how far it had got.
                    Some(fade) => {
                        Current::blend(fade.from, from, fade.ramp.fraction(self.time_s()))
                    }
                    None => from,
                };
                self.transitions.current = Some(CurrentFade { from, ramp });
            }
            WorldChange::Sun(sun) => {
                self.transitions.sun = Some(SunFade {
                    from: self.sun,
                    to: *sun,
                    ramp,
                });
            }
        }
        self.advance_transitions();
        Ok(())
    }

    /// Moves every change in progress to the present time; ended ones are dropped.
    fn advance_transitions(&mut self) {
        let t = self.time_s();
        let transitions = &mut self.transitions;
        if let Some(fade) = &transitions.sea {
            self.wavefield = fade.field(fade.ramp.fraction(t), self.wavefield.water_depth_m());
            if fade.ramp.ended(t) {
                transitions.sea = None;
            }
        }
        if let Some(fade) = &transitions.wind {
            self.wind.set_spec(fade.spec(fade.ramp.fraction(t)));
            if fade.ramp.ended(t) {
                transitions.wind = None;
            }
        }
        if let Some(fade) = &transitions.sun {
            self.sun = fade.spec(fade.ramp.fraction(t));
            if fade.ramp.ended(t) {
                transitions.sun = None;
            }
        }
        if transitions
            .current
            .as_ref()
            .is_some_and(|f| f.ramp.ended(t))
        {
            transitions.current = None;
        }
    }

    /// Advances the world by one fixed step.
    pub fn step(&mut self) {
        self.wind.advance(self.dt_s);
        let time_s = self.time_s();
        let clock = self.wavefield.at_time(time_s);
        let rho = self.config.water_density_kg_m3;
        let air = self.wind.velocity_m_s();
        let air_density = self.wind.air_density_kg_m3();
        for entry in &mut self.hydro {
            let rb = &mut self.physics.bodies[entry.handle];
            let queued = entry.queued_force != Vector::ZERO || entry.queued_torque != Vector::ZERO;
            let sleeping = rb.is_sleeping() && !queued;
            let mass = entry.dry_mass_kg;
            if sleeping && entry.resting_on_bed() {
                continue;
            }
            let pose = *rb.position();
            let com = rb.center_of_mass();
            let sample = clock.sample(com.x, com.y, com.z);
            let [nx, ny, nz] = sample.normal();
            let plane_world = Plane {
                point: Vector::new(com.x, com.y, sample.elevation_m),
                normal: Vector::new(nx, ny, nz),
            };
            let plane = Plane {
                point: pose.inverse_transform_point(plane_world.point),
                normal: pose.inverse_transform_vector(plane_world.normal),
            };
            let mut sub = entry.body.hull.submerged(&plane, &mut self.scratch);
            let hull_volume = entry.body.hull.volume_m3();
            let s = (sub.volume_m3 / hull_volume).clamp(0.0, 1.0);
            let ballast = entry.ballast;
            if ballast.volume_m3 != 0.0 && plane.height(ballast.point_body) < 0.0 {
                let total = sub.volume_m3 + ballast.volume_m3;
                if total > 0.0 {
                    sub.centre_body = (sub.centre_body * sub.volume_m3
                        + ballast.point_body * ballast.volume_m3)
                        / total;
                }
                sub.volume_m3 = total.max(0.0);
            }
            let cob = pose.transform_point(sub.centre_body);
            let [cu, cv] = current_velocity(
                &self.current,
                &self.transitions,
                [com.x, com.y, com.z],
                time_s,
            );
            let [eu, ev] = entry.eddy_m_s;
            let (cu, cv) = (cu + eu, cv + ev);
            let [ou, ov, ow] = sample.orbital_velocity_m_s;
            let water = Vector::new(cu + ou, cv + ov, ow);

            let buoyancy = Vector::Z * (rho * GRAVITY_M_S2 * sub.volume_m3);
            let mut force = buoyancy - Vector::Z * (mass * GRAVITY_M_S2) + entry.queued_force;
            let mut torque = (cob - com).cross(buoyancy) + entry.queued_torque;

            let lin_b = pose.inverse_transform_vector(rb.linvel() - water);
            let ang_b = pose.inverse_transform_vector(rb.angvel());
            let damping = entry
                .body
                .coefficients
                .damping([lin_b.x, lin_b.y, lin_b.z, ang_b.x, ang_b.y, ang_b.z], s);
            force += pose.transform_vector(Vector::new(damping[0], damping[1], damping[2]));
            torque += pose.transform_vector(Vector::new(damping[3], damping[4], damping[5]));

            let v = rb.linvel();
            let air_b = pose.inverse_transform_vector(Vector::new(air[0] - v.x, air[1] - v.y, 0.0));
            let [wx, wy] = entry
                .body
                .wind
                .force([air_b.x, air_b.y], 1.0 - s, air_density);
            force += pose.transform_vector(Vector::new(wx, wy, 0.0));

            let (force, torque) = match (&mut entry.potential, &entry.body.potential) {
                (Some(state), Some(flow)) => {
                    let top_depth = -plane.height(pose.inverse_transform_point(com))
                        - entry.body.hull.bounding_radius_m();
                    let fade = if s <= 0.0 {
                        0.0
                    } else if s < 1.0 {
                        1.0
                    } else {
                        (-2.0 * state.fade_wavenumber_rad_m * top_depth.max(0.0)).exp()
                    };
                    if fade >= NEGLIGIBLE_FADE {
                        clock.phases_at(com.x, com.y, &mut self.phases);
                    }
                    let wave = Waves {
                        components: self.wavefield.components(),
                        phases: &self.phases,
                        dt_s: self.dt_s,
                    };
                    let nu = pose.inverse_transform_vector(rb.linvel() - Vector::new(cu, cv, 0.0));
                    let (f_b, t_b) = state.wrench(flow, &wave, &pose, [nu, ang_b], fade);
                    rb.set_translational_added_mass(
                        translational_added_mass(state.translational_added_mass_kg, pose.rotation),
                        false,
                    );
                    (
                        force + pose.transform_vector(f_b),
                        torque + pose.transform_vector(t_b),
                    )
                }
                _ => scale_by_added_mass(rb, &entry.body.coefficients, s, force, torque),
            };
            entry.queued_force = Vector::ZERO;
            entry.queued_torque = Vector::ZERO;
            if !(force.is_finite() && torque.is_finite()) {
                // Never feed a NaN into rapier; the body keeps last step's state.
                continue;
            }
            if sleeping {
                let reach = entry.body.hull.bounding_radius_m().max(0.01);
                let weight = mass * GRAVITY_M_S2;
                if force.length() <= WAKE_FORCE_FRACTION * weight
                    && torque.length() <= WAKE_FORCE_FRACTION * weight * reach
                {
                    continue;
                }
                rb.wake_up(true);
            }
            rb.reset_forces(false);
            rb.reset_torques(false);
            rb.add_force(force, false);
            rb.add_torque(torque, false);
            entry.state = HydroState {
                submerged_volume_m3: sub.volume_m3,
                submerged_fraction: s,
                centre_of_buoyancy: cob,
                surface_elevation_m: sample.elevation_m,
                water_velocity_m_s: water,
                applied_force_n: force,
                applied_torque_n_m: torque,
            };
        }
        self.physics.step();
        self.steps += 1;
        // Between steps the conditions are those of the world's time.
        self.advance_transitions();
    }

    /// Simulated time since the start (s): [`World::time_ns`] in seconds, exact to the
    /// nanosecond for runs up to 104 days (2^53 ns).
    pub fn time_s(&self) -> f64 {
        self.time_ns() as f64 / 1e9
    }

    /// Simulated time since the start (ns): steps × the step rounded to whole nanoseconds,
    /// so that 2420 steps of 0.01 s are 24.2 s exactly (rapier itself integrates the f32
    /// step).
    pub fn time_ns(&self) -> u64 {
        self.steps * self.dt_ns
    }

    /// The fixed step (s).
    pub fn dt_s(&self) -> f32 {
        self.dt_s
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The rapier state (bodies, colliders, joints, pipeline).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.physics
    }

    /// Mutable rapier state, for joints, kinematic bodies and sensors.
    pub fn physics_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.physics
    }

    /// The world configuration this world was built from. The conditions now, changes
    /// included, are [`World::wavefield`], [`World::wind_velocity_m_s`],
    /// [`World::current_velocity_m_s`] and [`World::sun`].
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// The one wavefield (for the renderer and logs).
    pub fn wavefield(&self) -> &Wavefield {
        &self.wavefield
    }

    /// Horizontal water velocity of the current now (m/s, world east/north) at `(x, y)` and
    /// depth `z` (m, ≤ 0), a change in progress included.
    pub fn current_velocity_m_s(&self, x: f32, y: f32, z: f32) -> [f32; 2] {
        current_velocity(&self.current, &self.transitions, [x, y, z], self.time_s())
    }

    /// Where the sun is now, a change in progress included (the configuration's sun at the
    /// start).
    pub fn sun(&self) -> SunSpec {
        self.sun
    }

    /// Air velocity now (m/s, world east/north).
    pub fn wind_velocity_m_s(&self) -> [f32; 2] {
        self.wind.velocity_m_s()
    }

    /// Seabed depth below the still-water surface at `(x, y)` (m, positive).
    pub fn seabed_depth_m(&self, x: f32, y: f32) -> f32 {
        self.seabed.depth_m(x, y)
    }

    /// The seabed's collider.
    pub fn seabed_collider(&self) -> ColliderHandle {
        self.seabed_collider
    }

    /// The random streams of this world's seed, for components built on top of it.
    pub fn streams(&self) -> RngStreams {
        self.streams
    }

    /// What the water did to `handle` in the last step (`None` for non-hydro bodies).
    pub fn hydro_state(&self, handle: RigidBodyHandle) -> Option<&HydroState> {
        self.hydro_index.get(&handle).map(|&i| &self.hydro[i].state)
    }

    /// The hydro description of `handle`.
    pub fn hydro_body(&self, handle: RigidBodyHandle) -> Option<&HydroBody> {
        self.hydro_index.get(&handle).map(|&i| &self.hydro[i].body)
    }

    /// Handles of all hydro bodies, in registration order.
    pub fn hydro_handles(&self) -> impl Iterator<Item = RigidBodyHandle> + '_ {
        self.hydro.iter().map(|e| e.handle)
    }
}

/// The sea as one step sees it at a body, and the step.
struct Waves<'a> {
    components: &'a [crate::waves::WaveComponent],
    /// `(cos θ, sin θ)` per component at the body's centre of mass now (not filled when
    /// the body's depth fade is negligible).
    phases: &'a [(f32, f32)],
    dt_s: f32,
}

/// How far a body may yaw before its excitation is interpolated to its heading again (rad):
/// the tables are 45° apart.
const HEADING_REFRESH_RAD: f32 = 0.01;
/// Below this depth fade the excitation is not evaluated.
const NEGLIGIBLE_FADE: f32 = 1e-4;

impl PotentialState {
    /// The potential-flow wrench of this step (body frame, N and N·m): radiation memory,
    /// added-mass couplings and the excitation remainder, the first and last times `fade`.
    /// `[lin, ang]` is the body-frame velocity relative to the current.
    fn wrench(
        &mut self,
        flow: &PotentialFlow,
        wave: &Waves,
        pose: &Pose,
        [lin, ang]: [Vector; 2],
        fade: f32,
    ) -> (Vector, Vector) {
        let nu = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z].map(f64::from);
        let memory = self.memory.step(nu);
        let accel = self.last_nu.map_or([0.0; 6], |last| {
            std::array::from_fn(|i| (nu[i] - last[i]) / f64::from(wave.dt_s))
        });
        self.last_nu = Some(nu);
        let bits = |c: &crate::waves::WaveComponent| {
            (c.omega_rad_s.to_bits(), c.wavenumber_rad_m.to_bits())
        };
        let same_sea = self.key.len() == wave.components.len()
            && self
                .key
                .iter()
                .zip(wave.components)
                .all(|(k, c)| *k == bits(c));
        if !same_sea {
            self.remainders = flow.remainders(wave.components);
            self.key = wave.components.iter().map(bits).collect();
            self.heading_yaw_rad = f32::NAN;
        }
        let x_axis = pose.rotation * Vector::X;
        let yaw = x_axis.y.atan2(x_axis.x);
        let excitation = if fade < NEGLIGIBLE_FADE {
            [0.0; 6]
        } else {
            let turned = (yaw - self.heading_yaw_rad + PI).rem_euclid(TAU) - PI;
            // NaN (no table for this sea yet) refreshes too.
            if turned.is_nan() || turned.abs() >= HEADING_REFRESH_RAD {
                let (components, remainders) = (wave.components, &self.remainders);
                potential_flow::at_heading(components, remainders, yaw, &mut self.at_heading);
                self.heading_yaw_rad = yaw;
            }
            potential_flow::excitation(wave.components, &self.at_heading, wave.phases)
        };
        let w: [f32; 6] = std::array::from_fn(|i| {
            let coupling: f64 = (0..6).map(|j| self.couplings[i][j] * accel[j]).sum();
            fade * (memory[i] as f32 + excitation[i]) - coupling as f32
        });
        (Vector::new(w[0], w[1], w[2]), Vector::new(w[3], w[4], w[5]))
    }
}

/// The current's velocity at `p` and `t_s`, blended with the one it is changing from.
fn current_velocity(
    current: &Current,
    transitions: &Transitions,
    [x, y, z]: [f32; 3],
    t_s: f64,
) -> [f32; 2] {
    let to = current.velocity_m_s(x, y, z, t_s);
    match &transitions.current {
        Some(fade) => {
            let alpha = fade.ramp.fraction(t_s);
            let from = fade.from.velocity_m_s(x, y, z, t_s);
            [
                from[0] + (to[0] - from[0]) * alpha,
                from[1] + (to[1] - from[1]) * alpha,
            ]
        }
        None => to,
    }
}

/// The world-axis diagonal of `R diag(d) Rᵀ` (kg): a body-frame translational added mass
/// `d` (surge, sway, heave) as rapier carries it, per world axis. Exact for a body with
/// `d₁ = d₂` that floats level; roll and pitch mix heave's into x and y by sin² of the tilt,
/// and the dropped off-diagonal terms are of the same order.
fn translational_added_mass(d: [f32; 3], rotation: Rotation) -> Vector {
    [Vector::X, Vector::Y, Vector::Z]
        .into_iter()
        .zip(d)
        .map(|(axis, d)| {
            let c = rotation * axis;
            c * c * d
        })
        .fold(Vector::ZERO, |sum, v| sum + v)
}

/// Scales a body-frame wrench by `m / (m + s A)` per axis (and `I / (I + s A_rot)`),
/// assuming the body's principal axes are its body axes.
fn scale_by_added_mass(
    rb: &RigidBody,
    coefficients: &HydroCoefficients,
    s: f32,
    force: Vector,
    torque: Vector,
) -> (Vector, Vector) {
    let a = coefficients.added_mass;
    if s == 0.0 || a.iter().all(|&x| x == 0.0) {
        return (force, torque);
    }
    let rotation: Rotation = *rb.rotation();
    let m = rb.mass();
    let inertia = rb.mass_properties().local_mprops.principal_inertia();
    let f_b = rotation.inverse() * force;
    let t_b = rotation.inverse() * torque;
    let f_scaled = Vector::new(
        f_b.x * m / (m + s * a[0]),
        f_b.y * m / (m + s * a[1]),
        f_b.z * m / (m + s * a[2]),
    );
    let t_scaled = Vector::new(
        t_b.x * inertia.x / (inertia.x + s * a[3]),
        t_b.y * inertia.y / (inertia.y + s * a[4]),
        t_b.z * inertia.z / (inertia.z + s * a[5]),
    );
    (rotation * f_scaled, rotation * t_scaled)
}

/// A heightfield collider of the seabed grid. Rapier's heightfield is y-up on a unit
/// square centred at its origin (rows along local z, columns along local x); it is
/// rotated +90° about x so that local y is world z and local z is world −y.
/// The flat bed `depth_m` below still water under the area and [`SEABED_MARGIN_M`] around
/// it: a slab [`SEABED_SLAB_HALF_M`] × 2 thick of square tiles at most [`SEABED_TILE_M`]
/// wide, one compound collider (one contact pair per body). Not a half-space: its infinite
/// bounding box would put every floating body into the narrow phase against the bed each
/// step.
fn flat_seabed_collider(config: &WorldConfig, depth_m: f32) -> Collider {
    let (lo, hi) = config.area_bounds();
    let (x0, y0) = (lo[0] - SEABED_MARGIN_M, lo[1] - SEABED_MARGIN_M);
    let size = [
        hi[0] - lo[0] + 2.0 * SEABED_MARGIN_M,
        hi[1] - lo[1] + 2.0 * SEABED_MARGIN_M,
    ];
    let n = size.map(|s| (s / SEABED_TILE_M).ceil().max(1.0) as usize);
    let tile = [size[0] / n[0] as f32, size[1] / n[1] as f32];
    let shape = SharedShape::cuboid(tile[0] / 2.0, tile[1] / 2.0, SEABED_SLAB_HALF_M);
    let tiles = (0..n[0])
        .flat_map(|i| (0..n[1]).map(move |j| (i, j)))
        .map(|(i, j)| {
            let centre = Vector::new(
                x0 + (i as f32 + 0.5) * tile[0],
                y0 + (j as f32 + 0.5) * tile[1],
                -depth_m - SEABED_SLAB_HALF_M,
            );
            (Pose::from_translation(centre), shape.clone())
        })
        .collect();
    ColliderBuilder::compound(tiles)
        .friction(SEABED_FRICTION)
        .build()
}

fn bathymetry_collider(grid: &Grid2) -> Collider {
    let [nx, ny] = grid.size;
    let mut heights = Vec::with_capacity(nx * ny);
    // Column-major: column j (world x index), row i (local z → world y index ny-1-i).
    for ix in 0..nx {
        for i in 0..ny {
            heights.push(-grid.node(ix, ny - 1 - i)[0]);
        }
    }
    let width = [
        grid.spacing_m[0] * (nx - 1) as f32,
        grid.spacing_m[1] * (ny - 1) as f32,
    ];
    let centre = Vector::new(
        grid.origin_m[0] + width[0] / 2.0,
        grid.origin_m[1] + width[1] / 2.0,
        0.0,
    );
    ColliderBuilder::heightfield(
        Array2::new(ny, nx, heights),
        Vector::new(width[0], 1.0, width[1]),
    )
    .position(Pose::from_parts(
        centre,
        Rotation::from_rotation_x(FRAC_PI_2),
    ))
    .friction(0.8)
    .build()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn translational_added_mass_follows_the_attitude() {
        let d = [1.0, 2.0, 3.0];
        let level = translational_added_mass(d, Rotation::IDENTITY);
        assert_eq!(level, Vector::new(1.0, 2.0, 3.0));
        let yawed = translational_added_mass(d, Rotation::from_rotation_z(FRAC_PI_2));
        assert!(
            (yawed - Vector::new(2.0, 1.0, 3.0)).length() < 1e-5,
            "{yawed:?}"
        );
        let rolled = translational_added_mass(d, Rotation::from_rotation_x(FRAC_PI_2));
        assert!(
            (rolled - Vector::new(1.0, 3.0, 2.0)).length() < 1e-5,
            "{rolled:?}"
        );
    }
}
