//! The live ROS 1 bridge of a physics run (`lagoon run --ros`): every aPad's state published
//! each control tick, and every aPad driven by external commands — a speed reference or a
//! guidance primitive (go to a point, hold a pose) — instead of holding station.
//!
//! Per aPad `apad_<id>` (frame `apad_<id>/base_link`):
//! - published: `/apad_<id>/odom` (`nav_msgs/Odometry`, its own navigation estimate),
//!   `/apad_<id>/battery` (`sensor_msgs/BatteryState`, its pack's gauge),
//!   `/ground_truth/apad_<id>/pose` (`geometry_msgs/PoseStamped`, truth, for scoring);
//! - subscribed: `/apad_<id>/cmd_vel` (`geometry_msgs/Twist`, body frame: surge, sway, yaw
//!   rate), `/apad_<id>/goal` (`geometry_msgs/PoseStamped` in `world`: go to its position),
//!   `/apad_<id>/hold` (`geometry_msgs/PoseStamped` in `world`: hold its position and yaw).
//!   The latest command of any kind wins.
//!
//! Shared: `/clock` first each tick, and `/tf` with every tracked body's true frame in
//! `world` (aPads as `apad_<id>/base_link`, the rest by their names). Stamps are simulated
//! time.

use std::sync::mpsc;

use roslibrust::ros1::{NodeHandle, Publisher};

use super::convert::{battery, planar, quat, transform};
use super::msgs::{geometry_msgs, nav_msgs, rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs};
use super::{Ros1Error, ros, start_node, subscribe};
use crate::tick::{Battery, PlanarPose, frames, topics};

/// One aPad at one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct ApadState {
    pub id: u32,
    /// Its own navigation estimate.
    pub estimate: PlanarPose,
    /// Its true pose: position (m, world ENU) and rotation `[x, y, z, w]` (scoring only).
    pub truth: Option<([f64; 3], [f64; 4])>,
    pub battery: Battery,
}

/// What one tick publishes.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetTick {
    /// Simulated time (ns).
    pub time_ns: u64,
    pub apads: Vec<ApadState>,
    /// Every other tracked body's true frame: name, position (m), rotation `[x, y, z, w]`.
    pub bodies: Vec<(String, [f64; 3], [f64; 4])>,
}

/// An external command for one aPad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FleetCommand {
    /// Body-frame speed reference `[u, v, r]` (m/s, m/s, rad/s).
    Velocity([f64; 3]),
    /// Go to this point (m, world).
    GoTo([f64; 2]),
    /// Hold this point (m, world) and heading (rad, from east CCW).
    Hold {
        target_m: [f64; 2],
        heading_rad: f64,
    },
}

/// The frame of aPad `id`.
pub fn base_frame(id: u32) -> String {
    format!("apad_{id}/base_link")
}

struct ApadTopics {
    id: u32,
    odom: Publisher<nav_msgs::Odometry>,
    battery: Publisher<sensor_msgs::BatteryState>,
    truth: Publisher<geometry_msgs::PoseStamped>,
    commands: mpsc::Receiver<FleetCommand>,
}

/// A connected fleet bridge.
pub struct FleetBridge {
    runtime: tokio::runtime::Runtime,
    _node: NodeHandle,
    clock: Publisher<rosgraph_msgs::Clock>,
    tf: Publisher<tf2_msgs::TFMessage>,
    apads: Vec<ApadTopics>,
    sequence: u32,
}

impl FleetBridge {
    /// Registers `node_name` with the master at `master_uri`, advertises every topic and
    /// subscribes to every aPad's commands (`apad_ids`).
    pub fn connect(master_uri: &str, node_name: &str, apad_ids: &[u32]) -> Result<Self, Ros1Error> {
        let (runtime, node) = start_node(master_uri, node_name)?;
        let _guard = runtime.enter();
        macro_rules! advertise {
            ($topic:expr) => {{
                let topic: &str = &$topic;
                runtime
                    .block_on(node.advertise(topic, 16, false))
                    .map_err(ros(format!("advertising {topic}")))?
            }};
        }
        let clock = advertise!(topics::CLOCK);
        let tf = advertise!(topics::TF);
        let mut apads = Vec::with_capacity(apad_ids.len());
        for &id in apad_ids {
            let (tx, commands) = mpsc::channel();
            forward(
                subscribe::<geometry_msgs::Twist>(&runtime, &node, &format!("/apad_{id}/cmd_vel"))?,
                tx.clone(),
                |t| FleetCommand::Velocity([t.linear.x, t.linear.y, t.angular.z]),
            );
            forward(
                subscribe::<geometry_msgs::PoseStamped>(
                    &runtime,
                    &node,
                    &format!("/apad_{id}/goal"),
                )?,
                tx.clone(),
                |p| FleetCommand::GoTo([p.pose.position.x, p.pose.position.y]),
            );
            forward(
                subscribe::<geometry_msgs::PoseStamped>(
                    &runtime,
                    &node,
                    &format!("/apad_{id}/hold"),
                )?,
                tx,
                |p| FleetCommand::Hold {
                    target_m: [p.pose.position.x, p.pose.position.y],
                    heading_rad: yaw(&p.pose.orientation),
                },
            );
            apads.push(ApadTopics {
                id,
                odom: advertise!(format!("/apad_{id}/odom")),
                battery: advertise!(format!("/apad_{id}/battery")),
                truth: advertise!(format!("/ground_truth/apad_{id}/pose")),
                commands,
            });
        }
        Ok(Self {
            runtime,
            _node: node,
            clock,
            tf,
            apads,
            sequence: 0,
        })
    }

