//! One camera tick of a docking run as Lagoon's ROS outputs publish it (the live ROS 1
//! bridge and the ROS 2 bag): SI units, world ENU, and the frame ids and topic names both
//! use. Truth is published for scoring under `/ground_truth/…`, never under the robot's own
//! topics.

/// Frame ids.
pub mod frames {
    /// The world (ENU, m).
    pub const WORLD: &str = "world";
    /// The aPad (x forward, y left, z up).
    pub const BASE: &str = "apad/base_link";
    /// The raw, sideways Kinect frame (x right, y down, z forward).
    pub const OPTICAL: &str = "apad/kinect_optical";
}

/// Topic names.
pub mod topics {
    /// `rosgraph_msgs/Clock` (ROS 1 only): simulated time, for nodes with `use_sim_time`.
    pub const CLOCK: &str = "/clock";
    /// `tf2_msgs/TFMessage`: world → apad/base_link (true) every tick, world →
    /// apad/kinect_optical (true) on camera ticks.
    pub const TF: &str = "/tf";
    /// `sensor_msgs/Image` (ROS 1): the raw frame, `rgb8` or `mono8` (IR).
    pub const IMAGE_RAW: &str = "/camera/image_raw";
    /// `sensor_msgs/CompressedImage` (ROS 2 bag): the raw frame, JPEG.
    pub const IMAGE_COMPRESSED: &str = "/camera/image/compressed";
    /// `sensor_msgs/CameraInfo`: the raw frame's pinhole model (no distortion).
    pub const CAMERA_INFO: &str = "/camera/camera_info";
    /// `nav_msgs/Odometry` (ROS 1) / `geometry_msgs/PoseStamped` (ROS 2 bag): the aPad's own
    /// navigation estimate, what a controller may use. Twist not estimated (zero).
    pub const ODOM: &str = "/apad/odom";
    /// `geometry_msgs/PoseStamped`: the aPad's navigation estimate.
    pub const POSE_ESTIMATE: &str = "/apad/pose_estimate";
    /// `geometry_msgs/PoseStamped`: the aPad's true pose (scoring only).
    pub const APAD_TRUTH: &str = "/ground_truth/apad/pose";
    /// `geometry_msgs/PoseStamped`: the nearest aMussel's true position (scoring only).
    pub const AMUSSEL_TRUTH: &str = "/ground_truth/amussel/pose";
    /// `geometry_msgs/TwistStamped` (apad/base_link): the speed reference the aPad was given
    /// this tick (Lagoon's docking controller's, or the external controller's).
    pub const SPEED_REFERENCE: &str = "/apad/speed_reference";
    /// `std_msgs/String`: the docking phase.
    pub const PHASE: &str = "/docking/phase";
    /// `std_msgs/String`: the thresholder's and detector's finds and the tracker, as JSON.
    pub const VISION: &str = "/vision/state";
    /// `vision_msgs/Detection2DArray`: the finds, one `Detection2D` each, boxes in raw-frame
    /// pixels of apad/kinect_optical. ROS 2 bag (vision_msgs 4.1): `id` the source, one
    /// hypothesis of class `amussel_cap` with the score. Live ROS 1 (vision_msgs 0.0.2): one
    /// hypothesis of id [`super::CAP_CLASS_ID`] with the score; the source is in [`VISION`].
    pub const DETECTIONS: &str = "/vision/detections";
    /// `sensor_msgs/BatteryState`: the aPad's pack, as its own gauge reads it.
    pub const BATTERY: &str = "/apad/battery";
    /// `std_msgs/String`: the four docks' sensors and shutters, as JSON.
    pub const DOCKS: &str = "/apad/docks";
    /// `std_msgs/Bool` subscribed (ROS 1): an external controller's shutter command for the
    /// dock being docked with (`true` closes it); until one comes the shutter closes on the
    /// slot sensor.
    pub const SHUTTER: &str = "/apad/shutter";
    /// `geometry_msgs/Twist` subscribed (ROS 1): an external controller's speed reference in
    /// the aPad's body frame (linear.x surge m/s, linear.y sway m/s, angular.z yaw rate rad/s).
    pub const CMD_VEL: &str = "/apad/cmd_vel";
}

/// A pose on the surface (world ENU): position (m) and heading (rad, from east, CCW).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlanarPose {
    pub x_m: f64,
    pub y_m: f64,
    pub heading_rad: f64,
}

