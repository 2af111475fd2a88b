//! The fleet: every aPad and aMussel of a scenario in one [`World`], updated once before
//! every `world.step()`.
//!
//! Per update, in order: faults due now; per aPad sensors → navigation → guidance →
//! PI speed controller → allocation → thruster dynamics → forces queued at the thruster
//! positions, pan servo, shutter servos, battery; dock slot sensors; per aMussel buoyancy
//! engine → ballast, drift, GPS, batteries (1 Hz model ticks), comms reports.

use std::collections::VecDeque;

use lagoon_engine::World;
use lagoon_engine::rapier3d::math::{Pose, Vector};
use lagoon_engine::rapier3d::prelude::*;
use lagoon_engine::rng::StreamRng;
use rand::Rng;

use crate::battery::{AmusselBatteries, ApadBattery, ApadLoads, CellUse, ChargerSpec};
use crate::buoyancy_engine::{BuoyancyEngine, BuoyancyMode};
use crate::comms::{CommsParams, Link, Report, nearest_in_range};
use crate::controller::PiController;
use crate::docks::{Dock, DockState, ShutterCommand};
use crate::error::VesselError;
use crate::faults::{FaultKind, FaultSchedule, FaultSpec, Sensor};
use crate::geometry::*;
use crate::gps::SurfaceGps;
use crate::hulls::{amussel_body, amussel_hydro, apad_body, apad_damping_model, apad_hydro};
use crate::ids::{AmusselId, ApadId};
pub use crate::navigation::heading_rad;
use crate::navigation::{NavEstimate, Navigation, SensorHealth, TrueMotion};
use crate::pan::PanServo;
use crate::primitives::{Guidance, GuidanceOutput, Primitive, PrimitiveStatus};
use crate::scenario::{AmusselSpec, ApadSpec, validate_fleet};
use crate::speed_log::SpeedLog;
use crate::thrusters::{THRUSTER_COUNT, ThrusterBank};

/// Gain of the push that makes a drifting aMussel follow its drift velocity (N·s/m). *assumed*
pub const DRIFT_GAIN_N_S_M: f32 = 30.0;
/// Reports kept for [`Fleet::take_reports`]; beyond this the oldest are dropped.
pub const MAX_PENDING_REPORTS: usize = 10_000;
/// aMussels farther than this from an aPad's centre are not checked against its docks (m).
const DOCK_SENSE_RANGE_M: f32 = 1.2;
/// The length of a shore charger's mooring line as a share of its reach, for a hull that
/// plugs in closer than that; one farther out gets a line as long as its distance.
pub const MOORING_OF_REACH: f32 = 0.8;

/// One aPad.
#[derive(Clone, Debug)]
pub struct Apad {
    id: ApadId,
    handle: RigidBodyHandle,
    thrusters: ThrusterBank,
    controller: PiController,
    nav: Navigation,
    speed_log: SpeedLog,
    sensors: SensorHealth,
    guidance: Guidance,
    docks: Vec<Dock>,
    pan: PanServo,
    battery: ApadBattery,
    /// The shore charger it is plugged into, if any ([`Fleet::plug`]).
    charger: Option<ChargerSpec>,
    /// The charger's mooring line while it is plugged in: a fixed anchor body at the
    /// charger and a rope joint from it to the hull.
    mooring: Option<(RigidBodyHandle, ImpulseJointHandle)>,
    /// Whether the charger delivered power in the last step (the charge-current sensor).
    charger_live: bool,
    selected_dock: usize,
    saturated: bool,
    tau_n: [f32; 3],
    moving_s: f64,
}

impl Apad {
    /// Scenario id.
    pub fn id(&self) -> ApadId {
        self.id
    }
    /// Hull rigid body.
    pub fn handle(&self) -> RigidBodyHandle {
        self.handle
    }
    /// Whether a shore charger put power into its pack in the last step (its charge-current
    /// sensor).
    pub fn on_charger(&self) -> bool {
        self.charger_live
    }

    /// Whether a shore charger's mooring line holds it (see [`Fleet::plug`]).
    pub fn moored(&self) -> bool {
        self.mooring.is_some()
    }

    /// Navigation estimate (what the controllers use).
    pub fn estimate(&self) -> &NavEstimate {
        self.nav.estimate()
    }

