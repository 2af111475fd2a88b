//! The adapter from a live simulation (its [`World`] and [`Fleet`]) to the renderer's
//! plain-data [`WorldSnapshot`]: poses from rapier, the wave state from the world's own wavefield, the
//! pan angle and shutter arms from the fleet, and the camera's angular velocity (its motion
//! blur) from its hull's. The renderer is a sensor model: it may see the truth.
//!
//! [`cap_views`] is the same camera without rendering: where each aMussel cap would appear
//! in the frame, for a measurement model of the vision (`vision::measurement`).

use lagoon_engine::World;
use lagoon_engine::angles::wrap_pi;
use lagoon_engine::rapier3d::glamx::glam::Vec3;
use lagoon_engine::rapier3d::prelude::RigidBodyHandle;
use lagoon_vessels::geometry::{AMUSSEL_TAPE_TOP_Z_M, SHUTTER_CLOSED_RAD};
use lagoon_vessels::{ApadId, Fleet, VesselError};
use serde::Serialize;

use crate::render::labels::{BoxPx, project_box, upright_normalised};
use crate::render::meshes::{cap_centre, cap_rim_points};
use crate::render::renderer::VISIBLE_DEPTH_M;
use crate::vision::detection::ROI_RAW;

use crate::render::snapshot::{
    ApadState, CameraState, Distractor, DistractorKind, Environment, MusselState, Pose, WaveState,
    WorldSnapshot,
};
use crate::render::{KinectModel, Sensor};

/// The world as `sensor` of the Kinect (mounted as `kinect` says) on aPad `camera` sees it
/// now; the hull's rotation rate becomes the camera's, for motion blur over the
/// environment's exposure time. An error when the fleet has no aPad `camera`.
pub fn world_snapshot(
    world: &World,
    fleet: &Fleet,
    camera: ApadId,
    (kinect, sensor): (&KinectModel, Sensor),
    environment: Environment,
    distractors: Vec<Distractor>,
) -> Result<WorldSnapshot, VesselError> {
    let apads = fleet.apads();
    let camera_apad = apads
        .iter()
        .position(|a| a.id() == camera)
        .ok_or(VesselError::UnknownApad(camera))?;
    let camera_rad = apads[camera_apad].pan().angle_rad();
    let mut snapshot = WorldSnapshot {
        time_s: world.time_s(),
        camera: CameraState {
            apad: camera_apad,
            pan_rad: camera_rad,
            angular_velocity_rad_s: [0.0; 3],
        },
        apads: apads
            .iter()
            .map(|a| ApadState {
                world_from_body: pose_of(world, a.handle()),
                shutter_closed: a
                    .docks()
                    .map(|d| (d.shutter_angle_rad / SHUTTER_CLOSED_RAD).clamp(0.0, 1.0)),
            })
            .collect(),
        mussels: fleet
            .amussels()
            .iter()
            .map(|m| MusselState {
                id: m.id().0,
                world_from_body: pose_of(world, m.handle()),
            })
            .collect(),
        waves: WaveState::of(world.wavefield(), world.time_s()),
        sun: world.sun(),
        environment,
        distractors,
    };
    let w = world.physics().bodies[apads[camera_apad].handle()].angvel();
    let optical = kinect.camera_pose(&snapshot, sensor).rotation().transpose() * w;
    snapshot.camera.angular_velocity_rad_s = optical.to_array();
    Ok(snapshot)
}

/// Deepest a body's centre may be under the local surface and still be drawn as a floating
/// distractor (m).
const DISTRACTOR_MAX_DEPTH_M: f32 = 1.0;

/// Body `handle` of `world` drawn as a `kind` distractor at `scale`: at its horizontal
/// position on the water surface there (a distractor's origin is its waterline centre), with
/// the body's rotation; `None` once it is more than 1 m under the surface, or gone.
pub fn floating_distractor(
    world: &World,
    handle: RigidBodyHandle,
    kind: DistractorKind,
    scale: f32,
) -> Option<Distractor> {
    let body = world.physics().bodies.get(handle)?;
    let p = body.translation();
    let surface = world
        .wavefield()
        .at_time(world.time_s())
        .elevation_m(p.x, p.y);
    (p.z >= surface - DISTRACTOR_MAX_DEPTH_M).then(|| Distractor {
        kind,
        world_from_body: Pose {
            position_m: [p.x, p.y, surface],
            rotation_xyzw: body.rotation().to_array(),
        },
        scale,
    })
}

