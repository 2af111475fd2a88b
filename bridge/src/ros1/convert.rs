//! A [`TickState`] as ROS 1 messages.

use roslibrust::codegen::integral_types::Time;

use super::msgs::{
    geometry_msgs, nav_msgs, rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs, vision_msgs,
};
use crate::tick::{
    Battery, CAP_CLASS_ID, CameraView, Find, IDENTITY_R, PlanarPose, TickState, frames, quaternion,
    yaw_quaternion,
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
    pub detections: vision_msgs::Detection2DArray,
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
            detections: vision_msgs::Detection2DArray {
                header: header(frames::OPTICAL),
                detections: tick
                    .finds
                    .iter()
                    .map(|f| detection(f, header(frames::OPTICAL)))
                    .collect(),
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

/// A find as a ROS 1 (vision_msgs 0.0.2) `Detection2D`: the box by its centre and size
/// (raw-frame px), one hypothesis of class [`CAP_CLASS_ID`] with its score and no pose (the
/// finds are in the image), no source image. ROS 1's `Detection2D` has no field for what
/// found it; `/vision/state` says that.
fn detection(find: &Find, header: std_msgs::Header) -> vision_msgs::Detection2D {
    let [x0, y0, x1, y1] = find.box_raw_px;
    vision_msgs::Detection2D {
        header,
        results: vec![vision_msgs::ObjectHypothesisWithPose {
            id: CAP_CLASS_ID,
            score: find.score,
            pose: geometry_msgs::PoseWithCovariance::default(),
        }],
        bbox: vision_msgs::BoundingBox2D {
            center: geometry_msgs::Pose2D {
                x: (x0 + x1) / 2.0,
                y: (y0 + y1) / 2.0,
                theta: 0.0,
            },
            size_x: x1 - x0,
            size_y: y1 - y0,
        },
        source_img: sensor_msgs::Image::default(),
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
