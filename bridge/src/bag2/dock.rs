//! A docking run as a ROS 2 bag: one [`TickState`] per camera tick on the topics of
//! [`crate::tick::topics`] (the camera as JPEG `CompressedImage`).

use std::path::Path;

use image::ExtendedColorType;
use image::codecs::jpeg::JpegEncoder;

use super::msgs::{
    BatteryState, BoundingBox2D, CameraInfo, CompressedImage, Detection2D, Detection2DArray,
    Header, ObjectHypothesis, ObjectHypothesisWithPose, Point, Point2D, Pose, Pose2D, PoseStamped,
    PoseWithCovariance, StringMsg, TfMessage, Transform, TransformStamped, Twist, TwistStamped,
    Vector3,
};
use super::{BagError, Ros2Bag, Topic};
use crate::tick::{
    CAP_CLASS, CameraView, Find, IDENTITY_R, PlanarPose, TickState, frames, quaternion, topics,
    yaw_quaternion,
};

/// JPEG quality of the logged frames (0–100).
const JPEG_QUALITY: u8 = 85;

struct Topics {
    tf: Topic,
    image: Topic,
    camera_info: Topic,
    estimate: Topic,
    apad: Topic,
    amussel: Topic,
    speed_reference: Topic,
    phase: Topic,
    vision: Topic,
    battery: Topic,
    docks: Topic,
    detections: Topic,
}

/// A docking run's ROS 2 bag being written.
pub struct DockBag {
    bag: Ros2Bag,
    topics: Topics,
}

/// The topics of a docking bag and their types.
pub const TOPICS: [(&str, &str); 12] = [
    (topics::TF, "tf2_msgs/msg/TFMessage"),
    (topics::IMAGE_COMPRESSED, "sensor_msgs/msg/CompressedImage"),
    (topics::CAMERA_INFO, "sensor_msgs/msg/CameraInfo"),
    (topics::POSE_ESTIMATE, "geometry_msgs/msg/PoseStamped"),
    (topics::APAD_TRUTH, "geometry_msgs/msg/PoseStamped"),
    (topics::AMUSSEL_TRUTH, "geometry_msgs/msg/PoseStamped"),
    (topics::SPEED_REFERENCE, "geometry_msgs/msg/TwistStamped"),
    (topics::PHASE, "std_msgs/msg/String"),
    (topics::VISION, "std_msgs/msg/String"),
    (topics::BATTERY, "sensor_msgs/msg/BatteryState"),
    (topics::DOCKS, "std_msgs/msg/String"),
    (topics::DETECTIONS, "vision_msgs/msg/Detection2DArray"),
];

impl DockBag {
    /// Starts the bag directory `dir`; nothing appears there until [`DockBag::finish`].
    pub fn create(dir: &Path) -> Result<Self, BagError> {
        let mut bag = Ros2Bag::create(dir)?;
        let topics = Topics {
            tf: bag.topic::<TfMessage>(topics::TF)?,
            image: bag.topic::<CompressedImage>(topics::IMAGE_COMPRESSED)?,
            camera_info: bag.topic::<CameraInfo>(topics::CAMERA_INFO)?,
            estimate: bag.topic::<PoseStamped>(topics::POSE_ESTIMATE)?,
            apad: bag.topic::<PoseStamped>(topics::APAD_TRUTH)?,
            amussel: bag.topic::<PoseStamped>(topics::AMUSSEL_TRUTH)?,
            speed_reference: bag.topic::<TwistStamped>(topics::SPEED_REFERENCE)?,
            phase: bag.topic::<StringMsg>(topics::PHASE)?,
            vision: bag.topic::<StringMsg>(topics::VISION)?,
            battery: bag.topic::<BatteryState>(topics::BATTERY)?,
            docks: bag.topic::<StringMsg>(topics::DOCKS)?,
            detections: bag.topic::<Detection2DArray>(topics::DETECTIONS)?,
        };
        Ok(Self { bag, topics })
    }