    /// Publishes one tick: `/clock` first, then `/tf` and every aPad's topics.
    pub fn publish(&mut self, tick: &FleetTick) -> Result<(), Ros1Error> {
        let stamp = roslibrust::codegen::integral_types::Time {
            secs: (tick.time_ns / 1_000_000_000) as i32,
            nsecs: (tick.time_ns % 1_000_000_000) as i32,
        };
        let seq = self.sequence;
        self.sequence = self.sequence.wrapping_add(1);
        let header = |frame_id: &str| std_msgs::Header {
            seq,
            stamp: stamp.clone(),
            frame_id: frame_id.to_owned(),
        };
        let pose = |(p, q): ([f64; 3], [f64; 4])| geometry_msgs::Pose {
            position: geometry_msgs::Point {
                x: p[0],
                y: p[1],
                z: p[2],
            },
            orientation: quat(q),
        };
        let frame = |child: String, truth: ([f64; 3], [f64; 4])| geometry_msgs::TransformStamped {
            header: header(frames::WORLD),
            child_frame_id: child,
            transform: transform(&pose(truth)),
        };
        let mut transforms: Vec<_> = tick
            .apads
            .iter()
            .filter_map(|a| a.truth.map(|t| frame(base_frame(a.id), t)))
            .collect();
        transforms.extend(
            tick.bodies
                .iter()
                .map(|(name, p, q)| frame(name.clone(), (*p, *q))),
        );
        let clock = rosgraph_msgs::Clock {
            clock: stamp.clone(),
        };
        let tf = tf2_msgs::TFMessage { transforms };
        let this = &*self;
        self.runtime.block_on(async {
            publish!(this.clock, &clock, topics::CLOCK);
            publish!(this.tf, &tf, topics::TF);
            for state in &tick.apads {
                let Some(t) = this.apads.iter().find(|t| t.id == state.id) else {
                    continue;
                };
                let base = base_frame(state.id);
                if let Some(truth) = state.truth {
                    let stamped = geometry_msgs::PoseStamped {
                        header: header(frames::WORLD),
                        pose: pose(truth),
                    };
                    publish!(t.truth, &stamped, "the true pose");
                }
                publish!(
                    t.battery,
                    &battery(&state.battery, header(&base)),
                    "the battery"
                );
                let odom = nav_msgs::Odometry {
                    header: header(frames::WORLD),
                    child_frame_id: base,
                    pose: geometry_msgs::PoseWithCovariance {
                        pose: planar(&state.estimate),
                        ..Default::default()
                    },
                    ..Default::default()
                };
                publish!(t.odom, &odom, "the odometry");
            }
            Ok::<_, Ros1Error>(())
        })
    }

    /// Each aPad's latest external command since the last call, if any came.
    pub fn commands(&self) -> Vec<(u32, FleetCommand)> {
        self.apads
            .iter()
            .filter_map(|t| t.commands.try_iter().last().map(|c| (t.id, c)))
            .collect()
    }
}

/// Forwards `from`'s messages, made into commands by `make`, to `to`.
fn forward<T: Send + 'static>(
    from: mpsc::Receiver<T>,
    to: mpsc::Sender<FleetCommand>,
    make: fn(T) -> FleetCommand,
) {
    std::thread::spawn(move || {
        for message in from {
            if to.send(make(message)).is_err() {
                break;
            }
        }
    });
}

/// The yaw (rad, from east CCW) of a unit quaternion.
fn yaw(q: &geometry_msgs::Quaternion) -> f64 {
    (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z))
}
