//! The live ROS 1 bridge of a fleet: a physics run (`lagoon run --ros`), every aPad driven by
//! external commands — a speed reference or a guidance primitive (go to a point, hold a
//! pose) — instead of holding station; or a mission (`lagoon mission --ros`), the planner
//! driving and the bridge publishing only, the planner's records included.
//!
//! Per aPad `apad_<id>` (frame `apad_<id>/base_link`):
//! - published: `/apad_<id>/odom` (`nav_msgs/Odometry`, its own navigation estimate),
//!   `/apad_<id>/battery` (`sensor_msgs/BatteryState`, its pack's gauge),
//!   `/ground_truth/apad_<id>/pose` (`geometry_msgs/PoseStamped`, truth, for scoring);
//! - subscribed ([`FleetControl::FreeRunning`], [`FleetControl::LockStep`]):
//!   `/apad_<id>/cmd_vel` (`geometry_msgs/Twist`, body frame: surge, sway, yaw rate),
//!   `/apad_<id>/goal` (`geometry_msgs/PoseStamped` in `world`: go to its position),
//!   `/apad_<id>/hold` (`geometry_msgs/PoseStamped` in `world`: hold its position and yaw).
//!   The latest command of any kind wins.
//!
//! Per aMussel `amussel_<id>` (frame `amussel_<id>`): `/amussel_<id>/battery`
//! (`sensor_msgs/BatteryState`, `percentage` only: its primary battery) and
//! `/ground_truth/amussel_<id>/pose`.
//!
//! Shared: `/clock` first each tick, and `/tf` with every vessel's and every other tracked
//! body's true frame in `world` (the rest by their names). Records (a mission's
//! `/planner/events`, `/planner/cycles`, …) are `std_msgs/String`s of JSON. Stamps are
//! simulated time.
//!
//! In lock step each aPad's odometry is latched and, after each publish, the bridge waits for
//! one command for every aPad, received after that publish (the latest, if several came): a
//! controller that answers every odometry message once makes the run deterministic for a
//! seed. So that no answer is lost, it should advertise its command topics and wait for the
//! bridge's subscriptions before it subscribes to the odometry.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use roslibrust::ros1::{MasterClient, NodeHandle, Publisher};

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

/// One aMussel at one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct AmusselState {
    pub id: u32,
    /// Its true pose: position (m, world ENU) and rotation `[x, y, z, w]` (scoring only).
    pub truth: Option<([f64; 3], [f64; 4])>,
    /// Its primary battery's state of charge, 0..1.
    pub battery: f64,
}

/// What one tick publishes.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetTick {
    /// Simulated time (ns).
    pub time_ns: u64,
    pub apads: Vec<ApadState>,
    pub amussels: Vec<AmusselState>,
    /// Every other tracked body's true frame: name, position (m), rotation `[x, y, z, w]`.
    pub bodies: Vec<(String, [f64; 3], [f64; 4])>,
}

/// Who drives the fleet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FleetControl {
    /// Lagoon (a mission's planner): the bridge publishes only.
    Lagoon,
    /// ROS commands, the latest carried out from the next tick.
    FreeRunning,
    /// ROS commands, each tick waiting up to `timeout_s` wall seconds for every aPad's.
    LockStep { timeout_s: f64 },
}

/// What the bridge publishes: the fleet's ids and the record topics.
#[derive(Clone, Copy, Debug)]
pub struct FleetTopics<'a> {
    pub apads: &'a [u32],
    pub amussels: &'a [u32],
    /// `std_msgs/String` topics for [`FleetBridge::record`].
    pub records: &'a [&'a str],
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

/// How long [`FleetBridge::wait_for_nodes`] leaves a subscriber the master lists to connect
/// (wall-clock s).
pub const CONNECT_GRACE_S: f64 = 1.0;

/// The frame of aPad `id`.
pub fn base_frame(id: u32) -> String {
    format!("apad_{id}/base_link")
}

/// The name (frame, topic prefix) of aMussel `id`.
pub fn amussel_name(id: u32) -> String {
    format!("amussel_{id}")
}

struct ApadTopics {
    id: u32,
    odom: Publisher<nav_msgs::Odometry>,
    battery: Publisher<sensor_msgs::BatteryState>,
    truth: Publisher<geometry_msgs::PoseStamped>,
    /// None under [`FleetControl::Lagoon`].
    commands: Option<mpsc::Receiver<FleetCommand>>,
}

struct AmusselTopics {
    id: u32,
    battery: Publisher<sensor_msgs::BatteryState>,
    truth: Publisher<geometry_msgs::PoseStamped>,
}