    /// Logs one tick.
    pub fn tick(&mut self, tick: &TickState) -> Result<(), BagError> {
        let ns = tick.time_ns;
        let t = &self.topics;
        let header = |frame_id: &str| Header::new(ns, frame_id);
        let apad = planar(&tick.apad_truth);
        let mut transforms = vec![TransformStamped {
            header: header(frames::WORLD),
            child_frame_id: frames::BASE.into(),
            transform: transform(&apad),
        }];
        if let Some(camera) = &tick.camera {
            transforms.push(TransformStamped {
                header: header(frames::WORLD),
                child_frame_id: frames::OPTICAL.into(),
                transform: transform(&camera_pose(camera)),
            });
        }
        self.bag.write(t.tf, ns, &TfMessage { transforms })?;
        if let Some(camera) = &tick.camera {
            let image = CompressedImage {
                header: header(frames::OPTICAL),
                format: "jpeg".into(),
                data: jpeg(camera)?,
            };
            self.bag.write(t.image, ns, &image)?;
            let info = CameraInfo {
                header: header(frames::OPTICAL),
                height: camera.height,
                width: camera.width,
                distortion_model: "plumb_bob".into(),
                d: vec![0.0; 5],
                k: camera.k(),
                r: IDENTITY_R,
                p: camera.p(),
                ..CameraInfo::default()
            };
            self.bag.write(t.camera_info, ns, &info)?;
        }
        let stamped = |pose: Pose| PoseStamped {
            header: header(frames::WORLD),
            pose,
        };
        self.bag
            .write(t.estimate, ns, &stamped(planar(&tick.estimate)))?;
        self.bag.write(t.apad, ns, &stamped(apad))?;
        let [x_m, y_m] = tick.amussel_truth_m;
        let amussel = planar(&PlanarPose {
            x_m,
            y_m,
            heading_rad: 0.0,
        });
        self.bag.write(t.amussel, ns, &stamped(amussel))?;
        if let Some([u, v, r]) = tick.speed_reference {
            let twist = Twist {
                linear: Vector3 { x: u, y: v, z: 0.0 },
                angular: Vector3 {
                    x: 0.0,
                    y: 0.0,
                    z: r,
                },
            };
            let stamped = TwistStamped {
                header: header(frames::BASE),
                twist,
            };
            self.bag.write(t.speed_reference, ns, &stamped)?;
        }
        let phase = StringMsg {
            data: tick.phase.clone(),
        };
        self.bag.write(t.phase, ns, &phase)?;
        let vision = StringMsg {
            data: tick.vision_json.clone(),
        };
        self.bag.write(t.vision, ns, &vision)?;
        let detections = Detection2DArray {
            header: header(frames::OPTICAL),
            detections: tick
                .finds
                .iter()
                .map(|f| detection(f, header(frames::OPTICAL)))
                .collect(),
        };
        self.bag.write(t.detections, ns, &detections)?;
        let battery = &tick.gauges.battery;
        let pack = BatteryState {
            voltage: battery.voltage_v as f32,
            ..BatteryState::charge_only(header(frames::BASE), battery.charge)
        };
        self.bag.write(t.battery, ns, &pack)?;
        let docks = StringMsg {
            data: serde_json::to_string(&tick.gauges.docks)?,
        };
        self.bag.write(t.docks, ns, &docks)
    }

    /// Completes the bag and renames it into place.
    pub fn finish(self) -> Result<(), BagError> {
        self.bag.finish()
    }
}

/// A find as a `Detection2D`: the box by its centre and size (raw-frame px), one hypothesis
/// of class [`CAP_CLASS`] with its score (no pose: the finds are in the image), `id` the
/// source.
fn detection(find: &Find, header: Header) -> Detection2D {
    let [x0, y0, x1, y1] = find.box_raw_px;
    let hypothesis = ObjectHypothesisWithPose {
        hypothesis: ObjectHypothesis {
            class_id: CAP_CLASS.into(),
            score: find.score,
        },
        pose: PoseWithCovariance::default(),
    };
    Detection2D {
        header,
        results: vec![hypothesis],
        bbox: BoundingBox2D {
            center: Pose2D {
                position: Point2D {
                    x: (x0 + x1) / 2.0,
                    y: (y0 + y1) / 2.0,
                },
                theta: 0.0,
            },
            size_x: x1 - x0,
            size_y: y1 - y0,
        },
        id: find.source.into(),
    }
}

/// A surface pose (z = 0).
pub(super) fn planar(p: &PlanarPose) -> Pose {
    Pose {
        position: Point {
            x: p.x_m,
            y: p.y_m,
            z: 0.0,
        },
        orientation: yaw_quaternion(p.heading_rad).into(),
    }
}

fn camera_pose(camera: &CameraView) -> Pose {
    let [x, y, z] = camera.position_m;
    Pose {
        position: Point { x, y, z },
        orientation: quaternion(camera.world_from_optical).into(),
    }
}

/// `pose` as the transform from its parent frame.
pub(super) fn transform(pose: &Pose) -> Transform {
    let p = &pose.position;
    Transform {
        translation: Vector3 {
            x: p.x,
            y: p.y,
            z: p.z,
        },
        rotation: pose.orientation.clone(),
    }
}

fn jpeg(camera: &CameraView) -> Result<Vec<u8>, BagError> {
    let colour = if camera.mono {
        ExtendedColorType::L8
    } else {
        ExtendedColorType::Rgb8
    };
    let mut data = Vec::new();
    JpegEncoder::new_with_quality(&mut data, JPEG_QUALITY).encode(
        camera.pixels,
        camera.width,
        camera.height,
        colour,
    )?;
    Ok(data)
}
