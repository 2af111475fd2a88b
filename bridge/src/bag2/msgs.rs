//! The ROS 2 standard messages Lagoon writes (ROS 2 layouts: `Header` without `seq`,
//! `Time {sec, nanosec}`), serialised as CDR by serde, and their `.msg` definitions for the
//! bag's schemas.

use serde::Serialize;

/// A ROS 2 message type: its full name and its fields as in its `.msg` file.
pub trait Message: Serialize {
    /// `package/msg/Type`.
    const NAME: &'static str;
}

/// `.msg` fields of every type used, keyed by `package/Type` (how fields name them).
const DEFINITIONS: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"),
    (
        "std_msgs/Header",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
    ),
    ("std_msgs/String", "string data\n"),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    (
        "geometry_msgs/Quaternion",
        "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    ),
    (
        "geometry_msgs/Pose",
        "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
    ),
    (
        "geometry_msgs/PoseStamped",
        "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
    ),
    (
        "geometry_msgs/PointStamped",
        "std_msgs/Header header\ngeometry_msgs/Point point\n",
    ),
    (
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
    ),
    (
        "geometry_msgs/TwistStamped",
        "std_msgs/Header header\ngeometry_msgs/Twist twist\n",
    ),
    (
        "geometry_msgs/Transform",
        "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
    ),
    (
        "geometry_msgs/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
    ),
    (
        "tf2_msgs/TFMessage",
        "geometry_msgs/TransformStamped[] transforms\n",
    ),
    (
        "sensor_msgs/CompressedImage",
        "std_msgs/Header header\nstring format\nuint8[] data\n",
    ),
    (
        "sensor_msgs/RegionOfInterest",
        "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n",
    ),
    (
        "sensor_msgs/CameraInfo",
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n\
         float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n\
         uint32 binning_y\nsensor_msgs/RegionOfInterest roi\n",
    ),
    (
        "sensor_msgs/BatteryState",
        "std_msgs/Header header\nfloat32 voltage\nfloat32 temperature\nfloat32 current\n\
         float32 charge\nfloat32 capacity\nfloat32 design_capacity\nfloat32 percentage\n\
         uint8 power_supply_status\nuint8 power_supply_health\nuint8 power_supply_technology\n\
         bool present\nfloat32[] cell_voltage\nfloat32[] cell_temperature\nstring location\n\
         string serial_number\n",
    ),
    (
        "geometry_msgs/PoseWithCovariance",
        "geometry_msgs/Pose pose\nfloat64[36] covariance\n",
    ),
    // vision_msgs 4.1 (ros-perception/vision_msgs, Apache-2.0): the fields of its `.msg` files.
    ("vision_msgs/Point2D", "float64 x\nfloat64 y\n"),
    (
        "vision_msgs/Pose2D",
        "vision_msgs/Point2D position\nfloat64 theta\n",
    ),
    (
        "vision_msgs/BoundingBox2D",
        "vision_msgs/Pose2D center\nfloat64 size_x\nfloat64 size_y\n",
    ),
    (
        "vision_msgs/ObjectHypothesis",
        "string class_id\nfloat64 score\n",
    ),
    (
        "vision_msgs/ObjectHypothesisWithPose",
        "vision_msgs/ObjectHypothesis hypothesis\ngeometry_msgs/PoseWithCovariance pose\n",
    ),
    (
        "vision_msgs/Detection2D",
        "std_msgs/Header header\nvision_msgs/ObjectHypothesisWithPose[] results\n\
         vision_msgs/BoundingBox2D bbox\nstring id\n",
    ),
    (
        "vision_msgs/Detection2DArray",
        "std_msgs/Header header\nvision_msgs/Detection2D[] detections\n",
    ),
];

/// Separator between a schema's definitions (80 `=`), as ROS 2 writes them.
const SEPARATOR: &str =
    "================================================================================";

/// The `ros2msg` schema of `name` (`package/msg/Type`): its fields, then every type they use
/// (depth first, each once) after a separator and a `MSG: package/Type` line.
pub fn schema(name: &str) -> String {
    let short = name.replacen("/msg/", "/", 1);
    let mut text = fields(&short).to_owned();
    let mut seen = vec![short.clone()];
    let mut stack = used(&short);
    stack.reverse();
    while let Some(dep) = stack.pop() {
        if seen.contains(&dep) {
            continue;
        }
        text.push_str(&format!("{SEPARATOR}\nMSG: {dep}\n{}", fields(&dep)));
        let mut more = used(&dep);
        more.reverse();
        stack.extend(more);
        seen.push(dep);
    }
    text
}

