//! The adapter from a live simulation (its [`World`] and [`Fleet`]) to the renderer's
//! plain-data [`WorldSnapshot`]: poses from rapier, the wave state from the world's own wavefield, the
//! pan angle and shutter arms from the fleet, and the camera's angular velocity (its motion
//! blur) from its hull's. The renderer is a sensor model: it may see the truth.

use lagoon_engine::World;
use lagoon_engine::rapier3d::prelude::RigidBodyHandle;
use lagoon_vessels::Fleet;
use lagoon_vessels::geometry::SHUTTER_CLOSED_RAD;

use crate::render::snapshot::{
    ApadState, CameraState, Distractor, Environment, MusselState, Pose, WaveState, WorldSnapshot,
};
use crate::render::{KinectModel, Sensor};

/// The world as `sensor` of the Kinect (mounted as `kinect` says) on aPad number
/// `camera_apad` (index in the fleet) sees it now; the hull's rotation rate becomes the
/// camera's, for motion blur over the environment's exposure time.
pub fn world_snapshot(
    world: &World,
    fleet: &Fleet,
    camera_apad: usize,
    (kinect, sensor): (&KinectModel, Sensor),
    environment: Environment,
    distractors: Vec<Distractor>,
) -> WorldSnapshot {
    let apads = fleet.apads();
    let camera_rad = apads.get(camera_apad).map_or(0.0, |a| a.pan().angle_rad());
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
                id: m.id(),
                world_from_body: pose_of(world, m.handle()),
            })
            .collect(),
        waves: WaveState::of(world.wavefield(), world.time_s()),
        sun: world.config().sun,
        environment,
        distractors,
    };
    if let Some(apad) = apads.get(camera_apad) {
        let w = world.physics().bodies[apad.handle()].angvel();
        let optical = kinect.camera_pose(&snapshot, sensor).rotation().transpose() * w;
        snapshot.camera.angular_velocity_rad_s = optical.to_array();
    }
    snapshot
}

fn pose_of(world: &World, handle: RigidBodyHandle) -> Pose {
    let body = &world.physics().bodies[handle];
    Pose {
        position_m: body.translation().to_array(),
        rotation_xyzw: body.rotation().to_array(),
    }
}