    /// The current as the aPad estimates it from its water-speed log (m/s, world
    /// east/north): what the through-water speed control subtracts.
    pub fn current_estimate_m_s(&self) -> [f32; 2] {
        self.speed_log.current_estimate_m_s()
    }
    /// Active primitive.
    pub fn primitive(&self) -> Primitive {
        self.guidance.primitive()
    }
    /// Progress of the active primitive.
    pub fn status(&self) -> PrimitiveStatus {
        self.guidance.status()
    }
    /// Whether the docking camera's frames are black at `t_s` (a camera dropout).
    pub fn camera_dark(&self, t_s: f64) -> bool {
        t_s < self.sensors.camera_dropout_until_s
    }
    /// Thruster health matrix (effectiveness 0..1 per thruster).
    pub fn health(&self) -> [f32; THRUSTER_COUNT] {
        self.thrusters.health()
    }
    /// Thrust produced in the last update (N).
    pub fn thrust_n(&self) -> [f32; THRUSTER_COUNT] {
        self.thrusters.thrust_n()
    }
    /// The last allocation had to scale the wrench down: the thrusters were saturated.
    pub fn saturated(&self) -> bool {
        self.saturated
    }
    /// Wrench the thrusters produced in the last update (body frame).
    pub fn thruster_wrench(&self) -> [f32; 3] {
        self.thrusters.wrench()
    }
    /// Wrench the controller (or an open-loop primitive) asked for (body frame).
    pub fn commanded_wrench(&self) -> [f32; 3] {
        self.tau_n
    }
    /// Speed controller state.
    pub fn controller(&self) -> &PiController {
        &self.controller
    }
    /// Battery and energy log.
    pub fn battery(&self) -> &ApadBattery {
        &self.battery
    }
    /// Dock states, index 0..3.
    pub fn docks(&self) -> [DockState; DOCK_COUNT] {
        std::array::from_fn(|i| self.docks[i].state())
    }
    /// Shutter arm bodies, index 0..3 (for drawing).
    pub fn shutter_arms(&self) -> [RigidBodyHandle; DOCK_COUNT] {
        std::array::from_fn(|i| self.docks[i].arm())
    }
    /// The dock chosen for the next docking (0..3).
    pub fn selected_dock(&self) -> usize {
        self.selected_dock
    }
    /// Kinect pan mechanism.
    pub fn pan(&self) -> &PanServo {
        &self.pan
    }
    /// Time the thrusters have been running (s), for the movement index (3.5).
    pub fn moving_s(&self) -> f64 {
        self.moving_s
    }
    /// Ground-truth pose.
    pub fn pose(&self, world: &World) -> Option<Pose> {
        body_pose(world, self.handle)
    }
    /// Ground-truth body-frame speeds `[u v r]` over ground.
    pub fn true_nu(&self, world: &World) -> Option<[f32; 3]> {
        world.physics().bodies.get(self.handle).map(|b| {
            let r = *b.rotation();
            let v = r.inverse() * b.linvel();
            let w = r.inverse() * b.angvel();
            [v.x, v.y, w.z]
        })
    }
}

/// One aMussel.
#[derive(Clone, Debug)]
pub struct Amussel {
    id: AmusselId,
    handle: RigidBodyHandle,
    home_m: [f32; 2],
    engine: BuoyancyEngine,
    batteries: AmusselBatteries,
    gps: SurfaceGps,
    drift_m_s: Option<[f32; 2]>,
    /// The eddies it meets ([`AmusselSpec::eddy_m_s`]): amplitude (m/s) and their draws;
    /// none at 0.
    eddies: Option<(f32, StreamRng)>,
    /// Flooded ([`FaultKind::AmusselSink`]): sunk, deaf to commands.
    flooded: bool,
    depth_m: f32,
    surfaced: bool,
    charging: bool,
    docked: Option<(ApadId, usize)>,
    next_battery_tick_s: f64,
    motor_energy_j: f32,
}

