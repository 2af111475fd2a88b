//! The aPad's four docks: prong funnel and coil plate (colliders on the hull, see
//! [`crate::hulls::apad_body`]), a motorised shutter arm on a revolute joint, a slot sensor
//! and the charging-coil alignment check.
//!
//! The shutter servo is a rapier position motor (force based, torque-limited) whose set
//! point moves at a rate limit between the open and closed angles. When the arm reaches the
//! closed angle a latch engages: joint limits close around that angle, so the aMussel is held
//! by contact with prongs, plate and arm — nothing is welded or teleported. Opening releases
//! the latch; unlatched, only the servo holds the arm. Joint angles are about the dock's z axis from the dock's x axis.

use lagoon_engine::World;
use lagoon_engine::rapier3d::math::{Pose, Vector};
use lagoon_engine::rapier3d::prelude::*;
use lagoon_fields::FieldError;
use serde::{Deserialize, Serialize};

use crate::error::VesselError;
use crate::geometry::*;
use crate::hulls::shutter_arm;
use crate::navigation::heading_rad;

/// Shutter servo parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DockParams {
    /// Set-point rate limit of the shutter (rad/s). *assumed*: ≈ 1 s for the 121° stroke.
    pub shutter_rate_rad_s: f32,
    /// Servo stiffness (N·m/rad). *assumed*
    pub servo_stiffness_n_m_rad: f32,
    /// Servo damping (N·m·s/rad). *assumed*
    pub servo_damping_n_m_s_rad: f32,
    /// Servo torque limit (N·m). *assumed* (hobby servo class with leverage)
    pub servo_max_torque_n_m: f32,
    /// The latch engages when the arm is this close to the closed angle (rad).
    pub latch_tolerance_rad: f32,
}

impl Default for DockParams {
    fn default() -> Self {
        Self {
            shutter_rate_rad_s: 2.0,
            servo_stiffness_n_m_rad: 30.0,
            servo_damping_n_m_s_rad: 1.0,
            servo_max_torque_n_m: 3.0,
            latch_tolerance_rad: 0.06,
        }
    }
}

