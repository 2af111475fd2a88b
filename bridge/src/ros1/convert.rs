//! A [`TickState`] as ROS 1 messages.

use roslibrust::codegen::integral_types::Time;

use super::msgs::{geometry_msgs, nav_msgs, rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs};
use crate::tick::{
    Battery, CameraView, IDENTITY_R, PlanarPose, TickState, frames, quaternion, yaw_quaternion,
};

/// One tick's messages.
pub(super) struct Messages {
    pub clock: rosgraph_msgs::Clock,
    pub tf: tf2_msgs::TFMessage,
    pub camera: Option<(sensor_msgs::Image, sensor_msgs::CameraInfo)>,
    pub odom: nav_msgs::Odometry,
    pub estimate: geometry_msgs::PoseStamped,
    pub apad_truth: geometry_msgs::PoseStamped,
    pub amussel_truth: geometry_msgs::PoseStamped,
    pub speed_reference: Option<geometry_msgs::TwistStamped>,
    pub phase: std_msgs::String,
    pub vision: std_msgs::String,
    pub battery: sensor_msgs::BatteryState,
    pub docks: std_msgs::String,
}

impl Messages {
    /// `tick`'s messages, headers numbered `seq`.
    pub fn new(tick: &TickState, seq: u32) -> Self {
        let stamp = Time {
            secs: (tick.time_ns / 1_000_000_000) as i32,
            nsecs: (tick.time_ns % 1_000_000_000) as i32,
        };
        let header = |frame_id: &str| std_msgs::Header {
            seq,
            stamp: stamp.clone(),
            frame_id: frame_id.to_owned(),
        };
        let stamped = |pose: geometry_msgs::Pose| geometry_msgs::PoseStamped {
            header: header(frames::WORLD),
            pose,
        };
        let apad = planar(&tick.apad_truth);
        let mut transforms = vec![geometry_msgs::TransformStamped {
            header: header(frames::WORLD),
            child_frame_id: frames::BASE.into(),
            transform: transform(&apad),
        }];
        let camera = tick.camera.as_ref().map(|c| {
            transforms.push(geometry_msgs::TransformStamped {
                header: header(frames::WORLD),
                child_frame_id: frames::OPTICAL.into(),
                transform: transform(&camera_pose(c)),
            });
            (
                image(c, header(frames::OPTICAL)),
                camera_info(c, header(frames::OPTICAL)),
            )
        });
        let estimate = planar(&tick.estimate);
        let [x_m, y_m] = tick.amussel_truth_m;
        Self {
            clock: rosgraph_msgs::Clock {
                clock: stamp.clone(),
            },
            tf: tf2_msgs::TFMessage { transforms },
            camera,
            odom: nav_msgs::Odometry {
                header: header(frames::WORLD),
                child_frame_id: frames::BASE.into(),
                pose: geometry_msgs::PoseWithCovariance {
                    pose: estimate.clone(),
                    ..Default::default()
                },
                ..Default::default()
            },
            estimate: stamped(estimate),
            apad_truth: stamped(apad),
            amussel_truth: stamped(planar(&PlanarPose {
                x_m,
                y_m,
                heading_rad: 0.0,
            })),
            speed_reference: tick
                .speed_reference
                .map(|[u, v, r]| geometry_msgs::TwistStamped {
                    header: header(frames::BASE),
                    twist: geometry_msgs::Twist {
                        linear: geometry_msgs::Vector3 { x: u, y: v, z: 0.0 },
                        angular: geometry_msgs::Vector3 {
                            x: 0.0,
                            y: 0.0,
                            z: r,
                        },
                    },
                }),
            phase: std_msgs::String {
                data: tick.phase.clone(),
            },
            vision: std_msgs::String {
                data: tick.vision_json.clone(),
            },
            battery: battery(&tick.gauges.battery, header(frames::BASE)),
            docks: std_msgs::String {
                data: serde_json::to_string(&tick.gauges.docks).unwrap_or_default(),
            },
        }
    }
}

pub(super) fn quat([x, y, z, w]: [f64; 4]) -> geometry_msgs::Quaternion {
    geometry_msgs::Quaternion { x, y, z, w }
}

/// A surface pose (z = 0).
pub(super) fn planar(p: &PlanarPose) -> geometry_msgs::Pose {
    geometry_msgs::Pose {
        position: geometry_msgs::Point {
            x: p.x_m,
            y: p.y_m,
            z: 0.0,
        },
        orientation: quat(yaw_quaternion(p.heading_rad)),
    }
}

fn camera_pose(camera: &CameraView) -> geometry_msgs::Pose {
    let [x, y, z] = camera.position_m;
    geometry_msgs::Pose {
        position: geometry_msgs::Point { x, y, z },
        orientation: quat(quaternion(camera.world_from_optical)),
    }
}

pub(super) fn transform(pose: &geometry_msgs::Pose) -> geometry_msgs::Transform {
    let p = &pose.position;
    geometry_msgs::Transform {
        translation: geometry_msgs::Vector3 {
            x: p.x,
            y: p.y,
            z: p.z,
        },
        rotation: pose.orientation.clone(),
    }
}

fn image(camera: &CameraView, header: std_msgs::Header) -> sensor_msgs::Image {
    let (encoding, channels) = if camera.mono {
        ("mono8", 1)
    } else {
        ("rgb8", 3)
    };
    sensor_msgs::Image {
        header,
        height: camera.height,
        width: camera.width,
        encoding: encoding.into(),
        is_bigendian: 0,
        step: camera.width * channels,
        data: camera.pixels.to_vec(),
    }
}

fn camera_info(camera: &CameraView, header: std_msgs::Header) -> sensor_msgs::CameraInfo {
    sensor_msgs::CameraInfo {
        header,
        height: camera.height,
        width: camera.width,
        distortion_model: "plumb_bob".into(),
        D: vec![0.0; 5],
        K: camera.k(),
        R: IDENTITY_R,
        P: camera.p(),
        ..Default::default()
    }
}

/// The pack as a `BatteryState`: charge and voltage measured, the rest unknown (NaN).
pub(super) fn battery(b: &Battery, header: std_msgs::Header) -> sensor_msgs::BatteryState {
    use sensor_msgs::BatteryState as B;
    sensor_msgs::BatteryState {
        header,
        voltage: b.voltage_v as f32,
        temperature: f32::NAN,
        current: f32::NAN,
        charge: f32::NAN,
        capacity: f32::NAN,
        design_capacity: f32::NAN,
        percentage: b.charge as f32,
        power_supply_status: B::POWER_SUPPLY_STATUS_DISCHARGING,
        power_supply_health: B::POWER_SUPPLY_HEALTH_UNKNOWN,
        power_supply_technology: B::POWER_SUPPLY_TECHNOLOGY_LIPO,
        present: true,
        ..Default::default()
    }
}