impl Amussel {
    /// Scenario id.
    pub fn id(&self) -> AmusselId {
        self.id
    }
    /// Rigid body.
    pub fn handle(&self) -> RigidBodyHandle {
        self.handle
    }
    /// Deployment position (m, world).
    pub fn home_m(&self) -> [f32; 2] {
        self.home_m
    }
    /// Buoyancy engine (mode, piston, motor energy).
    pub fn engine(&self) -> &BuoyancyEngine {
        &self.engine
    }
    /// Batteries.
    pub fn batteries(&self) -> &AmusselBatteries {
        &self.batteries
    }
    /// Depth of the frame origin below still water, as its pressure sensor reads it (m).
    pub fn depth_m(&self) -> f32 {
        self.depth_m
    }
    /// Whether the cap is above the water.
    pub fn surfaced(&self) -> bool {
        self.surfaced
    }
    /// Whether it is charging (captured, coils aligned).
    pub fn charging(&self) -> bool {
        self.charging
    }
    /// Active for the uptime index (3.4): not charging, not on the surface, primary above its
    /// lower limit.
    pub fn active(&self) -> bool {
        !self.charging && !self.surfaced && self.batteries.primary > 0.0
    }
    /// `(aPad, dock index)` while captured in a dock.
    pub fn docked(&self) -> Option<(ApadId, usize)> {
        self.docked
    }
    /// The GPS receiver (last fix, time on the surface).
    pub fn gps(&self) -> &SurfaceGps {
        &self.gps
    }
    /// Ground-truth pose.
    pub fn pose(&self, world: &World) -> Option<Pose> {
        body_pose(world, self.handle)
    }
}

/// All vessels of a scenario.
#[derive(Clone, Debug)]
pub struct Fleet {
    apads: Vec<Apad>,
    amussels: Vec<Amussel>,
    faults: FaultSchedule,
    comms: CommsParams,
    reports: VecDeque<Report>,
    coils: Vec<Option<Vector>>,
    /// Every link is down until this time (s; [`FaultKind::CommLoss`]).
    comm_loss_until_s: f64,
    /// The time of the last update (s).
    time_s: f64,
}

impl Fleet {
    /// Validates the specs and adds every vessel to `world`, with default comms.
    pub fn spawn(
        world: &mut World,
        apads: &[ApadSpec],
        amussels: &[AmusselSpec],
        faults: &[FaultSpec],
    ) -> Result<Self, VesselError> {
        Self::spawn_with_comms(world, apads, amussels, faults, CommsParams::default())
    }