/// A connected fleet bridge.
pub struct FleetBridge {
    runtime: tokio::runtime::Runtime,
    _node: NodeHandle,
    master_uri: String,
    clock: Publisher<rosgraph_msgs::Clock>,
    tf: Publisher<tf2_msgs::TFMessage>,
    apads: Vec<ApadTopics>,
    amussels: Vec<AmusselTopics>,
    records: Vec<(String, Publisher<std_msgs::String>)>,
    control: FleetControl,
    sequence: u32,
    /// Simulated time of the last tick published (s).
    published_s: Option<f64>,
}

impl FleetBridge {
    /// Registers `node_name` with the master at `master_uri`, advertises every topic of
    /// `fleet` and, unless Lagoon drives, subscribes to every aPad's commands.
    pub fn connect(
        master_uri: &str,
        node_name: &str,
        fleet: FleetTopics<'_>,
        control: FleetControl,
    ) -> Result<Self, Ros1Error> {
        let (runtime, node) = start_node(master_uri, node_name)?;
        let _guard = runtime.enter();
        macro_rules! advertise {
            ($topic:expr) => {
                advertise!($topic, false)
            };
            ($topic:expr, $latching:expr) => {{
                let topic: &str = &$topic;
                runtime
                    .block_on(node.advertise(topic, 16, $latching))
                    .map_err(ros(format!("advertising {topic}")))?
            }};
        }
        let lock_step = matches!(control, FleetControl::LockStep { .. });
        let clock = advertise!(topics::CLOCK);
        let tf = advertise!(topics::TF);
        let mut apads = Vec::with_capacity(fleet.apads.len());
        for &id in fleet.apads {
            let commands = (control != FleetControl::Lagoon)
                .then(|| subscribe_commands(&runtime, &node, id))
                .transpose()?;
            apads.push(ApadTopics {
                id,
                // Latched in lock step: a controller that subscribes after the first tick
                // still gets the state it must answer.
                odom: advertise!(format!("/apad_{id}/odom"), lock_step),
                battery: advertise!(format!("/apad_{id}/battery")),
                truth: advertise!(format!("/ground_truth/apad_{id}/pose")),
                commands,
            });
        }
        let mut amussels = Vec::with_capacity(fleet.amussels.len());
        for &id in fleet.amussels {
            let name = amussel_name(id);
            amussels.push(AmusselTopics {
                id,
                battery: advertise!(format!("/{name}/battery")),
                truth: advertise!(format!("/ground_truth/{name}/pose")),
            });
        }
        let mut records = Vec::with_capacity(fleet.records.len());
        for &topic in fleet.records {
            records.push((topic.to_owned(), advertise!(topic)));
        }
        Ok(Self {
            runtime,
            _node: node,
            master_uri: master_uri.to_owned(),
            clock,
            tf,
            apads,
            amussels,
            records,
            control,
            sequence: 0,
            published_s: None,
        })
    }