/// A camera frame and its model.
#[derive(Clone, Copy, Debug)]
pub struct CameraView<'a> {
    /// Row-major pixels: RGB8, or L8 when `mono` (the IR camera).
    pub pixels: &'a [u8],
    pub mono: bool,
    /// Size (px).
    pub width: u32,
    pub height: u32,
    /// Pinhole model (px).
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Optical centre (m, world) and the optical axes' columns in the world (true pose).
    pub position_m: [f64; 3],
    pub world_from_optical: [[f64; 3]; 3],
}

/// What one tick publishes.
#[derive(Clone, Debug)]
pub struct TickState<'a> {
    /// Simulated time (ns).
    pub time_ns: u64,
    /// The aPad's true pose (scoring only).
    pub apad_truth: PlanarPose,
    /// The aPad's navigation estimate.
    pub estimate: PlanarPose,
    /// The nearest aMussel's true position (m, world; scoring only).
    pub amussel_truth_m: [f64; 2],
    /// The frame, on camera ticks.
    pub camera: Option<CameraView<'a>>,
    /// The speed reference given this tick `[u, v, r]` (m/s, m/s, rad/s, body), if any.
    pub speed_reference: Option<[f64; 3]>,
    /// The docking phase's name.
    pub phase: String,
    /// The vision's finds and the tracker, as a JSON object.
    pub vision_json: String,
    /// The vision's finds this tick, in the raw frame.
    pub finds: Vec<Find>,
    /// The aPad's own gauges: its pack and its docks' sensors.
    pub gauges: Gauges,
}

/// One find of the docking vision in the raw camera frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Find {
    /// What found it: `threshold` (hue/CLAHE by day, IR at night) or `detector` (the SSD).
    pub source: &'static str,
    /// x0, y0, x1, y1 in the raw frame (px).
    pub box_raw_px: [f64; 4],
    /// Confidence in [0, 1] (1 for the thresholder, which decides yes or no).
    pub score: f64,
}

/// The class every find is of.
pub const CAP_CLASS: &str = "amussel_cap";

/// [`CAP_CLASS`] as ROS 1 vision_msgs' numeric class id (the vision has this one class).
pub const CAP_CLASS_ID: i64 = 0;

/// The aPad's own gauges at one tick: what its pack's gauge and its docks' sensors read.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Gauges {
    pub battery: Battery,
    /// Docks 0..3.
    pub docks: [DockSensors; 4],
}

/// The aPad's pack as its gauge reads it.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Battery {
    /// State of charge, 0..1.
    pub charge: f64,
    /// Pack voltage (V).
    pub voltage_v: f64,
}

/// One dock's sensors and shutter, as the aPad reads them.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct DockSensors {
    /// Dock 0..3.
    pub index: usize,
    /// The slot sensor sees an aMussel.
    pub slot_occupied: bool,
    /// The latch is engaged.
    pub latched: bool,
    /// The shutter is commanded closed.
    pub shutter_closed: bool,
    /// The shutter arm is still moving.
    pub shutter_moving: bool,
}

impl CameraView<'_> {
    /// `K`, row-major (px).
    pub fn k(&self) -> [f64; 9] {
        [self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0]
    }

    /// `P = [K | 0]`, row-major (px).
    pub fn p(&self) -> [f64; 12] {
        [
            self.fx, 0.0, self.cx, 0.0, 0.0, self.fy, self.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
        ]
    }
}

/// The identity rotation, row-major (CameraInfo's `R`).
pub const IDENTITY_R: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

/// The rotation with matrix columns `columns` as a unit quaternion `[x, y, z, w]`.
pub fn quaternion(columns: [[f64; 3]; 3]) -> [f64; 4] {
    let m = nalgebra::Matrix3::from_fn(|r, c| columns[c][r]);
    let q = nalgebra::UnitQuaternion::from_matrix(&m);
    [q.i, q.j, q.k, q.w]
}

/// The rotation by `heading_rad` about z as a unit quaternion `[x, y, z, w]`.
pub fn yaw_quaternion(heading_rad: f64) -> [f64; 4] {
    let (s, c) = (heading_rad / 2.0).sin_cos();
    [0.0, 0.0, s, c]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_matrix_is_the_quarter_turn_quaternion() {
        let q = quaternion([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
        let yaw = yaw_quaternion(std::f64::consts::FRAC_PI_2);
        for (a, b) in q.iter().zip(yaw) {
            assert!((a - b).abs() < 1e-12, "{q:?} vs {yaw:?}");
        }
    }
}