    /// [`Fleet::spawn`] with explicit comms parameters.
    pub fn spawn_with_comms(
        world: &mut World,
        apads: &[ApadSpec],
        amussels: &[AmusselSpec],
        faults: &[FaultSpec],
        comms: CommsParams,
    ) -> Result<Self, VesselError> {
        validate_fleet(apads, amussels, faults)?;
        comms.validate().map_err(|e| e.within("comms"))?;
        let rho = world.config().water_density_kg_m3;
        let streams = world.streams();
        let mut out = Vec::with_capacity(apads.len());
        for spec in apads {
            let heading = spec.heading_deg.to_radians();
            let position = [spec.position_m.0, spec.position_m.1];
            let (body, colliders) = apad_body(position, heading, rho);
            let handle = world.add_body(body, colliders, Some(apad_hydro(rho)))?;
            let docks = (0..DOCK_COUNT)
                .map(|i| Dock::spawn(world, handle, i, spec.docks))
                .collect::<Result<Vec<_>, _>>()?;
            let start = TrueMotion {
                position_m: position,
                velocity_m_s: [0.0; 2],
                heading_rad: heading,
                yaw_rate_rad_s: 0.0,
            };
            let nav = Navigation::new(
                spec.nav_noise,
                streams.stream(&format!("nav.{}", spec.id)),
                &start,
            );
            let thrusters = ThrusterBank::new(spec.thrusters);
            out.push(Apad {
                id: spec.id,
                handle,
                thrusters,
                controller: PiController::new(spec.gains, apad_damping_model()),
                nav,
                speed_log: SpeedLog::new(
                    spec.speed_log,
                    streams.stream(&format!("speed_log.{}", spec.id)),
                ),
                sensors: SensorHealth::default(),
                guidance: Guidance::new(spec.guidance, heading),
                docks,
                pan: PanServo::new(spec.pan, 0),
                battery: ApadBattery::new(spec.battery),
                charger: None,
                mooring: None,
                charger_live: false,
                selected_dock: 0,
                saturated: false,
                tau_n: [0.0; 3],
                moving_s: 0.0,
            });
        }
        let mut mussels = Vec::with_capacity(amussels.len());
        for spec in amussels {
            let (x, y) = spec.position_m;
            let bed = world.seabed_depth_m(x, y);
            let z = match (spec.depth_m, spec.mode) {
                (Some(d), _) => -d,
                (None, BuoyancyMode::Surface) => -AMUSSEL_FLOAT_WATERLINE_Z_M,
                (None, BuoyancyMode::Hover { depth_m }) => {
                    -depth_m.min(bed - AMUSSEL_BODY_HEIGHT_M)
                }
                (None, BuoyancyMode::Sink) => -bed + AMUSSEL_BODY_HEIGHT_M + 0.002,
            };
            let (body, colliders) = amussel_body(Vector::new(x, y, z));
            let handle = world.add_body(body, colliders, Some(amussel_hydro(rho)))?;
            let engine = BuoyancyEngine::new(spec.engine, spec.mode);
            world.set_ballast(
                handle,
                lagoon_engine::Ballast {
                    volume_m3: engine.piston_m3(),
                    point_body: AMUSSEL_PISTON_POINT,
                },
            )?;
            mussels.push(Amussel {
                id: spec.id,
                handle,
                home_m: [x, y],
                engine,
                batteries: AmusselBatteries::new(spec.batteries),
                gps: SurfaceGps::new(spec.gps, streams.stream(&format!("gps.{}", spec.id))),
                drift_m_s: None,
                eddies: (spec.eddy_m_s > 0.0)
                    .then(|| (spec.eddy_m_s, streams.stream(&format!("eddy.{}", spec.id)))),
                flooded: false,
                depth_m: -z,
                surfaced: false,
                charging: false,
                docked: None,
                next_battery_tick_s: 1.0,
                motor_energy_j: 0.0,
            });
        }
        let faults = FaultSchedule::new(faults);
        let coils = vec![None; mussels.len()];
        Ok(Self {
            apads: out,
            amussels: mussels,
            faults,
            comms,
            reports: VecDeque::new(),
            coils,
            comm_loss_until_s: f64::NEG_INFINITY,
            time_s: 0.0,
        })
    }

    /// The aPads, in scenario order.
    pub fn apads(&self) -> &[Apad] {
        &self.apads
    }
    /// The aMussels, in scenario order.
    pub fn amussels(&self) -> &[Amussel] {
        &self.amussels
    }
    /// The aPad with `id`.
    pub fn apad(&self, id: ApadId) -> Option<&Apad> {
        self.apads.iter().find(|a| a.id == id)
    }
    /// The aMussel with `id`.
    pub fn amussel(&self, id: AmusselId) -> Option<&Amussel> {
        self.amussels.iter().find(|m| m.id == id)
    }

    fn apad_mut(&mut self, id: ApadId) -> Result<&mut Apad, VesselError> {
        self.apads
            .iter_mut()
            .find(|a| a.id == id)
            .ok_or(VesselError::UnknownApad(id))
    }

    /// Starts a mission primitive on aPad `id` (the speed controller's integrators restart).
    pub fn command(&mut self, id: ApadId, primitive: Primitive) -> Result<(), VesselError> {
        let apad = self.apad_mut(id)?;
        let heading = apad.nav.estimate().heading_rad;
        if std::mem::discriminant(&primitive) != std::mem::discriminant(&apad.guidance.primitive())
        {
            apad.controller.reset();
        }
        apad.guidance.set(primitive, heading);
        Ok(())
    }