    /// Publishes one tick: `/clock` first, then `/tf`, every aMussel's and every aPad's
    /// topics, the odometry last (a lock-step controller answers it).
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
            tick.amussels
                .iter()
                .filter_map(|m| m.truth.map(|t| frame(amussel_name(m.id), t))),
        );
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
            for state in &tick.amussels {
                let Some(t) = this.amussels.iter().find(|t| t.id == state.id) else {
                    continue;
                };
                if let Some(truth) = state.truth {
                    let stamped = geometry_msgs::PoseStamped {
                        header: header(frames::WORLD),
                        pose: pose(truth),
                    };
                    publish!(t.truth, &stamped, "an aMussel's true pose");
                }
                let gauge = Battery {
                    charge: state.battery,
                    voltage_v: f64::NAN,
                };
                publish!(
                    t.battery,
                    &battery(&gauge, header(&amussel_name(state.id))),
                    "an aMussel's battery"
                );
            }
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
        })?;
        self.published_s = Some(tick.time_ns as f64 * 1e-9);
        Ok(())
    }

    /// Every topic the bridge publishes.
    pub fn published_topics(&self) -> Vec<String> {
        let mut published = vec![topics::CLOCK.to_owned(), topics::TF.to_owned()];
        for t in &self.apads {
            published.extend([
                format!("/apad_{}/odom", t.id),
                format!("/apad_{}/battery", t.id),
                format!("/ground_truth/apad_{}/pose", t.id),
            ]);
        }
        for t in &self.amussels {
            let name = amussel_name(t.id);
            published.extend([
                format!("/{name}/battery"),
                format!("/ground_truth/{name}/pose"),
            ]);
        }
        published.extend(self.records.iter().map(|(name, _)| name.clone()));
        published
    }

    /// Waits up to `timeout_s` wall seconds until the master lists each node of `nodes`
    /// (`/name` or `name`) as a subscriber of at least one of the bridge's topics, then
    /// [`CONNECT_GRACE_S`] more for its connections to come up, so that it misses nothing
    /// from the first tick. (roslibrust 0.26 cannot tell whether a publisher has a connected
    /// subscriber: its `has_connected_clients` counts its own accept task.)
    pub fn wait_for_nodes(&self, nodes: &[String], timeout_s: f64) -> Result<(), Ros1Error> {
        if nodes.is_empty() {
            return Ok(());
        }
        let what = || format!("waiting for {}", nodes.join(", "));
        let master = self.runtime.block_on(async {
            let client_uri = self._node.get_client_uri().await.map_err(ros(what()))?;
            MasterClient::new(&self.master_uri, client_uri, "/lagoon_waiting")
                .await
                .map_err(ros(what()))
        })?;
        let topics = self.published_topics();
        let start = Instant::now();
        loop {
            let state = self
                .runtime
                .block_on(master.get_system_state())
                .map_err(ros(what()))?;
            let missing: Vec<&String> = nodes
                .iter()
                .filter(|n| {
                    let name = format!("/{}", n.trim_start_matches('/'));
                    !topics.iter().any(|t| state.is_subscribed(t, &name))
                })
                .collect();
            if missing.is_empty() {
                break;
            }
            if start.elapsed().as_secs_f64() > timeout_s {
                return Err(Ros1Error::Ros {
                    what: what(),
                    detail: format!(
                        "after {timeout_s} s the master lists no subscription of {missing:?} to \
                         any of the bridge's topics"
                    ),
                });
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        std::thread::sleep(Duration::from_secs_f64(CONNECT_GRACE_S));
        Ok(())
    }

    /// Publishes `json` on the record topic `topic` (one of [`FleetTopics::records`]).
    pub fn record(&self, topic: &str, json: String) -> Result<(), Ros1Error> {
        let Some((_, publisher)) = self.records.iter().find(|(t, _)| t == topic) else {
            return Err(Ros1Error::Ros {
                what: format!("publishing {topic}"),
                detail: "not one of the bridge's record topics".into(),
            });
        };
        self.runtime.block_on(async {
            publish!(publisher, &std_msgs::String { data: json }, topic);
            Ok(())
        })
    }

    /// Each aPad's latest external command since the last call: in lock step, after a
    /// publish, one for every aPad, waiting for it; else those that came. None when Lagoon
    /// drives.
    pub fn commands(&self) -> Result<Vec<(u32, FleetCommand)>, Ros1Error> {
        let wait = match (self.control, self.published_s) {
            (FleetControl::LockStep { timeout_s }, Some(time_s)) => Some((timeout_s, time_s)),
            _ => None,
        };
        let start = Instant::now();
        let mut out = Vec::new();
        for t in &self.apads {
            let Some(commands) = &t.commands else {
                continue;
            };
            let mut latest = match wait {
                Some((timeout_s, time_s)) => {
                    let left = Duration::from_secs_f64(timeout_s).saturating_sub(start.elapsed());
                    Some(
                        commands
                            .recv_timeout(left)
                            .map_err(|_| Ros1Error::NoFleetCommand {
                                apad: t.id,
                                time_s,
                                timeout_s,
                            })?,
                    )
                }
                None => None,
            };
            latest = commands.try_iter().last().or(latest);
            out.extend(latest.map(|c| (t.id, c)));
        }
        Ok(out)
    }
}

/// Subscribes to aPad `id`'s three command topics, all forwarded to one channel.
fn subscribe_commands(
    runtime: &tokio::runtime::Runtime,
    node: &NodeHandle,
    id: u32,
) -> Result<mpsc::Receiver<FleetCommand>, Ros1Error> {
    let (tx, commands) = mpsc::channel();
    forward(
        subscribe::<geometry_msgs::Twist>(runtime, node, &format!("/apad_{id}/cmd_vel"))?,
        tx.clone(),
        |t| FleetCommand::Velocity([t.linear.x, t.linear.y, t.angular.z]),
    );
    forward(
        subscribe::<geometry_msgs::PoseStamped>(runtime, node, &format!("/apad_{id}/goal"))?,
        tx.clone(),
        |p| FleetCommand::GoTo([p.pose.position.x, p.pose.position.y]),
    );
    forward(
        subscribe::<geometry_msgs::PoseStamped>(runtime, node, &format!("/apad_{id}/hold"))?,
        tx,
        |p| FleetCommand::Hold {
            target_m: [p.pose.position.x, p.pose.position.y],
            heading_rad: yaw(&p.pose.orientation),
        },
    );
    Ok(commands)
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
