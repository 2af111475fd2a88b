//! A fleet's run (a mission) as a ROS 2 bag: every vessel's true pose on `/tf` and
//! `/ground_truth/<name>/pose`, an aPad's navigation estimate on `/<name>/pose_estimate`,
//! batteries on `/<name>/battery`, and the planner's records as JSON `std_msgs/String`s.
//! Topics appear as their vessels first do.

use std::collections::BTreeMap;
use std::path::Path;

use super::dock::{planar, transform};
use super::msgs::{
    BatteryState, Header, Point, Pose, PoseStamped, StringMsg, TfMessage, TransformStamped,
};
use super::{BagError, Ros2Bag, Topic};
use crate::tick::{PlanarPose, frames};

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

/// A vessel's topics, each added when its first message comes.
#[derive(Default)]
struct VesselTopics {
    truth: Option<Topic>,
    estimate: Option<Topic>,
    battery: Option<Topic>,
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
            let topics = self.vessels.entry(v.name.clone()).or_default();
            if let Some(([x, y, z], [qx, qy, qz, qw])) = v.truth {
                let pose = Pose {
                    position: Point { x, y, z },
                    orientation: [qx, qy, qz, qw].into(),
                };
                transforms.push(TransformStamped {
                    header: header(frames::WORLD),
                    child_frame_id: v.name.clone(),
                    transform: transform(&pose),
                });
                let stamped = PoseStamped {
                    header: header(frames::WORLD),
                    pose,
                };
                let topic = lazy::<PoseStamped>(
                    &mut self.bag,
                    &mut topics.truth,
                    "/ground_truth/{}/pose",
                    v,
                )?;
                self.bag.write(topic, time_ns, &stamped)?;
            }
            if let Some(e) = &v.estimate {
                let stamped = PoseStamped {
                    header: header(frames::WORLD),
                    pose: planar(e),
                };
                let topic = lazy::<PoseStamped>(
                    &mut self.bag,
                    &mut topics.estimate,
                    "/{}/pose_estimate",
                    v,
                )?;
                self.bag.write(topic, time_ns, &stamped)?;
            }
            if let Some(charge) = v.battery {
                let state = BatteryState::charge_only(header(&v.name), charge);
                let topic =
                    lazy::<BatteryState>(&mut self.bag, &mut topics.battery, "/{}/battery", v)?;
                self.bag.write(topic, time_ns, &state)?;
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

/// The topic in `slot`, added to `bag` first (named by `pattern` with the vessel's name for
/// `{}`) if it is not yet.
fn lazy<M: super::Message>(
    bag: &mut Ros2Bag,
    slot: &mut Option<Topic>,
    pattern: &str,
    v: &VesselState,
) -> Result<Topic, BagError> {
    match slot {
        Some(topic) => Ok(*topic),
        None => {
            let topic = bag.topic::<M>(&pattern.replacen("{}", &v.name, 1))?;
            *slot = Some(topic);
            Ok(topic)
        }
    }
}