    /// Plugs aPad `id` into `charger` (`None`: unplugs it). Plugged in, the charger's
    /// mooring line holds the hull within [`MOORING_OF_REACH`] of the charger's reach (or
    /// where it is, if farther but within the reach: the line does not pull it in), so the
    /// aPad may stop its thrusters; if the hull is beyond the reach now, the cable does not
    /// reach and nothing is attached. It charges only while its hull is within the reach
    /// ([`Apad::on_charger`] says whether it did last step).
    pub fn plug(
        &mut self,
        world: &mut World,
        id: ApadId,
        charger: Option<ChargerSpec>,
    ) -> Result<(), VesselError> {
        let apad = self.apad_mut(id)?;
        let physics = world.physics_mut();
        if let Some((anchor, _)) = apad.mooring.take() {
            // The anchor's joints go with it.
            physics.remove_body(anchor);
        }
        apad.charger = charger;
        apad.charger_live = false;
        let Some(c) = charger else {
            return Ok(());
        };
        let hull = physics
            .bodies
            .get(apad.handle)
            .ok_or(VesselError::MissingBody("aPad hull"))?
            .translation();
        let at = Vector::new(c.position_m.0, c.position_m.1, hull.z);
        let distance = (hull - at).length();
        if distance > c.reach_m {
            return Ok(());
        }
        let anchor = physics.insert_body(RigidBodyBuilder::fixed().translation(at));
        let length = distance.max(c.reach_m * MOORING_OF_REACH);
        let line = RopeJointBuilder::new(length).contacts_enabled(false);
        let joint = physics.insert_impulse_joint(anchor, apad.handle, line);
        apad.mooring = Some((anchor, joint));
        Ok(())
    }

    /// Opens or closes the shutter of `dock` on aPad `id`.
    pub fn set_shutter(
        &mut self,
        id: ApadId,
        dock: usize,
        command: ShutterCommand,
    ) -> Result<(), VesselError> {
        let apad = self.apad_mut(id)?;
        apad.docks
            .get_mut(dock)
            .ok_or(VesselError::BadDock(dock))?
            .command(command);
        Ok(())
    }

    /// Turns aPad `id`'s Kinect to look over `dock`.
    pub fn pan_to_dock(&mut self, id: ApadId, dock: usize) -> Result<(), VesselError> {
        if dock >= DOCK_COUNT {
            return Err(VesselError::BadDock(dock));
        }
        self.apad_mut(id)?.pan.pan_to_dock(dock);
        Ok(())
    }

    /// Chooses the dock aPad `id` will dock with and pans its Kinect over it.
    pub fn select_dock(&mut self, id: ApadId, dock: usize) -> Result<(), VesselError> {
        self.pan_to_dock(id, dock)?;
        self.apad_mut(id)?.selected_dock = dock;
        Ok(())
    }

    /// Sets thruster `thruster`'s effectiveness on aPad `id` (as a fault would).
    pub fn set_thruster_health(
        &mut self,
        id: ApadId,
        thruster: usize,
        effectiveness: f32,
    ) -> Result<(), VesselError> {
        self.apad_mut(id)?
            .thrusters
            .set_health(thruster, effectiveness);
        Ok(())
    }

    /// Tells aMussel `id` to sink, surface or hover. Lost without a word while the links are
    /// down ([`FaultKind::CommLoss`]) and ignored by a flooded aMussel.
    pub fn set_amussel_mode(
        &mut self,
        id: AmusselId,
        mode: BuoyancyMode,
    ) -> Result<(), VesselError> {
        let links_up = !self.comm_lost();
        let m = self
            .amussels
            .iter_mut()
            .find(|m| m.id == id)
            .ok_or(VesselError::UnknownAmussel(id))?;
        if links_up && !m.flooded {
            m.engine.set_mode(mode);
        }
        Ok(())
    }

    /// Whether every link is down now ([`FaultKind::CommLoss`]).
    pub fn comm_lost(&self) -> bool {
        self.time_s < self.comm_loss_until_s
    }

    /// Reports received since the last call, in arrival order (at most
    /// [`MAX_PENDING_REPORTS`], the newest).
    pub fn take_reports(&mut self) -> Vec<Report> {
        self.reports.drain(..).collect()
    }

    /// Advances every vessel model by one world step; call once before each `world.step()`.
    pub fn update(&mut self, world: &mut World) -> Result<(), VesselError> {
        let t = world.time_s();
        let dt = world.dt_s();
        self.time_s = t;
        self.apply_faults(t);
        let links_up = !self.comm_lost();
        for apad in &mut self.apads {
            update_apad(apad, world, t, dt)?;
        }
        self.sense_docks(world);
        self.lock_docks(world);
        let receivers: Vec<(ApadId, [f32; 2])> = self
            .apads
            .iter()
            .filter_map(|a| {
                a.pose(world)
                    .map(|p| (a.id, [p.translation.x, p.translation.y]))
            })
            .collect();
        let n = self.amussels.len();
        for (k, m) in self.amussels.iter_mut().enumerate() {
            let at = update_amussel(m, world, t, dt)?;
            if let Some(report) = report_of(m, at, (k, n), &receivers, &self.comms, t, dt)
                && links_up
            {
                if self.reports.len() == MAX_PENDING_REPORTS {
                    self.reports.pop_front();
                }
                self.reports.push_back(report);
            }
        }
        Ok(())
    }