fn fields(short: &str) -> &'static str {
    DEFINITIONS
        .iter()
        .find(|(n, _)| *n == short)
        .map(|(_, f)| *f)
        .unwrap_or_else(|| panic!("no definition of {short}"))
}

/// The complex types the fields of `short` use, in field order.
fn used(short: &str) -> Vec<String> {
    fields(short)
        .lines()
        .filter_map(|line| line.split_whitespace().next())
        .map(|t| t.split('[').next().unwrap_or(t))
        .filter(|t| t.contains('/'))
        .map(str::to_owned)
        .collect()
}

macro_rules! message {
    ($name:literal, $(#[$doc:meta])* $vis:vis struct $ty:ident { $($body:tt)* }) => {
        $(#[$doc])*
        #[derive(Clone, Debug, Default, PartialEq, Serialize)]
        $vis struct $ty { $($body)* }
        impl Message for $ty {
            const NAME: &'static str = $name;
        }
    };
}

message!(
    "builtin_interfaces/msg/Time",
    /// A time stamp: simulated time since the run's start.
    pub struct Time {
        pub sec: i32,
        pub nanosec: u32,
    }
);

impl Time {
    /// `ns` nanoseconds.
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

message!(
    "std_msgs/msg/Header",
    pub struct Header {
        pub stamp: Time,
        pub frame_id: String,
    }
);

impl Header {
    pub fn new(ns: u64, frame_id: &str) -> Self {
        Self {
            stamp: Time::from_ns(ns),
            frame_id: frame_id.to_owned(),
        }
    }
}

message!(
    "std_msgs/msg/String",
    pub struct StringMsg {
        pub data: String,
    }
);
message!(
    "geometry_msgs/msg/Point",
    pub struct Point {
        pub x: f64,
        pub y: f64,
        pub z: f64,
    }
);
message!(
    "geometry_msgs/msg/Vector3",
    pub struct Vector3 {
        pub x: f64,
        pub y: f64,
        pub z: f64,
    }
);
message!(
    "geometry_msgs/msg/Quaternion",
    pub struct Quaternion {
        pub x: f64,
        pub y: f64,
        pub z: f64,
        pub w: f64,
    }
);

impl From<[f64; 4]> for Quaternion {
    /// `[x, y, z, w]`.
    fn from([x, y, z, w]: [f64; 4]) -> Self {
        Self { x, y, z, w }
    }
}

message!(
    "geometry_msgs/msg/Pose",
    pub struct Pose {
        pub position: Point,
        pub orientation: Quaternion,
    }
);
message!(
    "geometry_msgs/msg/PoseStamped",
    pub struct PoseStamped {
        pub header: Header,
        pub pose: Pose,
    }
);
message!(
    "geometry_msgs/msg/PointStamped",
    pub struct PointStamped {
        pub header: Header,
        pub point: Point,
    }
);
message!(
    "geometry_msgs/msg/Twist",
    pub struct Twist {
        pub linear: Vector3,
        pub angular: Vector3,
    }
);
message!(
    "geometry_msgs/msg/TwistStamped",
    pub struct TwistStamped {
        pub header: Header,
        pub twist: Twist,
    }
);
message!(
    "geometry_msgs/msg/Transform",
    pub struct Transform {
        pub translation: Vector3,
        pub rotation: Quaternion,
    }
);
message!(
    "geometry_msgs/msg/TransformStamped",
    pub struct TransformStamped {
        pub header: Header,
        pub child_frame_id: String,
        pub transform: Transform,
    }
);
message!(
    "tf2_msgs/msg/TFMessage",
    pub struct TfMessage {
        pub transforms: Vec<TransformStamped>,
    }
);
message!(
    "sensor_msgs/msg/CompressedImage",
    /// An image file's bytes; `format` names the encoding (`jpeg`).
    pub struct CompressedImage {
        pub header: Header,
        pub format: String,
        pub data: Vec<u8>,
    }
);
message!(
    "sensor_msgs/msg/RegionOfInterest",
    pub struct RegionOfInterest {
        pub x_offset: u32,
        pub y_offset: u32,
        pub height: u32,
        pub width: u32,
        pub do_rectify: bool,
    }
);
message!(
    "sensor_msgs/msg/CameraInfo",
    /// A pinhole camera: `k` row-major 3 × 3 (px), `p` 3 × 4 projection (px).
    pub struct CameraInfo {
        pub header: Header,
        pub height: u32,
        pub width: u32,
        pub distortion_model: String,
        pub d: Vec<f64>,
        pub k: [f64; 9],
        pub r: [f64; 9],
        pub p: [f64; 12],
        pub binning_x: u32,
        pub binning_y: u32,
        pub roi: RegionOfInterest,
    }
);
message!(
    "sensor_msgs/msg/BatteryState",
    /// `percentage` is the state of charge 0..1; unmeasured quantities are NaN.
    pub struct BatteryState {
        pub header: Header,
        pub voltage: f32,
        pub temperature: f32,
        pub current: f32,
        pub charge: f32,
        pub capacity: f32,
        pub design_capacity: f32,
        pub percentage: f32,
        pub power_supply_status: u8,
        pub power_supply_health: u8,
        pub power_supply_technology: u8,
        pub present: bool,
        pub cell_voltage: Vec<f32>,
        pub cell_temperature: Vec<f32>,
        pub location: String,
        pub serial_number: String,
    }
);

impl BatteryState {
    /// A battery whose only measurement is its state of charge `charge` (0..1).
    pub fn charge_only(header: Header, charge: f64) -> Self {
        Self {
            header,
            voltage: f32::NAN,
            temperature: f32::NAN,
            current: f32::NAN,
            charge: f32::NAN,
            capacity: f32::NAN,
            design_capacity: f32::NAN,
            percentage: charge as f32,
            present: true,
            ..Self::default()
        }
    }
}

message!(
    "geometry_msgs/msg/PoseWithCovariance",
    /// A pose and its 6 × 6 covariance (row-major; x, y, z, rotations about x, y, z).
    pub struct PoseWithCovariance {
        pub pose: Pose,
        pub covariance: Covariance,
    }
);

/// A 6 × 6 covariance, row-major (a fixed `float64[36]`: CDR writes no length).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Self([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut tuple = serializer.serialize_tuple(36)?;
        for v in &self.0 {
            tuple.serialize_element(v)?;
        }
        tuple.end()
    }
}

message!(
    "vision_msgs/msg/Point2D",
    pub struct Point2D {
        pub x: f64,
        pub y: f64,
    }
);
message!(
    "vision_msgs/msg/Pose2D",
    pub struct Pose2D {
        pub position: Point2D,
        pub theta: f64,
    }
);
message!(
    "vision_msgs/msg/BoundingBox2D",
    /// A box by its centre and size (px for image detections).
    pub struct BoundingBox2D {
        pub center: Pose2D,
        pub size_x: f64,
        pub size_y: f64,
    }
);
message!(
    "vision_msgs/msg/ObjectHypothesis",
    pub struct ObjectHypothesis {
        pub class_id: String,
        pub score: f64,
    }
);
message!(
    "vision_msgs/msg/ObjectHypothesisWithPose",
    pub struct ObjectHypothesisWithPose {
        pub hypothesis: ObjectHypothesis,
        pub pose: PoseWithCovariance,
    }
);
message!(
    "vision_msgs/msg/Detection2D",
    pub struct Detection2D {
        pub header: Header,
        pub results: Vec<ObjectHypothesisWithPose>,
        pub bbox: BoundingBox2D,
        pub id: String,
    }
);
message!(
    "vision_msgs/msg/Detection2DArray",
    pub struct Detection2DArray {
        pub header: Header,
        pub detections: Vec<Detection2D>,
    }
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schema_lists_every_type_it_uses_once_depth_first() {
        let s = schema("geometry_msgs/msg/PoseStamped");
        let sections: Vec<&str> = s.lines().filter_map(|l| l.strip_prefix("MSG: ")).collect();
        assert_eq!(
            sections,
            [
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/Pose",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion",
            ]
        );
        assert!(s.starts_with("std_msgs/Header header\ngeometry_msgs/Pose pose\n"));
        assert_eq!(
            schema("tf2_msgs/msg/TFMessage")
                .matches("MSG: std_msgs/Header")
                .count(),
            1
        );
    }

    #[test]
    fn cdr_puts_the_header_and_aligns_after_it() {
        let bytes = cdr::serialize::<_, _, cdr::CdrLe>(
            &PointStamped {
                header: Header::new(1_500_000_000, "ab"),
                point: Point {
                    x: 1.0,
                    y: 0.0,
                    z: 0.0,
                },
            },
            cdr::Infinite,
        )
        .unwrap();
        // header, sec, nanosec, len 3, "ab\0", pad to 8 after the header, x.
        assert_eq!(&bytes[..4], [0, 1, 0, 0]);
        assert_eq!(&bytes[4..8], 1i32.to_le_bytes());
        assert_eq!(&bytes[8..12], 500_000_000u32.to_le_bytes());
        assert_eq!(&bytes[12..16], 3u32.to_le_bytes());
        assert_eq!(&bytes[16..19], b"ab\0");
        assert_eq!(&bytes[20..28], 1.0f64.to_le_bytes());
        assert_eq!(bytes.len(), 4 + 16 + 24);
    }
}
