//! A fleet's run (a mission) as a ROS 2 bag: every vessel's true pose on `/tf` and
//! `/ground_truth/<name>/pose`, an aPad's navigation estimate on `/<name>/pose_estimate`,
//! batteries on `/<name>/battery`, and the planner's records as JSON `std_msgs/String`s.
//! Topics appear as their vessels first do.

use std::collections::BTreeMap;
use std::path::Path;

use super::msgs::{
    BatteryState, Header, Point, Pose, PoseStamped, StringMsg, TfMessage, Transform,
    TransformStamped, Vector3,
};
use super::{BagError, Ros2Bag, Topic};
use crate::tick::{PlanarPose, frames, yaw_quaternion};

/// One vessel at one moment.
#[derive(Clone, Debug, PartialEq)]
pub struct VesselState {
    /// `apad_1`, `amussel_3`: its topics' and frame's name.
    pub name: String,
    /// True pose: position (m, world ENU) and rotation `[x, y, z, w]`.
    pub truth: Option<([f64; 3], [f64; 4])>,
    /// Its own navigation estimate (aPads).
    pub estimate: Option<PlanarPose>,
    /// State of charge, 0..1.
    pub battery: Option<f64>,
}

struct VesselTopics {
    truth: Topic,
    estimate: Topic,
    battery: Topic,
}

/// A fleet's ROS 2 bag being written.
pub struct FleetBag {
    bag: Ros2Bag,
    tf: Topic,
    vessels: BTreeMap<String, VesselTopics>,
    records: BTreeMap<String, Topic>,
}

impl FleetBag {
    /// Starts the bag directory `dir`; nothing appears there until [`FleetBag::finish`].
    pub fn create(dir: &Path) -> Result<Self, BagError> {
        let mut bag = Ros2Bag::create(dir)?;
        let tf = bag.topic::<TfMessage>("/tf")?;
        Ok(Self {
            bag,
            tf,
            vessels: BTreeMap::new(),
            records: BTreeMap::new(),
        })
    }

    /// Logs every vessel's state at `time_ns` (simulated).
    pub fn state(&mut self, time_ns: u64, vessels: &[VesselState]) -> Result<(), BagError> {
        let header = |frame_id: &str| Header::new(time_ns, frame_id);
        let mut transforms = Vec::new();
        for v in vessels {
            if !self.vessels.contains_key(&v.name) {
                let topics = VesselTopics {
                    truth: self
                        .bag
                        .topic::<PoseStamped>(&format!("/ground_truth/{}/pose", v.name))?,
                    estimate: self
                        .bag
                        .topic::<PoseStamped>(&format!("/{}/pose_estimate", v.name))?,
                    battery: self
                        .bag
                        .topic::<BatteryState>(&format!("/{}/battery", v.name))?,
                };
                self.vessels.insert(v.name.clone(), topics);
            }
            let topics = &self.vessels[&v.name];
            let (truth, estimate, battery) = (topics.truth, topics.estimate, topics.battery);
            if let Some(([x, y, z], [qx, qy, qz, qw])) = v.truth {
                let pose = Pose {
                    position: Point { x, y, z },
                    orientation: [qx, qy, qz, qw].into(),
                };
                transforms.push(TransformStamped {
                    header: header(frames::WORLD),
                    child_frame_id: v.name.clone(),
                    transform: Transform {
                        translation: Vector3 { x, y, z },
                        rotation: pose.orientation.clone(),
                    },
                });
                let stamped = PoseStamped {
                    header: header(frames::WORLD),
                    pose,
                };
                self.bag.write(truth, time_ns, &stamped)?;
            }
            if let Some(e) = &v.estimate {
                let stamped = PoseStamped {
                    header: header(frames::WORLD),
                    pose: Pose {
                        position: Point {
                            x: e.x_m,
                            y: e.y_m,
                            z: 0.0,
                        },
                        orientation: yaw_quaternion(e.heading_rad).into(),
                    },
                };
                self.bag.write(estimate, time_ns, &stamped)?;
            }
            if let Some(charge) = v.battery {
                let state = BatteryState::charge_only(header(&v.name), charge);
                self.bag.write(battery, time_ns, &state)?;
            }
        }
        self.bag.write(self.tf, time_ns, &TfMessage { transforms })
    }

    /// Logs `json` on `topic` (e.g. `/planner/events`) at `time_ns`.
    pub fn record(&mut self, topic: &str, time_ns: u64, json: String) -> Result<(), BagError> {
        let id = match self.records.get(topic) {
            Some(&id) => id,
            None => {
                let id = self.bag.topic::<StringMsg>(topic)?;
                self.records.insert(topic.to_owned(), id);
                id
            }
        };
        self.bag.write(id, time_ns, &StringMsg { data: json })
    }

    /// Completes the bag and renames it into place.
    pub fn finish(self) -> Result<(), BagError> {
        self.bag.finish()
    }
}