    fn apply_faults(&mut self, t: f64) {
        while let Some(kind) = self.faults.pop_due(t) {
            match kind {
                FaultKind::ThrusterLoss {
                    apad,
                    thruster,
                    effectiveness,
                } => {
                    if let Some(a) = self.apads.iter_mut().find(|a| a.id == apad) {
                        a.thrusters.set_health(thruster, effectiveness);
                    }
                }
                FaultKind::SensorDropout {
                    apad,
                    sensor,
                    duration_s,
                } => {
                    if let Some(a) = self.apads.iter_mut().find(|a| a.id == apad) {
                        let until = t + f64::from(duration_s);
                        match sensor {
                            Sensor::Gps => a.sensors.gps_dropout_until_s = until,
                            Sensor::Imu => a.sensors.imu_dropout_until_s = until,
                            Sensor::SpeedLog => a.sensors.speed_log_dropout_until_s = until,
                            Sensor::Camera => a.sensors.camera_dropout_until_s = until,
                        }
                    }
                }
                FaultKind::SensorNoise {
                    apad,
                    sensor,
                    scale,
                } => {
                    if let Some(a) = self.apads.iter_mut().find(|a| a.id == apad) {
                        match sensor {
                            Sensor::Gps => a.sensors.gps_noise_scale = scale,
                            Sensor::Imu => a.sensors.imu_noise_scale = scale,
                            Sensor::SpeedLog => a.sensors.speed_log_noise_scale = scale,
                            // Refused by validation: the camera's noise is its conditions.
                            Sensor::Camera => {}
                        }
                    }
                }
                FaultKind::AmusselDrift {
                    amussel,
                    velocity_m_s: (u, v),
                } => {
                    if let Some(m) = self.amussels.iter_mut().find(|m| m.id == amussel) {
                        m.drift_m_s = Some([u, v]);
                    }
                }
                FaultKind::AmusselSink { amussel } => {
                    if let Some(m) = self.amussels.iter_mut().find(|m| m.id == amussel) {
                        m.engine.set_mode(BuoyancyMode::Sink);
                        m.flooded = true;
                    }
                }
                FaultKind::CommLoss { duration_s } => {
                    self.comm_loss_until_s = t + f64::from(duration_s);
                }
            }
        }
    }

    fn sense_docks(&mut self, world: &World) {
        let bodies = &world.physics().bodies;
        for apad in self.apads.iter_mut() {
            let Some(hull) = bodies.get(apad.handle) else {
                continue;
            };
            let pose = *hull.position();
            let c = pose.translation;
            for (slot, m) in self.coils.iter_mut().zip(&self.amussels) {
                *slot = bodies.get(m.handle).and_then(|b| {
                    let p = b.position().transform_point(AMUSSEL_NECK_CENTRE);
                    let (dx, dy) = (p.x - c.x, p.y - c.y);
                    (dx * dx + dy * dy <= DOCK_SENSE_RANGE_M * DOCK_SENSE_RANGE_M).then_some(p)
                });
            }
            for dock in &mut apad.docks {
                dock.sense(&pose, &self.coils);
            }
            for (d, dock) in apad.docks.iter().enumerate() {
                let s = dock.state();
                for m in self.amussels.iter_mut() {
                    if m.docked == Some((apad.id, d)) {
                        m.docked = None;
                        m.charging = false;
                    }
                }
                if let Some(k) = s.captured {
                    let m = &mut self.amussels[k];
                    m.docked = Some((apad.id, d));
                    m.charging = s.coils_aligned;
                }
            }
        }
    }

    /// Engages every dock's mechanical lock on what it has captured once it sits on the
    /// coil seat (coils aligned), and releases it when the capture ends.
    fn lock_docks(&mut self, world: &mut World) {
        for apad in &mut self.apads {
            for dock in &mut apad.docks {
                let s = dock.state();
                let captured = s
                    .captured
                    .filter(|k| s.coils_aligned || dock.holds(*k))
                    .map(|k| (k, self.amussels[k].handle));
                dock.hold(world, apad.handle, captured);
            }
        }
    }
}