impl DockParams {
    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let positive = [
            ("shutter_rate_rad_s", self.shutter_rate_rad_s),
            ("servo_stiffness_n_m_rad", self.servo_stiffness_n_m_rad),
            ("servo_damping_n_m_s_rad", self.servo_damping_n_m_s_rad),
            ("servo_max_torque_n_m", self.servo_max_torque_n_m),
            ("latch_tolerance_rad", self.latch_tolerance_rad),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(FieldError::new(
                    name,
                    format!("a positive, finite number, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// What the shutter is told to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ShutterCommand {
    /// Swing open (folded along the right prong).
    Open,
    /// Swing closed across the mouth, pushing a slotted aMussel home, then latch.
    Close,
}

/// What one dock reports.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DockState {
    /// Dock index 0..3.
    pub index: usize,
    /// Last shutter command.
    pub command: ShutterCommand,
    /// Measured arm angle (rad).
    pub shutter_angle_rad: f32,
    /// Whether the arm is still moving towards its command.
    pub shutter_moving: bool,
    /// Whether the latch is engaged (closed and locked).
    pub latched: bool,
    /// Index (in the fleet's aMussel list) of the aMussel whose axis is in the slot.
    pub slot: Option<usize>,
    /// Slot occupied and latched: the aMussel is captured (its index in the fleet's aMussel
    /// list, as the world knows it; the aPad learns which one it is from its reports).
    pub captured: Option<usize>,
    /// Captured with the receiver coils within tolerance of the dock coils: charging possible.
    pub coils_aligned: bool,
}

/// One dock's runtime state.
#[derive(Clone, Debug, PartialEq)]
pub struct Dock {
    params: DockParams,
    index: usize,
    arm: RigidBodyHandle,
    joint: ImpulseJointHandle,
    command: ShutterCommand,
    setpoint_rad: f32,
    angle_rad: f32,
    latched: bool,
    slot: Option<usize>,
    coils_aligned: bool,
    /// The slot's mechanical lock on a captured aMussel (its index in the fleet): a fixed
    /// joint from the dock's coil seat to the aMussel's neck while the shutter is latched.
    lock: Option<(usize, ImpulseJointHandle)>,
}

impl Dock {
    /// Builds dock `index`'s shutter arm and hinge on the aPad `hull` (open).
    pub fn spawn(
        world: &mut World,
        hull: RigidBodyHandle,
        index: usize,
        params: DockParams,
    ) -> Result<Self, VesselError> {
        let physics = world.physics_mut();
        let hull_pose: Pose = *physics
            .bodies
            .get(hull)
            .ok_or(VesselError::MissingBody("aPad hull"))?
            .position();
        let (body, collider, pivot_body) = shutter_arm(&hull_pose, index);
        let arm = physics.bodies.insert(body);
        physics
            .colliders
            .insert_with_parent(collider, arm, &mut physics.bodies);
        let joint = RevoluteJointBuilder::new(Vector::Z)
            .local_anchor1(pivot_body)
            .local_anchor2(Vector::ZERO)
            .contacts_enabled(false)
            .motor_model(MotorModel::ForceBased)
            .motor_position(
                SHUTTER_OPEN_RAD,
                params.servo_stiffness_n_m_rad,
                params.servo_damping_n_m_s_rad,
            )
            .motor_max_force(params.servo_max_torque_n_m);
        let joint = physics.impulse_joints.insert(hull, arm, joint, true);
        Ok(Self {
            params,
            index,
            arm,
            joint,
            command: ShutterCommand::Open,
            setpoint_rad: SHUTTER_OPEN_RAD,
            angle_rad: SHUTTER_OPEN_RAD,
            latched: false,
            slot: None,
            coils_aligned: false,
            lock: None,
        })
    }

    /// Whether the lock holds aMussel `k` (its index in the fleet).
    pub fn holds(&self, k: usize) -> bool {
        self.lock.is_some_and(|(held, _)| held == k)
    }

    /// The slot's mechanical locking (thesis §2.3: the dock "is shaped in a way to provide
    /// ... mechanical locking once the aMussel is in the slot", the shutter pushing on it,
    /// which "ensured appropriate transmitter and receiver coil alignment"): once latched
    /// with aMussel `captured` (its index and body) seated, its neck is held on the dock's
    /// coil seat by a fixed joint, upright in the hull's frame; the joint goes when the
    /// shutter unlatches. The fleet engages it only once the coils are aligned, and it keeps
    /// the aMussel's orientation relative to the hull as it is then (forcing its yaw round
    /// would fling it against the shutter). The slot's shape is not meshed, so without this
    /// the neck would slide up and down between the prongs in a seaway.
    pub fn hold(
        &mut self,
        world: &mut World,
        hull: RigidBodyHandle,
        captured: Option<(usize, RigidBodyHandle)>,
    ) {
        let physics = world.physics_mut();
        match (self.lock, captured) {
            (Some((k, _)), Some((c, _))) if k == c => {}
            (Some((_, joint)), _) => {
                physics.impulse_joints.remove(joint, true);
                self.lock = None;
            }
            (None, Some((k, body))) => {
                let (Some(h), Some(m)) = (physics.bodies.get(hull), physics.bodies.get(body))
                else {
                    return;
                };
                let seat = Pose::from_translation(dock_to_body(self.index, DOCK_SLOT_CENTRE));
                // Frame 2 turned so that both frames coincide in orientation now.
                let neck =
                    Pose::from_parts(AMUSSEL_NECK_CENTRE, m.rotation().inverse() * *h.rotation());
                let joint = FixedJointBuilder::new()
                    .local_frame1(seat)
                    .local_frame2(neck)
                    .contacts_enabled(false);
                let handle = physics.impulse_joints.insert(hull, body, joint, true);
                self.lock = Some((k, handle));
                refilter_contacts(physics, body);
            }
            (None, None) => {}
        }
    }

    /// The arm's rigid body.
    pub fn arm(&self) -> RigidBodyHandle {
        self.arm
    }

    /// Commands the shutter.
    pub fn command(&mut self, command: ShutterCommand) {
        self.command = command;
    }

    fn target_rad(&self) -> f32 {
        match self.command {
            ShutterCommand::Open => SHUTTER_OPEN_RAD,
            ShutterCommand::Close => SHUTTER_CLOSED_RAD,
        }
    }

    /// Whether the shutter is still moving towards its command.
    pub fn shutter_moving(&self) -> bool {
        (self.angle_rad - self.target_rad()).abs() > self.params.latch_tolerance_rad
            && !self.latched
    }

    /// Servo step: measures the arm angle, moves the set point (only when `powered`), engages
    /// or releases the latch.
    pub fn actuate(&mut self, world: &mut World, hull: RigidBodyHandle, powered: bool, dt_s: f32) {
        let physics = world.physics_mut();
        let (Some(h), Some(a)) = (physics.bodies.get(hull), physics.bodies.get(self.arm)) else {
            return;
        };
        self.angle_rad = heading_rad(h.rotation().inverse() * *a.rotation());
        let target = self.target_rad();
        let max = if powered {
            self.params.shutter_rate_rad_s * dt_s
        } else {
            0.0
        };
        let setpoint = self.setpoint_rad + (target - self.setpoint_rad).clamp(-max, max);
        let latch = self.command == ShutterCommand::Close
            && (self.angle_rad - SHUTTER_CLOSED_RAD).abs() <= self.params.latch_tolerance_rad;
        let unlatch = self.command == ShutterCommand::Open && self.latched;
        let latch_changes = (latch && !self.latched) || unlatch;
        if setpoint == self.setpoint_rad && !latch_changes {
            return;
        }
        self.setpoint_rad = setpoint;
        if latch {
            self.latched = true;
        }
        if unlatch {
            self.latched = false;
        }
        if let Some(j) = physics.impulse_joints.get_mut(self.joint, true) {
            let p = &self.params;
            j.data.set_motor_position(
                JointAxis::AngX,
                setpoint,
                p.servo_stiffness_n_m_rad,
                p.servo_damping_n_m_s_rad,
            );
            if self.latched {
                j.data.set_limits(
                    JointAxis::AngX,
                    [SHUTTER_CLOSED_RAD - 0.01, SHUTTER_CLOSED_RAD + 0.01],
                );
            } else {
                // Unlatched, only the torque-limited servo holds the arm.
                j.data.limit_axes.remove(JointAxesMask::ANG_X);
            }
        }
    }

    /// Slot sensor and coil check against the aMussels' neck-coil centres `coils_world`
    /// (world, indexed like the fleet's list; `None` for ones too far to matter).
    pub fn sense(&mut self, hull_pose: &Pose, coils_world: &[Option<Vector>]) {
        let (origin, alpha) = dock_origin_body(self.index);
        let (s, c) = alpha.sin_cos();
        self.slot = None;
        self.coils_aligned = false;
        for (k, p) in coils_world.iter().enumerate() {
            let Some(p) = p else { continue };
            let b = hull_pose.inverse_transform_point(*p) - origin;
            let d = Vector::new(c * b.x + s * b.y, -s * b.x + c * b.y, b.z) - DOCK_SLOT_CENTRE;
            let [hx, hy] = SLOT_SENSOR_HALF_XY_M;
            let [z0, z1] = SLOT_SENSOR_Z_RANGE_M;
            if d.x.abs() <= hx && d.y.abs() <= hy && (z0..=z1).contains(&b.z) {
                self.slot = Some(k);
                self.coils_aligned = self.latched
                    && d.x.hypot(d.y) <= COIL_ALIGN_HORIZONTAL_M
                    && d.z.abs() <= COIL_ALIGN_VERTICAL_M;
                break;
            }
        }
    }

    /// What the dock reports now.
    pub fn state(&self) -> DockState {
        DockState {
            index: self.index,
            command: self.command,
            shutter_angle_rad: self.angle_rad,
            shutter_moving: self.shutter_moving(),
            latched: self.latched,
            slot: self.slot,
            captured: if self.latched { self.slot } else { None },
            coils_aligned: self.coils_aligned,
        }
    }
}

/// Makes rapier re-filter every contact pair of `body`'s colliders at the next step.
/// rapier 0.36 recycles a pair whose relative pose has not changed without re-running the
/// contact filter of a joint inserted meanwhile: the hull–aMussel contact of the capture
/// would live on beside the lock, its lever arms frozen in world space, and hold the aPad's
/// yaw (measured: 17 N·m did not turn a hull carrying a locked aMussel). A change of the
/// solver groups and back forces the full update that drops the pair.
fn refilter_contacts(physics: &mut PhysicsWorld, body: RigidBodyHandle) {
    let colliders = physics
        .bodies
        .get(body)
        .map(|b| b.colliders().to_vec())
        .unwrap_or_default();
    for c in colliders {
        if let Some(co) = physics.colliders.get_mut(c) {
            let groups = co.solver_groups();
            co.set_solver_groups(InteractionGroups::none());
            co.set_solver_groups(groups);
        }
    }
}