fn pose_of(world: &World, handle: RigidBodyHandle) -> Pose {
    let body = &world.physics().bodies[handle];
    Pose {
        position_m: body.translation().to_array(),
        rotation_xyzw: body.rotation().to_array(),
    }
}

/// What the Kinect would see of one aMussel cap, computed from the poses alone (no
/// rendering, no occlusion by the hull or wave crests between camera and cap).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CapView {
    /// The aMussel's id.
    pub mussel_id: u32,
    /// Cap-centre projection in normalised upright coordinates `[e_x, e_y]` ([−1, 1], x
    /// right, y down; as [`crate::render::CapLabel::upright_centre`]); `None` behind the camera.
    pub centre: Option<[f32; 2]>,
    /// Box of the pinhole projection of the cap's rims (raw-frame px, unclipped); `None`
    /// when part of the cap is behind the camera.
    pub projected_bbox_px: Option<BoxPx>,
    /// The centre projects inside the 640 × 480 frame.
    pub in_frame: bool,
    /// The centre projects inside the vision's region of interest (raw x < 480, the near
    /// 75 % of the upright view, `e_y ≥ −0.5`).
    pub in_roi: bool,
    /// The top of the cap's tape is no more than the renderer's visible depth (5 cm) under the
    /// local water surface: it is not hidden by water.
    pub above_water: bool,
    /// Horizontal distance from the optical centre to the cap centre (m).
    pub range_m: f32,
    /// The sun's azimuth relative to the optical axis' horizontal heading (rad, positive
    /// left / counter-clockwise, in (−π, π]; 0: the camera faces the sun).
    pub sun_offset_rad: f32,
}

/// [`CapView`]s of every aMussel in `snapshot`, as `sensor` of the Kinect sees them;
/// `surface_m(x, y)` is the water elevation (m, world z) at a horizontal position.
pub fn cap_views_in(
    snapshot: &WorldSnapshot,
    kinect: &KinectModel,
    sensor: Sensor,
    surface_m: impl Fn(f32, f32) -> f32,
) -> Vec<CapView> {
    let camera = kinect.camera_pose(snapshot, sensor);
    let k = kinect.intrinsics(sensor);
    let position = Vec3::from_array(camera.position_m);
    let axis = camera.rotation().z_axis;
    let heading = axis.y.atan2(axis.x);
    let sun_offset_rad = wrap_pi(snapshot.sun.azimuth_deg.to_radians() - heading);
    snapshot
        .mussels
        .iter()
        .map(|m| {
            let c = cap_centre(m);
            let raw = k.project(camera.optical_from_world(c));
            let in_frame = raw.is_some_and(|[u, v]| {
                (0.0..k.width as f32).contains(&u) && (0.0..k.height as f32).contains(&v)
            });
            let top = m
                .world_from_body
                .transform_point(Vec3::Z * AMUSSEL_TAPE_TOP_Z_M);
            let rel = c - position;
            CapView {
                mussel_id: m.id,
                centre: raw.map(|px| upright_normalised(px, &k)),
                projected_bbox_px: project_box(&camera, &k, &cap_rim_points(m, 16)),
                in_frame,
                in_roi: in_frame && raw.is_some_and(|[u, _]| u < ROI_RAW.2 as f32),
                above_water: top.z >= surface_m(top.x, top.y) - VISIBLE_DEPTH_M,
                range_m: rel.x.hypot(rel.y),
                sun_offset_rad,
            }
        })
        .collect()
}

/// [`CapView`]s of every aMussel of `fleet` as `sensor` of the Kinect on aPad `camera`
/// would see them now: the pose code of [`world_snapshot`], the world's own water surface.
pub fn cap_views(
    world: &World,
    fleet: &Fleet,
    camera: ApadId,
    kinect: &KinectModel,
    sensor: Sensor,
) -> Result<Vec<CapView>, VesselError> {
    let snapshot = world_snapshot(
        world,
        fleet,
        camera,
        (kinect, sensor),
        Environment::default(),
        Vec::new(),
    )?;
    let clock = world.wavefield().at_time(world.time_s());
    Ok(cap_views_in(&snapshot, kinect, sensor, |x, y| {
        clock.elevation_m(x, y)
    }))
}