fn update_apad(apad: &mut Apad, world: &mut World, t: f64, dt: f32) -> Result<(), VesselError> {
    let rb = world
        .physics()
        .bodies
        .get(apad.handle)
        .ok_or(VesselError::MissingBody("aPad hull"))?;
    let pose = *rb.position();
    let rotation = pose.rotation;
    let est = sense(apad, world, rb, t, dt);
    let tau = control(apad, &est, dt);
    apad.tau_n = tau;
    let allocation = apad.thrusters.allocate(tau);
    apad.saturated = allocation.scale < 1.0;
    let thrust = apad.thrusters.step(&allocation.thrust_n, dt);
    for (mount, f) in APAD_THRUSTERS.iter().zip(thrust) {
        if f != 0.0 {
            let (s, c) = mount.direction_rad.sin_cos();
            let force = rotation * Vector::new(c * f, s * f, 0.0);
            world.apply_force_at_point(apad.handle, force, pose.transform_point(mount.position))?;
        }
    }
    if apad.thrusters.running() {
        apad.moving_s += f64::from(dt);
    }
    // An empty pack powers neither the pan nor the shutter servos.
    let powered = !apad.battery.empty();
    if powered {
        apad.pan.step(dt);
    }
    let mut shutters_moving = 0;
    for dock in &mut apad.docks {
        dock.actuate(world, apad.handle, powered, dt);
        shutters_moving += usize::from(dock.shutter_moving());
    }
    let loads = ApadLoads {
        thrusters_w: apad.thrusters.power_w(),
        pan_moving: apad.pan.moving(),
        shutters_moving,
    };
    apad.battery.step(&loads, dt);
    // The cable reaches the hull only within the charger's reach of its true position.
    apad.charger_live = apad.charger.is_some_and(|c| {
        let t = pose.translation;
        (t.x - c.position_m.0).hypot(t.y - c.position_m.1) <= c.reach_m
    });
    if let (Some(c), true) = (apad.charger, apad.charger_live) {
        apad.battery.charge_with(c.power_w, dt);
    }
    Ok(())
}

/// The aPad's sensors read the true motion of its hull `rb` (and, for the water-speed log,
/// of the water around it): the navigation filter and the current estimate advance. The
/// only place the true state enters; what comes out is the aPad's own estimate.
fn sense(apad: &mut Apad, world: &World, rb: &RigidBody, t: f64, dt: f32) -> NavEstimate {
    let pose = *rb.position();
    let v = rb.linvel();
    let w_body = pose.rotation.inverse() * rb.angvel();
    let truth = TrueMotion {
        position_m: [pose.translation.x, pose.translation.y],
        velocity_m_s: [v.x, v.y],
        heading_rad: heading_rad(pose.rotation),
        yaw_rate_rad_s: w_body.z,
    };
    let est = apad.nav.update(&truth, &apad.sensors, t, dt);
    let [cx, cy] = world.current_velocity_m_s(truth.position_m[0], truth.position_m[1], 0.0);
    let (s, c) = truth.heading_rad.sin_cos();
    let (wx, wy) = (v.x - cx, v.y - cy);
    let through_water = [c * wx + s * wy, -s * wx + c * wy];
    let healthy = t >= apad.sensors.speed_log_dropout_until_s;
    apad.speed_log.update(
        through_water,
        &est,
        healthy,
        apad.sensors.speed_log_noise_scale,
        dt,
    );
    est
}

/// The body-frame wrench the aPad's guidance and speed controller ask for (N, N, N·m),
/// from its own estimate `est` alone: no world, no truth.
fn control(apad: &mut Apad, est: &NavEstimate, dt: f32) -> [f32; 3] {
    if apad.battery.empty() {
        return [0.0; 3];
    }
    match apad.guidance.output(est) {
        // Thrusters off: the speed controller starts afresh when the guidance next asks
        // for a speed (a loiter's next return).
        GuidanceOutput::Off => {
            apad.controller.reset();
            [0.0; 3]
        }
        GuidanceOutput::Wrench(tau) => tau,
        GuidanceOutput::Speed(nu) => apad.controller.update(nu, est.nu, dt, apad.saturated),
        GuidanceOutput::SpeedThroughWater(nu) => {
            let through_water = apad.speed_log.through_water(est);
            apad.controller
                .update(nu, through_water, dt, apad.saturated)
        }
    }
}

/// Advances one aMussel; returns its true horizontal position (m).
fn update_amussel(
    m: &mut Amussel,
    world: &mut World,
    t: f64,
    dt: f32,
) -> Result<[f32; 2], VesselError> {
    let rb = world
        .physics()
        .bodies
        .get(m.handle)
        .ok_or(VesselError::MissingBody("aMussel"))?;
    let pose = *rb.position();
    let v = rb.linvel();
    let depth = -pose.translation.z;
    let rate = (depth - m.depth_m) / dt;
    m.depth_m = depth;
    let elevation = world
        .hydro_state(m.handle)
        .map_or(0.0, |h| h.surface_elevation_m);
    let cap_top = pose
        .transform_point(Vector::new(0.0, 0.0, AMUSSEL_TAPE_TOP_Z_M))
        .z;
    m.surfaced = cap_top > elevation;
    // A docked aMussel is passive: its engine holds the piston out.
    if m.docked.is_some() {
        m.engine.set_mode(BuoyancyMode::Surface);
    }
    m.motor_energy_j += m.engine.step(depth, rate, dt);
    world.set_ballast(
        m.handle,
        lagoon_engine::Ballast {
            volume_m3: m.engine.piston_m3(),
            point_body: AMUSSEL_PISTON_POINT,
        },
    )?;
    if let Some(d) = m.drift_m_s {
        let force = Vector::new(
            DRIFT_GAIN_N_S_M * (d[0] - v.x),
            DRIFT_GAIN_N_S_M * (d[1] - v.y),
            0.0,
        );
        let com = world
            .physics()
            .bodies
            .get(m.handle)
            .map_or(pose.translation, |b| b.center_of_mass());
        world.apply_force_at_point(m.handle, force, com)?;
    }
    m.gps
        .step([pose.translation.x, pose.translation.y], m.surfaced, dt);
    // A tick falls in the step whose end is within half a step of it (robust to f32 dt).
    while t + 1.5 * f64::from(dt) > m.next_battery_tick_s {
        m.next_battery_tick_s += 1.0;
        if let Some((a, rng)) = &mut m.eddies {
            let eddy = [rng.random_range(-*a..=*a), rng.random_range(-*a..=*a)];
            world.set_eddy(m.handle, eddy)?;
        }
        let theta = m.batteries.spec.time_scale;
        let use_ = if m.charging {
            CellUse::Charging
        } else {
            CellUse::Discharging
        };
        m.batteries.step(theta / 60.0, use_);
        m.batteries.draw_secondary_j(m.motor_energy_j * theta);
        m.motor_energy_j = 0.0;
    }
    Ok([pose.translation.x, pose.translation.y])
}

/// The report aMussel `m` (truly at `at_m`, acoustic slot `slot` of `agents`) gets through
/// in this step, if any.
fn report_of(
    m: &Amussel,
    at_m: [f32; 2],
    (slot, agents): (usize, usize),
    receivers: &[(ApadId, [f32; 2])],
    comms: &CommsParams,
    t: f64,
    dt: f32,
) -> Option<Report> {
    let (link, range) = if m.surfaced {
        if !comms.wifi_period_starts(t, dt) {
            return None;
        }
        (Link::WiFi, comms.wifi_range_m)
    } else {
        if !comms.slot_starts(slot, agents, t, dt) {
            return None;
        }
        (Link::Acoustic, comms.acoustic_range_m)
    };
    // Range is decided by the true geometry; the report carries the aMussel's own estimate.
    let apad = nearest_in_range(at_m, receivers, range)?;
    Some(Report {
        amussel: m.id,
        apad,
        time_s: t,
        link,
        position_m: m.gps.last_fix(),
        primary: m.batteries.primary,
        secondary: m.batteries.secondary,
        surfaced: m.surfaced,
        charging_request: m.batteries.primary < comms.charge_request_below,
        charging: m.charging,
    })
}

/// Ground-truth pose of a rigid body, `None` if it is not in the world.
fn body_pose(world: &World, handle: RigidBodyHandle) -> Option<Pose> {
    world.physics().bodies.get(handle).map(|b| *b.position())
}
